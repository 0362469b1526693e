"""The square mission compiled with numba: the model and the navigator, bit for bit.

:func:`~turtlesim2d.mission.run_mission` (when it builds its own robot) and
:func:`~turtlesim2d.batch.run_batch` fly the mission through this module. It is a transcription
of the reference in plain Python, not a second model: the same state, the same branches and the
same floating-point operations in the same order,

* the robot of :class:`~turtlesim2d.model.Burger` (``advance_to``, ``_move`` with its traction
  pieces and chord-form arcs, ``_publish``, ``_targets``, ``_update_wheels``, the 1 kHz update
  schedule in integer nanoseconds) and the faults of :class:`~turtlesim2d.faults.FaultyBurger`
  that act on the robot and its odometry (wheel scale, one slip episode, noise and drops from
  :class:`~turtlesim2d.faults.FaultStreams`; not latency);
* the controller of :class:`~turtlesim2d.mission.Navigator` (the seed's PD on the wrapped
  heading error, P on distance, the turn-then-drive phases, the stop);
* the loop of :func:`~turtlesim2d.mission.run_mission` (10 Hz ticks, the time limit, the stop at
  rest) and, for the batch, :func:`~turtlesim2d.grading.grade` on the full-rate ground truth.

Results are identical to the Python reference, not merely close: ``math.sin``, ``cos`` and
``atan2`` compile to calls of the C library that CPython calls, ``wrap_angle``'s
``math.remainder`` is the C library's ``remainder``, distances on the navigator's side use
CPython's own ``hypot`` algorithm (:func:`py_hypot`, ``vector_norm`` in ``mathmodule.c``, which
differs from the C library's in the last bit) and the grader's use the C library's ``hypot`` as
numpy does. numba compiles without fast-math, so nothing is reordered or fused. The tests compare
the two paths value for value on random gains, both profiles, every wheel rule and faults
(``tests/test_kernel.py``).

What the kernel leaves out is only work whose result it already has: a turn in place leaves x
and y as they are (no sine, no cosine), and a repeated argument (the same half-angle, heading,
or legs to the waypoint) gives the value computed last time; the grader's scans compare squared
distances first and skip blocks of samples whose bounding box is farther.

Compiled once per machine into numba's cache (``__pycache__``); the first call of a fresh
install takes a few seconds.
"""

from __future__ import annotations

import functools
import math

import llvmlite.ir as ir
import numpy as np
from numba import njit, prange, types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = [
    "boxes",
    "buffer_sizes",
    "closest",
    "configure",
    "fly",
    "fly_batch",
    "grade_samples",
    "py_hypot",
    "schedule",
    "streams",
]

NS = 1_000_000_000
_TWO_PI = 2.0 * math.pi
_PI = math.pi
_DBL_MIN = 2.2250738585072014e-308

#: Status codes of :func:`fly` (0 is success).
OK, BAD_COMMAND, BAD_ANGLE = 0, 1, 2

_c_remainder = types.ExternalFunction("remainder", types.float64(types.float64, types.float64))


@intrinsic
def _fma(typingctx, x, y, z):
    """``fma(x, y, z)``: one rounding (the ``vfmadd`` instruction, or the C library's ``fma``)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        double = ir.DoubleType()
        fnty = ir.FunctionType(double, [double, double, double])
        fn = builder.module.declare_intrinsic("llvm.fma", [double], fnty)
        return builder.call(fn, args)

    return sig, codegen


@intrinsic
def _sincos(typingctx, x):
    """``(sin(x), cos(x))`` from the C library's ``sincos``, its results in registers.

    (Through two stack slots of the caller's frame: an ExternalFunction with pointers into a
    numpy array would make a view, and with it reference counting, at every call.)
    """
    sig = types.UniTuple(types.float64, 2)(types.float64)

    def codegen(context, builder, signature, args):
        double = ir.DoubleType()
        fnty = ir.FunctionType(ir.VoidType(), [double, double.as_pointer(), double.as_pointer()])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "sincos")
        s = cgutils.alloca_once(builder, double)
        c = cgutils.alloca_once(builder, double)
        builder.call(fn, [args[0], s, c])
        return context.make_tuple(
            builder, signature.return_type, [builder.load(s), builder.load(c)]
        )

    return sig, codegen


@intrinsic
def _bits(typingctx, x):
    """Return the IEEE 754 bits of a float64, as an int64."""
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


@intrinsic
def _from_bits(typingctx, i):
    """Return the float64 whose IEEE 754 bits are the int64 ``i``."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


# Integer configuration (icfg) and float configuration (fcfg) slots.
(
    I_CLAMP,
    I_RULE,
    I_LATENCY,
    I_UPDATE_NS,
    I_PHYSICS_NS,
    I_PERIOD_NS,
    I_LIMIT_NS,
    I_HAS_TIMEOUT,
    I_HAS_TRACTION,
    I_HAS_SLIP,
    I_EPISODE,
    I_EP_START,
    I_EP_END,
    I_NOISE,
    I_DROPS,
    I_WRAP,
    I_SIZE,
) = range(17)
(
    F_SEP,
    F_MAX_LINEAR,
    F_MAX_ANGULAR,
    F_ACCELERATION,
    F_TRACTION,
    F_TIMEOUT,
    F_ALIGN,
    F_STOP,
    F_STOPPED_SPEED,
    F_SCALE0,
    F_SCALE1,
    F_EP_SCALE0,
    F_EP_SCALE1,
    F_TOLERANCE,
    F_TIME_LIMIT,
    F_SIZE,
) = range(16)

#: Wheel rules by code.
RULES = {"plugin": 0, "simplified": 1, "none": 2}


@njit(cache=True, error_model="numpy", inline="always")
def _dl_mul(x: float, y: float) -> tuple[float, float]:
    z = x * y
    return z, _fma(x, y, -z)


@njit(cache=True, error_model="numpy")
def py_hypot(x: float, y: float) -> float:
    """CPython's ``math.hypot(x, y)``, value for value (``vector_norm`` of ``mathmodule.c``).

    Parameters
    ----------
    x, y : float
        The legs.

    Returns
    -------
    float
        ``sqrt(x*x + y*y)``, correctly rounded in practice, as CPython computes it.

    Examples
    --------
    >>> py_hypot(3.0, 4.0)
    5.0
    """
    x = abs(x)
    y = abs(y)
    mx = 0.0
    if x > mx:
        mx = x
    if y > mx:
        mx = y
    if math.isinf(mx):
        return mx
    if math.isnan(x) or math.isnan(y):
        return math.nan
    if mx == 0.0:
        return mx
    outer = 1.0
    biased = (_bits(mx) >> 52) & 0x7FF
    if 1 <= biased <= 2044:  # scale = 2**-e is a normal number
        # frexp's exponent and ldexp(1, -e), read off and written into the bits (exact)
        e = biased - 1022
        scale = _from_bits((1023 - e) << 52)
    else:
        e = math.frexp(mx)[1]
        if e < -1023:  # subnormal legs: scale to normal numbers first
            x /= _DBL_MIN
            y /= _DBL_MIN
            mx /= _DBL_MIN
            outer = _DBL_MIN
            e = math.frexp(mx)[1]
        scale = math.ldexp(1.0, -e)
    csum = 1.0
    frac1 = 0.0
    frac2 = 0.0
    for v in (x, y):
        v *= scale
        hi, lo = _dl_mul(v, v)
        s = csum + hi
        frac2 += (csum - s) + hi
        csum = s
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _dl_mul(-h, h)
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    r = csum - 1.0 + (frac1 + frac2)
    h += r / (2.0 * h)
    return outer * (h / scale)


@njit(cache=True, error_model="numpy", inline="always")
def _same(a: float, b: float) -> bool:
    """Whether ``a`` and ``b`` are the same number, the sign of zero included (NaN: never)."""
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


@njit(cache=True, error_model="numpy", inline="always")
def _wrap(a: float) -> float:
    """``angles.wrap_angle`` for a finite angle: ``remainder(a, 2 pi)``, into [-pi, pi).

    Below 9 (< 3 pi) the remainder is ``a`` itself or ``a -+ 2 pi``, both exact (Sterbenz), which is
    what ``remainder`` returns; beyond, the C library's ``remainder``.
    """
    if -_PI <= a <= _PI:
        r = a
    elif _PI < a < 9.0:
        r = a - _TWO_PI
    elif -9.0 < a < -_PI:
        r = a + _TWO_PI
    else:
        r = _c_remainder(a, _TWO_PI)
    return r - _TWO_PI if r >= _PI else r


#: The arcs' memo at the start of a run: two (half-angle, sinc) pairs, and the heading of the
#: last ``sincos`` with its sine and cosine (NaN: none yet).
_MEMO0 = (math.nan, 0.0, math.nan, 0.0, math.nan, 0.0, 0.0)


@njit(cache=True, error_model="numpy", inline="always")
def _arc(x, y, th, v, omega, dt, memo):
    """``model.arc_step``, value for value; returns the pose and the new memo.

    Three short cuts, each giving the reference's bits:

    * a turn in place (``v == 0``, a third of all arcs) moves neither x nor y, since
      ``x + 0.0 * cos(...)`` is ``x`` for a finite cosine and a position that is never -0.0
      (it starts at +0.0, and a sum is -0.0 only when both terms are);
    * ``memo`` (a tuple, so that no array is reference-counted at every call) holds the last
      two (half-angle, sinc) pairs, as the same half-angle gives the same sinc (a turn at a
      steady rate repeats it),
    * and the heading of the last ``sincos`` with its results, reused for the same heading (a
      straight line keeps it).
    """
    h0, s0, h1, s1, hd, sn, cs = memo
    half = 0.5 * omega * dt
    if v == 0.0:
        return x, y, th + 2.0 * half, memo
    if abs(half) < 1e-4:
        sinc = 1.0 - half * half / 6.0
    elif half == h0:
        sinc = s0
    elif half == h1:
        sinc = s1
    else:
        sinc = math.sin(half) / half
        h1 = h0
        s1 = s0
        h0 = half
        s0 = sinc
    chord = v * dt * sinc
    heading = th + half
    # sincos gives what sin and cos give (the C library shares their code; tested)
    if heading != hd:
        sn, cs = _sincos(heading)
        hd = heading
    return x + chord * cs, y + chord * sn, th + 2.0 * half, (h0, s0, h1, s1, hd, sn, cs)


@njit(cache=True, error_model="numpy", inline="always")
def _move(x, y, th, g0, g1, j0, j1, dt, sep, traction, limit, memo):
    """``Burger._move`` for a step of ``dt`` s > 0: the new pose, ground speeds and memo."""
    if not traction:
        g0 = j0
        g1 = j1
        v = 0.5 * (g0 + g1)
        omega = (g1 - g0) / sep
        x, y, th, memo = _arc(x, y, th, v, omega, dt, memo)
        return x, y, th, g0, g1, memo
    if j0 == g0 and j1 == g1:  # no wheel slips: the model's first two pieces are empty
        n0 = g0 + 0.0
        n1 = g1 + 0.0
        m0 = 0.5 * (g0 + n0)
        m1 = 0.5 * (g1 + n1)
        v = 0.5 * (m0 + m1)
        omega = (m1 - m0) / sep
        x, y, th, memo = _arc(x, y, th, v, omega, dt, memo)
        return x, y, th, n0, n1, memo
    t0 = abs(j0 - g0) / limit
    if dt < t0:
        t0 = dt
    t1 = abs(j1 - g1) / limit
    if dt < t1:
        t1 = dt
    if t1 < t0:
        t0, t1 = t1, t0
    elapsed = 0.0
    for k in range(3):
        end = t0 if k == 0 else (t1 if k == 1 else dt)
        piece = end - elapsed
        if piece <= 0.0:
            continue
        mc = limit * piece
        d0 = j0 - g0
        if -mc > d0:
            d0 = -mc
        if mc < d0:
            d0 = mc
        d1 = j1 - g1
        if -mc > d1:
            d1 = -mc
        if mc < d1:
            d1 = mc
        n0 = g0 + d0
        n1 = g1 + d1
        m0 = 0.5 * (g0 + n0)
        m1 = 0.5 * (g1 + n1)
        v = 0.5 * (m0 + m1)
        omega = (m1 - m0) / sep
        x, y, th, memo = _arc(x, y, th, v, omega, piece, memo)
        g0 = n0
        g1 = n1
        elapsed = end
    return x, y, th, g0, g1, memo


@njit(cache=True, error_model="numpy")
def _move_faulty(x, y, th, g0, g1, j0, j1, start_ns, dt_ns, fault, memo):
    """``FaultyBurger._move_faulty``: the wheel scale and the slip episode, then ``_move``.

    ``fault`` is ``(separation, traction, traction limit, episode, episode start (ns), episode
    end (ns), scale0, scale1, episode scale0, episode scale1)``.
    """
    sep, traction, limit, ep, es, ee, c0, c1, e0, e1 = fault
    end = start_ns + dt_ns
    a = start_ns
    for k in range(3):
        # the cuts: start, the episode's ends strictly inside, end
        if k == 0:
            b = es if (ep and start_ns < es < end) else -1
        elif k == 1:
            b = ee if (ep and start_ns < ee < end) else -1
        else:
            b = end
        if b < 0:
            continue
        s0 = c0
        s1 = c1
        if ep and es <= a < ee:
            s0 = s0 * e0
            s1 = s1 * e1
        dt = (b - a) / NS
        x, y, th, g0, g1, memo = _move(
            x, y, th, g0, g1, j0 * s0, j1 * s1, dt, sep, traction, limit, memo
        )
        a = b
    return x, y, th, g0, g1, memo


@njit(cache=True, error_model="numpy")
def fly(kp, kd, kv, vmax, wx, wy, fcfg, icfg, clock, noise, drop, samples, full, commands, visits):
    """Fly one mission; the compiled twin of ``run_mission`` on a ``Burger`` / ``FaultyBurger``.

    Parameters
    ----------
    kp, kd, kv, vmax : float
        Gains and speed cap (``mission.Gains``).
    wx, wy : numpy.ndarray
        Waypoints (m), shape (M,) each.
    fcfg, icfg : numpy.ndarray
        Float and integer configuration (slots ``F_*`` and ``I_*`` of this module).
    clock : tuple of numpy.ndarray
        The event schedule from :func:`schedule`.
    noise : numpy.ndarray
        Shape (K, 3): odometry noise of messages 0 .. K-1 (used when ``icfg[I_NOISE]``).
    drop : numpy.ndarray of bool
        Shape (K,): dropped messages (used when ``icfg[I_DROPS]``).
    samples : numpy.ndarray
        Shape (6, S): receives t, x, y, wrapped theta, v, omega of every update (rows 3 to 5
        only with ``full``); S must exceed the number of updates.
    full : bool
        Also record theta, v, omega and the commands.
    commands : numpy.ndarray
        Shape (5, T): t, v, omega, heading error, waypoint index of every tick (with ``full``).
    visits : numpy.ndarray
        Shape (2, M): receives each waypoint's reach time (NaN if not reached) and the true
        distance then (inf if not reached: :func:`closest` fills in the closest approach).

    Returns
    -------
    status, n_samples, n_ticks, end_ns, stopped, timed_out : int
        Status (``OK``, ``BAD_COMMAND``, ``BAD_ANGLE``: then run the Python path for its error),
        samples and ticks recorded, the end time (ns), and the flags.
    """
    ev_ns, ev_t, ev_dt, ev_update, ev_mc = clock
    n_events = ev_ns.shape[0]
    M = wx.shape[0]
    sep = fcfg[F_SEP]
    traction = icfg[I_HAS_TRACTION] != 0
    limit = fcfg[F_TRACTION]
    rule = icfg[I_RULE]
    latency = icfg[I_LATENCY]
    period_ns = icfg[I_PERIOD_NS]
    limit_ns = icfg[I_LIMIT_NS]
    has_timeout = icfg[I_HAS_TIMEOUT] != 0
    timeout_ns = fcfg[F_TIMEOUT] * NS
    clamp = icfg[I_CLAMP] != 0
    max_linear = fcfg[F_MAX_LINEAR]
    max_angular = fcfg[F_MAX_ANGULAR]
    slip = icfg[I_HAS_SLIP] != 0
    has_noise = icfg[I_NOISE] != 0
    has_drops = icfg[I_DROPS] != 0
    wrap_heading = icfg[I_WRAP] != 0
    stopped_speed = fcfg[F_STOPPED_SPEED]
    align = fcfg[F_ALIGN]
    stop_tolerance = fcfg[F_STOP]
    memo = _MEMO0
    fault = (  # _move_faulty's wheels, wheel scale and slip episode
        sep,
        traction,
        limit,
        icfg[I_EPISODE] != 0,
        icfg[I_EP_START],
        icfg[I_EP_END],
        fcfg[F_SCALE0],
        fcfg[F_SCALE1],
        fcfg[F_EP_SCALE0],
        fcfg[F_EP_SCALE1],
    )
    for k in range(M):
        visits[0, k] = math.nan
        visits[1, k] = math.inf
    # -- the robot (Burger.__init__)
    time_ns = 0
    x = 0.0
    y = 0.0
    th = 0.0
    cv = 0.0
    cw = 0.0
    rcv_ns = -1  # no command received yet
    pipe_v = np.zeros(4)
    pipe_w = np.zeros(4)
    pipe_head = 0
    j0 = 0.0
    j1 = 0.0
    a0 = 0.0
    a1 = 0.0
    g0 = 0.0
    g1 = 0.0
    # The odometry delivered to the controller, kept as the message's inputs (position, heading
    # before the wrap, ground speeds, noise row) and turned into the message when a tick reads
    # it: only the last one before a tick is ever read. Message 0 is the spawn message.
    m_x = 0.0
    m_y = 0.0
    m_th = 0.0
    m_g0 = 0.0
    m_g1 = 0.0
    m_row = 0
    n_pub = 1  # messages published (the fault streams' row of the next one)
    samples[0, 0] = 0.0
    samples[1, 0] = x
    samples[2, 0] = y
    if full:
        samples[3, 0] = _wrap(th)
        samples[4, 0] = 0.5 * (g0 + g1)
        samples[5, 0] = (g1 - g0) / sep
    ns = 1
    # -- the navigator (Navigator.__init__)
    index = 0
    phase = 0  # 0 turn, 1 drive, 2 done
    first = True
    set_point = 0.0
    e_prev = 0.0
    d_prev = 0.0  # the distance controller's previous error
    heading_error = 0.0
    hyp_dx = hyp_dy = hyp_dist = math.nan  # the last distance and its legs
    atan_dx = atan_dy = atan_desired = math.nan  # the last bearing and its legs
    stopped = False
    tick = 0
    nt = 0
    e = 0  # next event
    while True:
        now_ns = tick * period_ns
        # -- robot.odometry: the last delivered message (Burger._publish, FaultyBurger._disturb)
        a = m_th - 0.0
        if not a - a == 0.0:
            return BAD_ANGLE, ns, nt, now_ns, False, False
        oth = _wrap(a)
        ox = 1.0 * (m_x - 0.0) + 0.0 * (m_y - 0.0)
        oy = -0.0 * (m_x - 0.0) + 1.0 * (m_y - 0.0)
        ov = 0.5 * (m_g0 + m_g1)
        ow = (m_g1 - m_g0) / sep
        if has_noise:
            ox = ox + noise[m_row, 0]
            oy = oy + noise[m_row, 1]
            a = oth + noise[m_row, 2]
            if not a - a == 0.0:
                return BAD_ANGLE, ns, nt, now_ns, False, False
            oth = _wrap(a)
        if phase == 2 and abs(ov) < stopped_speed and abs(ow) < stopped_speed:
            stopped = True
            break
        if now_ns >= limit_ns:
            break
        prev_index = index
        # -- Navigator.step(ox, oy, oth)
        v = 0.0
        omega = 0.0
        if phase != 2:
            tx = wx[index]
            ty = wy[index]
            dx = tx - ox
            dy = ty - oy
            # a turn in place sees the same position tick after tick: the same legs give
            # the same distance and bearing (atan2 tells -0.0 from 0.0; hypot does not)
            if dx != hyp_dx or dy != hyp_dy:
                hyp_dist = py_hypot(dx, dy)
                hyp_dx = dx
                hyp_dy = dy
            dist = hyp_dist
            if phase == 1 and dist < stop_tolerance:
                index += 1
                phase = 2 if index == M else 0
                first = True
                heading_error = 0.0
            else:
                if not (_same(dx, atan_dx) and _same(dy, atan_dy)):
                    atan_desired = math.atan2(dy, dx)
                    atan_dx = dx
                    atan_dy = dy
                desired = atan_desired
                if first:
                    set_point = desired
                    e_prev = 0.0
                    first = False
                else:
                    set_point = desired
                if wrap_heading:
                    err = _wrap(set_point - oth)
                else:
                    err = set_point - oth
                omega = kp * err + kd * (err - e_prev)
                e_prev = err
                heading_error = err
                go = True
                if phase == 0:
                    if abs(heading_error) < align:
                        phase = 1
                    else:
                        go = False
                if go:
                    derr = 0.0 - dist
                    u = kv * derr + 0.0 * (derr - d_prev)
                    d_prev = derr
                    v = -u
                    if vmax < v:
                        v = vmax
        if index != prev_index:
            visits[0, prev_index] = now_ns / NS
            visits[1, prev_index] = py_hypot(wx[prev_index] - x, wy[prev_index] - y)
        # -- robot.command(v, omega)
        if not (math.isfinite(v) and math.isfinite(omega)):
            return BAD_COMMAND, ns, nt, now_ns, False, False
        cv = v
        cw = omega
        rcv_ns = time_ns
        if full:
            commands[0, nt] = now_ns / NS
            commands[1, nt] = v
            commands[2, nt] = omega
            commands[3, nt] = heading_error
            commands[4, nt] = prev_index
        nt += 1
        tick += 1
        # -- robot.advance_to(tick * period_ns): the events up to the next tick
        t_ns = tick * period_ns
        while e < n_events and ev_ns[e] <= t_ns:
            now = ev_ns[e]
            if slip:
                x, y, th, g0, g1, memo = _move_faulty(
                    x, y, th, g0, g1, j0, j1, time_ns, now - time_ns, fault, memo
                )
            else:
                x, y, th, g0, g1, memo = _move(
                    x, y, th, g0, g1, j0, j1, ev_dt[e], sep, traction, limit, memo
                )
            time_ns = now
            if ev_update[e]:
                # _publish: the ground truth, and the message
                if not th - th == 0.0:
                    return BAD_ANGLE, ns, nt, now, False, False
                samples[0, ns] = ev_t[e]
                samples[1, ns] = x
                samples[2, ns] = y
                if full:
                    samples[3, ns] = _wrap(th)
                    samples[4, ns] = 0.5 * (g0 + g1)
                    samples[5, ns] = (g1 - g0) / sep
                ns += 1
                k = n_pub
                n_pub += 1
                if not (has_drops and drop[k]):
                    m_x = x
                    m_y = y
                    m_th = th
                    m_g0 = g0
                    m_g1 = g1
                    m_row = k
                # _update_wheels(now) with _targets(now)
                tv = cv
                tw = cw
                if latency:
                    pipe_v[(pipe_head + latency) % 4] = tv
                    pipe_w[(pipe_head + latency) % 4] = tw
                    tv = pipe_v[pipe_head]
                    tw = pipe_w[pipe_head]
                    pipe_head = (pipe_head + 1) % 4
                if has_timeout and (rcv_ns < 0 or now - rcv_ns > timeout_ns):
                    tv = 0.0
                    tw = 0.0
                if clamp:
                    tv = min(max(tv, -max_linear), max_linear)
                    tw = min(max(tw, -max_angular), max_angular)
                half = 0.5 * sep * tw
                t0 = tv - half
                t1 = tv + half
                if rule == 2 or abs(t0 - j0) < 0.01 or abs(t1 - j1) < 0.01:
                    j0 = t0
                    j1 = t1
                else:
                    mc = ev_mc[e]
                    d0 = t0 - j0
                    d0 = -mc if -mc > d0 else d0
                    d0 = mc if mc < d0 else d0
                    d1 = t1 - j1
                    d1 = -mc if -mc > d1 else d1
                    d1 = mc if mc < d1 else d1
                    if rule == 0:
                        a0 += d0
                        a1 += d1
                        j0 = a0
                        j1 = a1
                    else:
                        j0 = j0 + d0
                        j1 = j1 + d1
            e += 1
    end_ns = tick * period_ns
    timed_out = (not stopped) and end_ns >= limit_ns
    at_rest = abs(ov) < stopped_speed and abs(ow) < stopped_speed
    return OK, ns, nt, end_ns, stopped or at_rest, timed_out


#: Samples per bounding box in the grader's scans.
BOX = 32


@njit(cache=True, error_model="numpy")
def boxes(samples, ns, out):
    """Bounding boxes of the samples in blocks of :data:`BOX`: ``out`` rows xmin, xmax, ymin, ymax.

    Parameters
    ----------
    samples : numpy.ndarray
        Rows t, x, y.
    ns : int
        Samples.
    out : numpy.ndarray
        Shape (4, B) with ``B * BOX >= ns``.
    """
    nb = (ns + BOX - 1) // BOX
    for b in range(nb):
        lo = b * BOX
        hi = min(lo + BOX, ns)
        x0 = x1 = samples[1, lo]
        y0 = y1 = samples[2, lo]
        for s in range(lo + 1, hi):
            x = samples[1, s]
            y = samples[2, s]
            x0 = min(x0, x)
            x1 = max(x1, x)
            y0 = min(y0, y)
            y1 = max(y1, y)
        out[0, b] = x0
        out[1, b] = x1
        out[2, b] = y0
        out[3, b] = y1


@njit(cache=True, error_model="numpy", inline="always")
def _box_gap2(box, b, vx, vy):
    """Squared distance from (vx, vy) to block ``b``'s bounding box (0 inside it)."""
    lx = max(max(box[0, b] - vx, vx - box[1, b]), 0.0)
    ly = max(max(box[2, b] - vy, vy - box[3, b]), 0.0)
    return lx * lx + ly * ly


@njit(cache=True, error_model="numpy")
def _scan(samples, box, start, end, vx, vy, tolerance):
    """Return the closest approach to (vx, vy) in samples [start, end) and the first hit.

    The hit is the first sample closer than ``tolerance`` (-1 if none); distances are the C
    library's ``hypot``, as numpy's. The first pass finds the least squared distance q and
    the hit (``hypot`` only where q is within a hair of the tolerance); the second takes
    ``hypot`` of the samples whose q is within 1e-6 of the least, the only ones that can hold
    the least ``hypot`` (q and ``hypot`` agree to a few ulps). Blocks whose bounding box is
    farther are skipped in both passes.
    """
    margin = 1.0 + 1e-6
    near2 = tolerance * tolerance * margin
    best_q = math.inf
    hit = -1
    s = start
    while s < end:
        b = s // BOX
        stop = min((b + 1) * BOX, end)
        if s == b * BOX and best_q < math.inf:
            gap2 = _box_gap2(box, b, vx, vy)
            if gap2 > best_q * margin and (hit >= 0 or gap2 > near2):
                s = stop
                continue
        for q_ in range(s, stop):
            dx = samples[1, q_] - vx
            dy = samples[2, q_] - vy
            q = dx * dx + dy * dy
            if q < best_q:
                best_q = q
            if hit < 0 and q <= near2 and math.hypot(dx, dy) < tolerance:
                hit = q_
        s = stop
    if best_q == math.inf:
        return math.inf, hit
    limit = best_q * margin
    best = math.inf
    last_dx = last_dy = math.nan
    s = start
    while s < end:
        b = s // BOX
        stop = min((b + 1) * BOX, end)
        if s == b * BOX and _box_gap2(box, b, vx, vy) > limit:
            s = stop
            continue
        for q_ in range(s, stop):
            dx = samples[1, q_] - vx
            dy = samples[2, q_] - vy
            if dx * dx + dy * dy <= limit and (dx != last_dx or dy != last_dy):
                # (a robot turning in place repeats its position: its hypot is known)
                last_dx = dx
                last_dy = dy
                d = math.hypot(dx, dy)
                if d < best:
                    best = d
        s = stop
    return best, hit


@njit(cache=True, error_model="numpy")
def closest(samples, ns, box, wx, wy, visits):
    """Fill in the closest approach of the waypoints the navigator did not reach.

    As ``run_mission`` reports them: the least ``numpy.hypot`` over all samples.

    Parameters
    ----------
    samples : numpy.ndarray
        Rows t, x, y.
    ns : int
        Samples.
    box : numpy.ndarray
        Their bounding boxes (:func:`boxes`).
    wx, wy : numpy.ndarray
        Waypoints (m).
    visits : numpy.ndarray
        Shape (2, M), from :func:`fly`; row 1 is filled in where row 0 is NaN.
    """
    for k in range(wx.shape[0]):
        if math.isnan(visits[0, k]):
            visits[1, k] = _scan(samples, box, 0, ns, wx[k], wy[k], 0.0)[0]


@njit(cache=True, error_model="numpy")
def grade_samples(samples, ns, box, wx, wy, tolerance, time_limit, timed_out, out):
    """``grading.grade`` of the first ``ns`` samples (t, x, y rows): the per-vertex verdict.

    Parameters
    ----------
    samples : numpy.ndarray
        Rows t (s), x, y (m).
    ns : int
        Samples to grade.
    box : numpy.ndarray
        Their bounding boxes (:func:`boxes`).
    wx, wy : numpy.ndarray
        Vertices (m).
    tolerance, time_limit : float
        As ``grade``'s.
    timed_out : bool
        As ``grade``'s.
    out : numpy.ndarray
        Shape (3, M): receives reached (1.0 or 0.0), the closest approach in the window (inf
        if empty) and the time reached (NaN if not).
    """
    M = wx.shape[0]
    end = ns
    t0 = samples[0, 0]
    if timed_out and samples[0, ns - 1] - t0 > time_limit:
        end = 0
        while end < ns and samples[0, end] - t0 <= time_limit:
            end += 1
    x0 = samples[1, 0]
    y0 = samples[2, 0]
    window = end
    reach2 = tolerance * tolerance * (1.0 - 1e-6)
    for s in range(end):
        dx = samples[1, s] - x0
        dy = samples[2, s] - y0
        if dx * dx + dy * dy >= reach2 and math.hypot(dx, dy) >= tolerance:
            window = s
            break
    for k in range(M):
        best, hit = _scan(samples, box, window, end, wx[k], wy[k], tolerance)
        out[1, k] = best
        if hit >= 0:
            out[0, k] = 1.0
            out[2, k] = samples[0, hit] - t0
            window = hit + 1
        else:
            out[0, k] = 0.0
            out[2, k] = math.nan


@njit(cache=True, error_model="numpy", parallel=True)
def fly_batch(gains, wx, wy, fcfg, icfg, clock, noise, drop, size, results, visits, grades):
    """Fly and grade many missions, in parallel over numba's threads.

    Parameters
    ----------
    gains : numpy.ndarray
        Shape (N, 9): kp, kd, kv, max_speed, the wheel scales (left, right) and whether slip,
        noise and drops act (1.0 or 0.0), for each mission.
    wx, wy : numpy.ndarray
        Waypoints (m).
    fcfg, icfg : numpy.ndarray
        Configuration, as for :func:`fly` (the wheel scales and the slip, noise and drop flags
        come from ``gains``).
    clock : tuple of numpy.ndarray
        The event schedule from :func:`schedule`.
    noise, drop : numpy.ndarray
        Shape (N, K, 3) and (N, K): each mission's noise and drops (K may be 0 without).
    size : int
        Sample buffer length (more than the updates of a whole run).
    results : numpy.ndarray
        Shape (N, 5), int64: receives status, end time (ns), stopped, timed out, ticks.
    visits : numpy.ndarray
        Shape (N, 2, M): reach time and distance, as :func:`fly`.
    grades : numpy.ndarray
        Shape (N, 3, M): the grader's verdict, as :func:`grade_samples`.
    """
    n = gains.shape[0]
    lanes = min(n, 64)
    # 64 lanes, each a buffer and every 64th mission: the threads share the missions evenly
    # however the slow ones (time-outs) cluster in the gain plane
    for lane in prange(lanes):
        f = fcfg.copy()
        c = icfg.copy()
        samples = np.empty((3, size))
        box = np.empty((4, (size + BOX - 1) // BOX))
        commands = np.empty((5, 1))
        for i in range(lane, n, lanes):
            f[F_SCALE0] = gains[i, 4]
            f[F_SCALE1] = gains[i, 5]
            c[I_HAS_SLIP] = gains[i, 6] != 0.0
            c[I_NOISE] = gains[i, 7] != 0.0
            c[I_DROPS] = gains[i, 8] != 0.0
            status, ns, nt, end_ns, stopped, timed_out = fly(
                gains[i, 0],
                gains[i, 1],
                gains[i, 2],
                gains[i, 3],
                wx,
                wy,
                f,
                c,
                clock,
                noise[i],
                drop[i],
                samples,
                False,
                commands,
                visits[i],
            )
            results[i, 0] = status
            results[i, 1] = end_ns
            results[i, 2] = 1 if stopped else 0
            results[i, 3] = 1 if timed_out else 0
            results[i, 4] = nt
            if status == OK:
                boxes(samples, ns, box)
                closest(samples, ns, box, wx, wy, visits[i])
                grade_samples(
                    samples,
                    ns,
                    box,
                    wx,
                    wy,
                    fcfg[F_TOLERANCE],
                    fcfg[F_TIME_LIMIT],
                    timed_out,
                    grades[i],
                )


# ---------------------------------------------------------------------------------------------
# The Python side: configuration arrays and buffers
# ---------------------------------------------------------------------------------------------


def configure(
    profile,
    geometry,
    *,
    dt: float,
    time_limit: float,
    align_tolerance: float,
    stop_tolerance: float,
    stopped_speed: float,
    tolerance: float = 0.1,
    faults=None,
    wrap_heading: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Return the ``(fcfg, icfg)`` arrays of a mission.

    Parameters
    ----------
    profile : turtlesim2d.model.Profile
        The robot profile.
    geometry : turtlesim2d.model.Geometry
        Wheel separation and limits.
    dt, time_limit : float
        Control period and time limit (s).
    align_tolerance, stop_tolerance : float
        The navigator's thresholds (rad, m).
    stopped_speed : float
        Speed below which the robot is at rest (m/s and rad/s).
    tolerance : float, optional
        The grader's tolerance (m).
    faults : turtlesim2d.faults.Faults, optional
        Faults without latency (wheel scale, slip episode, noise and drops flags).
    wrap_heading : bool, optional
        Wrap the heading error (``Navigator``'s flag).

    Returns
    -------
    fcfg, icfg : numpy.ndarray
        float64 and int64 arrays, indexed by this module's ``F_*`` and ``I_*`` slots.
    """
    f = np.zeros(F_SIZE)
    i = np.zeros(I_SIZE, dtype=np.int64)
    f[F_SEP] = geometry.wheel_separation
    f[F_MAX_LINEAR] = geometry.max_linear
    f[F_MAX_ANGULAR] = geometry.max_angular
    f[F_ACCELERATION] = profile.wheel_acceleration
    f[F_TRACTION] = profile.traction_limit if profile.traction_limit is not None else 0.0
    f[F_TIMEOUT] = profile.command_timeout if profile.command_timeout is not None else 0.0
    f[F_ALIGN] = align_tolerance
    f[F_STOP] = stop_tolerance
    f[F_STOPPED_SPEED] = stopped_speed
    f[F_SCALE0] = f[F_SCALE1] = 1.0
    f[F_EP_SCALE0] = f[F_EP_SCALE1] = 1.0
    f[F_TOLERANCE] = tolerance
    f[F_TIME_LIMIT] = time_limit
    i[I_CLAMP] = bool(profile.clamp)
    i[I_RULE] = RULES[profile.wheel_rule]
    i[I_LATENCY] = profile.command_latency
    i[I_UPDATE_NS] = round(NS / profile.update_rate)
    i[I_PHYSICS_NS] = round(NS * profile.physics_step)
    i[I_PERIOD_NS] = round(dt * NS)
    i[I_LIMIT_NS] = round(time_limit * NS)
    i[I_HAS_TIMEOUT] = profile.command_timeout is not None
    i[I_HAS_TRACTION] = profile.traction_limit is not None
    i[I_WRAP] = bool(wrap_heading)
    if faults is not None:
        f[F_SCALE0], f[F_SCALE1] = faults.wheel_scale
        i[I_HAS_SLIP] = faults.has_slip
        ep = faults.slip
        if ep is not None and ep.duration > 0:
            i[I_EPISODE] = 1
            i[I_EP_START] = round(ep.start * NS)
            i[I_EP_END] = round(ep.end * NS)
            f[F_EP_SCALE0], f[F_EP_SCALE1] = ep.scale
        i[I_NOISE] = faults.has_noise
        i[I_DROPS] = faults.drop_probability > 0
    return f, i


@functools.lru_cache(maxsize=16)
def _schedule(update_ns: int, physics_ns: int, period_ns: int, limit_ns: int, acceleration: float):
    n_ticks = -(-limit_ns // period_ns)
    end_ns = n_ticks * period_ns
    events: dict[int, float] = {}
    last = 0
    nxt = -(-(update_ns + 1) // physics_ns) * physics_ns
    while nxt <= end_ns:  # Burger._schedule and the ramp limit of _update_wheels
        events[nxt] = acceleration * (nxt - last) / NS
        last += update_ns
        nxt = -(-(last + update_ns + 1) // physics_ns) * physics_ns
    ticks = {k * period_ns for k in range(1, n_ticks + 1)}
    times = sorted(set(events) | ticks)
    prev = [0, *times[:-1]]
    ev_ns = np.array(times, dtype=np.int64)
    ev_t = np.array([t / NS for t in times])
    ev_dt = np.array([(t - p) / NS for t, p in zip(times, prev, strict=True)])
    ev_update = np.array([t in events for t in times], dtype=np.bool_)
    ev_mc = np.array([events.get(t, 0.0) for t in times])
    for a in (ev_ns, ev_t, ev_dt, ev_update, ev_mc):
        a.setflags(write=False)
    return ev_ns, ev_t, ev_dt, ev_update, ev_mc


def schedule(fcfg: np.ndarray, icfg: np.ndarray) -> tuple[np.ndarray, ...]:
    """Return the run's events: the plugin's updates and the control ticks, in time order.

    The schedule depends on the clock only (``Burger._schedule``): the updates at the first
    physics step more than one update period after the last nominal update, and the ticks
    every control period up to the first at or after the time limit.

    Parameters
    ----------
    fcfg, icfg : numpy.ndarray
        The configuration from :func:`configure`.

    Returns
    -------
    ev_ns, ev_t, ev_dt, ev_update, ev_mc : numpy.ndarray
        Event times (ns, and s as ``t_ns / 1e9``), the step from the previous event (s, as
        ``dt_ns / 1e9``), whether the event is a plugin update, and the update's ramp limit
        (m/s).
    """
    return _schedule(
        int(icfg[I_UPDATE_NS]),
        int(icfg[I_PHYSICS_NS]),
        int(icfg[I_PERIOD_NS]),
        int(icfg[I_LIMIT_NS]),
        float(fcfg[F_ACCELERATION]),
    )


def buffer_sizes(icfg: np.ndarray) -> tuple[int, int, int]:
    """Return (samples, ticks, fault-stream rows) that a whole run can need.

    Parameters
    ----------
    icfg : numpy.ndarray
        The integer configuration.

    Returns
    -------
    samples, ticks, messages : int
        Upper bounds: updates plus the spawn sample, control ticks, odometry messages.
    """
    period = int(icfg[I_PERIOD_NS])
    limit = int(icfg[I_LIMIT_NS])
    n_ticks = -(-limit // period)
    end_ns = n_ticks * period
    # updates are more than one update period apart: at most end / period of them
    samples = end_ns // int(icfg[I_UPDATE_NS]) + 2
    return samples, n_ticks + 1, samples


NO_NOISE = np.zeros((0, 3))
NO_DROPS = np.zeros(0, dtype=np.bool_)


def streams(faults, rows: int) -> tuple[np.ndarray, np.ndarray]:
    """Return the noise (rows, 3) and drops (rows,) of a run, from ``FaultStreams``.

    Parameters
    ----------
    faults : turtlesim2d.faults.Faults or None
        The faults and their seed.
    rows : int
        Messages to draw for.

    Returns
    -------
    noise, drop : numpy.ndarray
        Empty arrays where the faults have no noise or no drops.
    """
    if faults is None or not (faults.has_noise or faults.drop_probability > 0):
        return NO_NOISE, NO_DROPS
    from turtlesim2d.faults import FaultStreams

    s = FaultStreams(faults)
    noise = np.ascontiguousarray(s.noise(rows)) if faults.has_noise else NO_NOISE
    drop = np.ascontiguousarray(s.dropped(rows)) if faults.drop_probability > 0 else NO_DROPS
    return noise, drop

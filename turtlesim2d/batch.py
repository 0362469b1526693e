"""Many square missions at once: :func:`~turtlesim2d.mission.run_mission` vectorised with numpy.

:func:`run_batch` flies the same mission for N gain sets (and, with :class:`~turtlesim2d.faults.
Faults`, N noise seeds) side by side, one numpy array element per mission, with the semantics
of :mod:`turtlesim2d.mission` and :mod:`turtlesim2d.model`:

* the 10 Hz turn-then-drive navigator (wrapped heading PD, P on distance capped at
  ``max_speed``, ``align_tolerance``, ``stop_tolerance``, the stop at the end, the 240 s limit);
* the robot: the 30 Hz plugin updates on the 1 kHz physics grid, both profiles (``gazebo``: the
  plugin's wheel rule with its stale accumulator, the ramp, the traction limit's piecewise arcs,
  no clamp, the held command; ``burger``: clamp, 0.5 s command timeout), every
  :class:`~turtlesim2d.model.Profile` option (``wheel_rule``, ``traction_limit``,
  ``command_latency``, ...);
* the faults that act on the robot or its odometry: odometry noise and dropped messages drawn
  from the same per-seed streams as :class:`~turtlesim2d.faults.FaultyBurger`, the wheels'
  ground-speed scale and a slip episode. (Command and odometry *latency* are not vectorised:
  use ``run_mission(robot=FaultyBurger(...))`` for those.)

For each mission it returns what :class:`~turtlesim2d.mission.MissionResult` holds about the
outcome (when and how close each waypoint was reached, mission time, timed out, stopped) and
what :func:`~turtlesim2d.grading.grade` says of the full-rate ground truth (vertices reached in
order, closest approach per vertex, score), without keeping any trajectory.

How close to :func:`run_mission`
--------------------------------
The arithmetic is the model's, piece by piece and in the model's order (the headings are the
same sums ``th + 2 half``, the positions the same sums of chords), with differences at the
level of the last bit: numpy's ``arctan2`` may differ from :mod:`math`'s by one ulp, distances
are ``sqrt(dx^2 + dy^2)`` rather than ``hypot``, and a chord's direction ``exp(i (th + half))``
comes from the previous one by a unit rotation (a series for small angles, error below 5e-15)
instead of ``cos`` and ``sin`` of the heading (re-synchronised with the heading every chunk).
On missions that converge this is invisible: waypoint times are identical and distances
agree to about 1e-13 m (the tests check 1e-9 m on random gain sets under both profiles, with
faults, and on awkward waypoint lists). Where the loop is unstable the motion is chaotic, and
differences of 1e-16 grow until the two runs are different samples of the same chaos: the same
kind of verdict (a time-out stuck at the same vertex), not the same closest approaches.

Cost
----
Between two control ticks the wheels do not depend on the pose, so each tick interval is two
phases: the wheel updates and the ground speeds of each segment, in order, then the pose along
all the segments at once. A segment is one arc for every mission whose wheels each slip
throughout it or not at all (about nine in ten); only the missions where a wheel catches up
inside a segment are split into the model's traction pieces, on those missions alone. Missions
that end drop out of the arrays at the next chunk (every ``chunk`` ticks): a finished mission
stops costing time. The grader's checks run once a chunk on a bounding box of each mission's
samples, and on the samples themselves only where a tolerance may be crossed, in blocks of
columns (entries and segment minima as whole-array reductions where no two tolerances
overlap, sample by sample where they do). Memory, measured with tracemalloc on the 100 x 100
gazebo grid: 50 MB at the peak, about 5 kB a mission (the chunk's samples, 1.5 kB a mission at
the default 32 ticks; the arcs of one tick; the grader's blocks and per-mission event lists).
With noise or drops, add 32 kB a mission for the current block of random numbers.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from turtlesim2d.assignment import (
    CONTROL_RATE,
    POINTS_ON_TIME,
    POINTS_PER_VERTEX,
    SQUARE,
    TIME_LIMIT,
    TOLERANCE,
)
from turtlesim2d.errors import InputError
from turtlesim2d.faults import BLOCK, Faults
from turtlesim2d.mission import DEFAULT_GAINS, STOPPED_SPEED, Gains, validate_waypoints
from turtlesim2d.model import BURGER, NS_PER_S, Geometry, Profile, get_profile

__all__ = ["BatchResult", "run_batch"]

_TWO_PI = 2.0 * math.pi
_PI = math.pi
#: 2 pi = _C1 + _C2, with _C1 short enough that whole multiples of it are exact.
_C1 = 6.28125
_C2 = _TWO_PI - _C1
#: Arcs whose half-angle is below this use the series rotation (error < 5e-16).
_SERIES_LIMIT = 0.06
#: Batches at least this large split a segment into traction pieces only for the missions
#: whose wheels stop slipping inside it (smaller ones split every mission).
_SPARSE_FROM = 256
#: Columns graded sample by sample at a time (bounds the grader's temporary arrays).
_GRADE_BLOCK = 1024
#: Below this many missions a part is not worth a worker process.
_MIN_PER_WORKER = 200


# ---------------------------------------------------------------------------------------------
# Result
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class BatchResult:
    """The outcome of :func:`run_batch`: one row per mission.

    Attributes
    ----------
    kp, kd, kv, max_speed : numpy.ndarray
        The gains of each mission, shape (N,).
    seed : numpy.ndarray or None
        The fault seed of each mission (None without faults).
    waypoints : tuple of (float, float)
        The waypoints, in order.
    profile : Profile
        The robot profile.
    faults : Faults or None
        The faults (their ``seed`` is replaced by each mission's ``seed``).
    mission_time : numpy.ndarray
        Simulated time at the end of each run (s), as ``MissionResult.mission_time``.
    timed_out, stopped : numpy.ndarray of bool
        As ``MissionResult.timed_out`` and ``MissionResult.stopped``.
    visit_time : numpy.ndarray
        Shape (N, M): when the navigator reached each waypoint (s), NaN if it did not
        (``WaypointVisit.time``).
    visit_distance : numpy.ndarray
        Shape (N, M): true distance at that moment (m), or the closest approach of the whole
        run if the waypoint was not reached (``WaypointVisit.distance``).
    vertex_reached : numpy.ndarray of bool
        Shape (N, M): the grader's verdict per vertex (in order, 0.1 m, the start is no visit).
    vertex_distance : numpy.ndarray
        Shape (N, M): the grader's closest approach in each vertex's search window (m), inf for
        an empty window (``VertexResult.min_distance``).
    vertex_time : numpy.ndarray
        Shape (N, M): when the grader counted each vertex (s), NaN if not.
    tolerance : float
        The grader's tolerance (m).
    stats : dict
        Wall time, mission-ticks simulated, workers and memory of the run.
    """

    kp: np.ndarray
    kd: np.ndarray
    kv: np.ndarray
    max_speed: np.ndarray
    seed: np.ndarray | None
    waypoints: tuple[tuple[float, float], ...]
    profile: Profile
    faults: Faults | tuple[Faults, ...] | None
    mission_time: np.ndarray
    timed_out: np.ndarray
    stopped: np.ndarray
    visit_time: np.ndarray
    visit_distance: np.ndarray
    vertex_reached: np.ndarray
    vertex_distance: np.ndarray
    vertex_time: np.ndarray
    tolerance: float = TOLERANCE
    stats: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.kp.shape[0])

    @property
    def vertices_reached(self) -> np.ndarray:
        """Vertices the grader counted, per mission (``Grade.vertices_reached``)."""
        return self.vertex_reached.sum(axis=1)

    @property
    def on_time(self) -> np.ndarray:
        """True where the mission finished by itself within the time limit."""
        return ~self.timed_out

    @property
    def score(self) -> np.ndarray:
        """Autograded points per mission (``Grade.score``: 12.5 a vertex + 10 on time)."""
        return self.vertices_reached * POINTS_PER_VERTEX + np.where(
            self.on_time, POINTS_ON_TIME, 0.0
        )

    @property
    def max_score(self) -> float:
        """Points available (60 for the square)."""
        return len(self.waypoints) * POINTS_PER_VERTEX + POINTS_ON_TIME

    @property
    def worst_error(self) -> np.ndarray:
        """The largest of the grader's closest approaches over the vertices, per mission (m)."""
        return self.vertex_distance.max(axis=1)

    @property
    def passed(self) -> np.ndarray:
        """True where every vertex counted and the mission ended on time."""
        return self.vertex_reached.all(axis=1) & self.on_time

    def row(self, i: int) -> dict[str, Any]:
        """Return mission ``i`` as a JSON-ready dict.

        Parameters
        ----------
        i : int
            Mission index.

        Returns
        -------
        dict
            Gains, time, flags, visits and the grader's per-vertex results.
        """
        i = int(i)

        def f(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        return {
            "kp": float(self.kp[i]),
            "kd": float(self.kd[i]),
            "kv": float(self.kv[i]),
            "max_speed": float(self.max_speed[i]),
            "seed": None if self.seed is None else int(self.seed[i]),
            "mission_time": float(self.mission_time[i]),
            "timed_out": bool(self.timed_out[i]),
            "stopped": bool(self.stopped[i]),
            "visits": [
                {"time": f(t), "distance": f(d)}
                for t, d in zip(self.visit_time[i], self.visit_distance[i], strict=True)
            ],
            "vertices": [
                {"reached": bool(r), "min_distance": f(d), "time": f(t)}
                for r, d, t in zip(
                    self.vertex_reached[i],
                    self.vertex_distance[i],
                    self.vertex_time[i],
                    strict=True,
                )
            ],
            "vertices_reached": int(self.vertices_reached[i]),
            "score": float(self.score[i]),
        }


# ---------------------------------------------------------------------------------------------
# The common clock: plugin updates, control ticks and slip boundaries
# ---------------------------------------------------------------------------------------------

_UPDATE, _TICK = 1, 2


@dataclass(frozen=True)
class _Clock:
    times: np.ndarray  # event times (ns), increasing
    kinds: np.ndarray  # bit set of _UPDATE / _TICK (0: a slip boundary, move only)
    max_change: np.ndarray  # per event: the plugin's ramp limit at an update (m/s)
    n_ticks: int  # ticks 0 .. n_ticks - 1 may command; tick n_ticks is the time limit
    period_ns: int
    limit_ns: int
    sample_times: np.ndarray  # spawn (0) and every update, s


def _clock(profile: Profile, dt: float, time_limit: float, cuts: Sequence[int]) -> _Clock:
    period_ns = round(dt * NS_PER_S)
    limit_ns = round(time_limit * NS_PER_S)
    n_ticks = -(-limit_ns // period_ns)  # ticks k with k * period < limit command
    end_ns = n_ticks * period_ns
    # The plugin's schedule, exactly as Burger._schedule runs it.
    up_ns = round(NS_PER_S / profile.update_rate)
    phys_ns = round(NS_PER_S * profile.physics_step)

    def schedule(last: int) -> int:
        earliest = last + up_ns + 1
        return -(-earliest // phys_ns) * phys_ns

    events: dict[int, list] = {}
    last, nxt = 0, schedule(0)
    while nxt <= end_ns:
        mc = profile.wheel_acceleration * (nxt - last) / NS_PER_S
        events[nxt] = [_UPDATE, mc]
        last += up_ns
        nxt = schedule(last)
    for k in range(n_ticks + 1):
        t = k * period_ns
        events.setdefault(t, [0, 0.0])[0] |= _TICK
    for c in cuts:
        if 0 < c < end_ns:
            events.setdefault(int(c), [0, 0.0])
    times = np.array(sorted(events), dtype=np.int64)
    kinds = np.array([events[t][0] for t in times], dtype=np.int64)
    max_change = np.array([events[t][1] for t in times])
    upd = times[(kinds & _UPDATE) > 0]
    return _Clock(
        times=times,
        kinds=kinds,
        max_change=max_change,
        n_ticks=n_ticks,
        period_ns=period_ns,
        limit_ns=limit_ns,
        sample_times=np.concatenate([[0.0], upd / NS_PER_S]),
    )


# ---------------------------------------------------------------------------------------------
# Vectorised pieces of the model
# ---------------------------------------------------------------------------------------------


def _wrap(a: np.ndarray) -> np.ndarray:
    """``wrap_angle`` for arrays of unwrapped headings, to within an ulp of ``a``.

    ``a - 2 pi q`` with ``q`` the nearest whole number of turns, in two steps (Cody and
    Waite) so that ``q 2 pi`` adds no rounding of its own; then into [-pi, pi).
    """
    q = np.rint(a * (1.0 / _TWO_PI))
    r = a - q * _C1
    r -= q * _C2
    return _wrap_small(r)


def _wrap_small(a: np.ndarray) -> np.ndarray:
    """``wrap_angle`` exactly for |a| < 3 pi (a heading difference); ``a`` is overwritten."""
    np.subtract(a, _TWO_PI, out=a, where=a >= _PI)  # exact (Sterbenz)
    np.add(a, _TWO_PI, out=a, where=a < -_PI)
    return a


def _arcs(S: np.ndarray, H: np.ndarray, half_dt) -> tuple[np.ndarray, np.ndarray]:
    """Return ``exp(i h)`` and the chord ``v dt sinc(h)`` of arcs with half-angles ``h``.

    ``S`` is the sum of the wheels' mean speeds (``2 v``) and ``half_dt`` half the arcs'
    lengths. ``exp(i h)`` and ``sinc(h) = sin(h) / h`` come from their series where
    ``|h| <= 0.06`` (truncation errors below 5e-16 in sinc, 5e-15 in cos), from ``cos`` and
    ``sin`` beyond.
    """
    H2 = H * H
    t = H2 * (1 / 5040)
    np.subtract(1 / 120, t, out=t)
    t *= H2
    np.subtract(1 / 6, t, out=t)
    t *= H2
    sinc = np.subtract(1.0, t, out=t)
    E = np.empty(H.shape, dtype=np.complex128)
    c = np.multiply(H2, 1 / 40320, out=E.real)
    np.subtract(1 / 720, c, out=c)
    c *= H2
    np.subtract(1 / 24, c, out=c)
    c *= H2
    np.subtract(0.5, c, out=c)
    c *= H2
    np.subtract(1.0, c, out=c)
    np.multiply(H, sinc, out=E.imag)
    big = np.flatnonzero(H2 > _SERIES_LIMIT * _SERIES_LIMIT)
    if big.size:
        hb = np.take(H, big)
        sb = np.sin(hb)
        flat = E.reshape(-1)
        flat.real[big] = np.cos(hb)
        flat.imag[big] = sb
        sb /= hb
        sinc.reshape(-1)[big] = sb
    chord = np.multiply(S, half_dt)  # v dt
    chord *= sinc
    return E, chord


# ---------------------------------------------------------------------------------------------
# The simulation of one part (a contiguous slice of the missions)
# ---------------------------------------------------------------------------------------------


@dataclass
class _Config:
    waypoints: np.ndarray  # (M, 2)
    profile: Profile
    geometry: Geometry
    dt: float
    time_limit: float
    align_tolerance: float
    stop_tolerance: float
    tolerance: float
    episode: tuple[int, int, tuple[float, float]] | None  # a common slip episode (ns, ns, scale)
    chunk: int


@dataclass
class _FaultArrays:
    """Per-mission faults: ground-speed scales, noise std, drop probability, seeds."""

    scale: np.ndarray | None  # (n, 2)
    std: np.ndarray | None  # (n, 3)
    p_drop: np.ndarray | None  # (n,)
    seeds: np.ndarray | None  # (n,)

    def part(self, a: int, b: int) -> _FaultArrays:
        """Return the faults of missions a .. b - 1."""
        return _FaultArrays(
            *(
                None if v is None else v[a:b]
                for v in (self.scale, self.std, self.p_drop, self.seeds)
            )
        )


@dataclass
class _Out:
    mission_time: np.ndarray
    timed_out: np.ndarray
    stopped: np.ndarray
    visit_time: np.ndarray
    visit_distance: np.ndarray
    vertex_reached: np.ndarray
    vertex_distance: np.ndarray
    vertex_time: np.ndarray
    mission_ticks: int


def _simulate(
    cfg: _Config,
    kp: np.ndarray,
    kd: np.ndarray,
    kv: np.ndarray,
    vmax: np.ndarray,
    fa: _FaultArrays,
    progress: Callable[[int], None] | None = None,
) -> _Out:
    with np.errstate(all="ignore"):
        return _Simulation(cfg, kp, kd, kv, vmax, fa, progress).run()


#: Per-mission state arrays with the mission along the last axis, compacted together.
_COLUMNS = (
    "ids",
    "kp",
    "kd",
    "kv",
    "vmax",
    "x",
    "y",
    "th",
    "z",
    "G",
    "J",
    "A",
    "cv",
    "cw",
    "index",
    "phase",
    "first",
    "eprev",
    "alive",
    "ox",
    "oy",
    "oth",
    "oG",
    "started",
    "pending",
    "seg_start",
    "kmin",
    "in_prev",
    "segmin",
)


class _Simulation:
    """State of the active missions; the arrays shrink as missions end.

    Between two control ticks the wheels do not depend on the pose, so each tick interval
    runs in two phases: the wheel updates and the ground speeds of every segment, one after
    the other (each segment a row of mean wheel speeds, one arc; the few missions whose
    wheel stops slipping inside it get the model's three pieces), then the pose along all
    the segments (headings summed exactly as the model adds them; directions by products of
    unit rotations; positions summed chord after chord).
    """

    def __init__(self, cfg, kp, kd, kv, vmax, fa, progress):
        self.cfg = cfg
        self.progress = progress
        prof = cfg.profile
        n = kp.shape[0]
        self.N = n
        wp = cfg.waypoints
        self.M = wp.shape[0]
        self.WX, self.WY = wp[:, 0].copy(), wp[:, 1].copy()
        self.sep = cfg.geometry.wheel_separation
        self.half_sep = 0.5 * self.sep
        self.limit = prof.traction_limit
        self.rule = prof.wheel_rule
        # --- faults (per mission, plus a common slip episode)
        self.scale = None if fa.scale is None else np.ascontiguousarray(fa.scale.T)  # (2, n)
        self.slip = cfg.episode
        cuts = [] if self.slip is None else [self.slip[0], self.slip[1]]
        self.std = fa.std
        self.p_drop = fa.p_drop
        self.noise = self.std is not None
        self.drops = self.p_drop is not None
        self.clock = _clock(prof, cfg.dt, cfg.time_limit, cuts)
        # --- per-mission state
        z = np.zeros(n)
        self.ids = np.arange(n)
        self.kp, self.kd, self.kv, self.vmax = kp, kd, kv, vmax
        self.x, self.y, self.th = z.copy(), z.copy(), z.copy()
        self.z = np.ones(n, dtype=np.complex128)  # exp(i th)
        self.G = np.zeros((2, n))  # ground speeds of the left and right wheel (m/s)
        self.J = np.zeros((2, n))  # joint (set) speeds
        self.A = np.zeros((2, n))  # the plugin's accumulators
        self.cv, self.cw = z.copy(), z.copy()  # held command (v, omega)
        self.pipe = [(z.copy(), z.copy()) for _ in range(prof.command_latency)]
        self.index = np.zeros(n, dtype=np.int64)
        self.phase = np.zeros(n, dtype=np.int8)  # 0 turn, 1 drive, 2 done
        self.first = np.ones(n, dtype=bool)
        self.eprev = z.copy()
        self.alive = np.ones(n, dtype=bool)
        # delivered odometry: pose and the ground speeds the message's twist comes from
        self.ox, self.oy, self.oth = z.copy(), z.copy(), z.copy()
        self.oG = np.zeros((2, n))
        self.settled = False  # last wheel update snapped every wheel to unchanged targets
        self.targets: np.ndarray | None = None
        # --- outputs, by original index
        M = self.M
        self.out_time = np.full(n, np.nan)
        self.out_timed_out = np.zeros(n, dtype=bool)
        self.out_stopped = np.zeros(n, dtype=bool)
        self.visit_time = np.full((n, M), np.nan)
        self.visit_dist = np.full((n, M), np.nan)
        self.end_sample = np.full(n, -1, dtype=np.int64)
        # --- the grader's bookkeeping
        self.tol2 = cfg.tolerance * cfg.tolerance
        # whether two vertices' tolerances may overlap (with a margin for rounding)
        gap = np.hypot(wp[:, None, 0] - wp[None, :, 0], wp[:, None, 1] - wp[None, :, 1])
        gap[np.arange(self.M), np.arange(self.M)] = np.inf
        self.overlapping = bool((gap <= 2.0 * cfg.tolerance * (1.0 + 1e-6)).any())
        self.started = np.zeros(n, dtype=bool)
        self.in_prev = np.zeros((M, n), dtype=bool)
        self.pending = np.zeros(n, dtype=bool)  # a segment starts at the next sample
        self.segmin = np.full((M, n), np.inf)  # min d^2 since the segment began
        self.seg_start = np.zeros(n, dtype=np.int64)
        self.kmin = np.full(n, -1, dtype=np.int64)  # lowest vertex entering at the last sample
        # per original mission: closed segments [(start, mins)], entries [(sample, vertex)]
        self.segments: list[list] = [[] for _ in range(n)]
        self.entries: list[list] = [[] for _ in range(n)]
        self.start_index = np.full(n, -1, dtype=np.int64)
        self.final_segmin = np.full((n, M), np.inf)
        self.final_seg_start = np.zeros(n, dtype=np.int64)
        self.buf = np.empty((2, 3 * cfg.chunk + 2, n))  # the samples since the last grading
        self.buf_count = 0
        self.buf_first = 0  # global index of the buffer's first sample
        self.n_samples = 0  # samples so far (the spawn sample is number 0)
        self.mission_ticks = 0
        self.last_cmd_ns: int | None = None
        # --- random streams (FaultStreams' layout, one generator pair per mission)
        if self.noise or self.drops:
            seeds = fa.seeds
            assert seeds is not None
            self.rng_noise = []
            self.rng_drop = []
            for sd in seeds:
                a, b = np.random.SeedSequence(int(sd)).spawn(2)
                self.rng_noise.append(np.random.default_rng(a))
                self.rng_drop.append(np.random.default_rng(b))
            self.block = -1
            self._draw_block(0)
        # the spawn message (sample 0)
        self._record_sample(self.x, self.y)
        self._publish(0, self.x, self.y, self.th, self.G, read=True)

    # -- random numbers --------------------------------------------------------------
    def _draw_block(self, b: int) -> None:
        n = self.ids.shape[0]
        if self.noise:
            self.noise_block = np.zeros((n, BLOCK, 3))
            for i, g in enumerate(self.rng_noise):
                std = self.std[i]
                if std.any():  # FaultStreams draws only when there is noise
                    self.noise_block[i] = g.standard_normal((BLOCK, 3)) * std
        if self.drops:
            self.drop_block = np.zeros((n, BLOCK), dtype=bool)
            for i, g in enumerate(self.rng_drop):
                p = self.p_drop[i]
                if p > 0:
                    self.drop_block[i] = g.random(BLOCK) < p
            if b == 0:
                self.drop_block[:, 0] = False
        self.block = b

    # -- the robot, phase 1: wheels and traction pieces ------------------------------
    def _scaled_joints(self, t_ns: int) -> np.ndarray:
        """Return the joint speeds times each wheel's ground-speed factor at ``t_ns``."""
        J = self.J
        ep = self.slip
        if ep is not None and ep[0] <= t_ns < ep[1]:
            if self.scale is None:
                return J * np.array([[ep[2][0]], [ep[2][1]]])
            return J * (self.scale * np.array([[ep[2][0]], [ep[2][1]]]))
        if self.scale is None:
            return J
        return J * self.scale

    def _segment(self, t0_ns: int, dt_ns: int, mean: np.ndarray, r: int, split: list) -> float:
        """Run the ground speeds over one segment between events; returns its length (s).

        Writes each mission's mean wheel speeds over the segment to ``mean``: where neither
        wheel stops slipping inside the segment (each slips throughout or not at all), the
        segment is one arc, as in the model. The missions where a wheel catches up inside it
        (a few percent) are split into the model's three pieces, on those missions only
        (all of them in a small batch); ``split`` receives ``(r, missions, lengths (3, k),
        means (3, 2, k))``.
        """
        dt = dt_ns / NS_PER_S
        J = self._scaled_joints(t0_ns)
        limit = self.limit
        if limit is None:
            self.G = J
            mean[...] = J
            return dt
        G = self.G
        D = np.subtract(J, G)
        step = limit * dt
        N = np.maximum(D, -step)
        np.minimum(N, step, out=N)
        N += G  # the model's one piece of length dt
        np.add(G, N, out=mean)
        mean *= 0.5
        n = D.shape[1]
        if n < _SPARSE_FROM:
            idx = slice(None)
        else:
            # 0 < |d| / limit < dt for some wheel; the bound is loose by a few ulps (a mission
            # split needlessly gets the same numbers from its three pieces, one of them full)
            slip = np.abs(D, out=D)
            part = slip < step * (1.0 + 1e-12)
            part &= slip > 0.0
            np.logical_or(part[0], part[1], out=part[0])
            idx = np.flatnonzero(part[0])
            if idx.size == 0:
                self.G = N
                return dt
        if isinstance(idx, slice):
            Jk, Gk = J, G
        else:
            Jk = np.take(J, idx, axis=1)
            Gk = np.take(G, idx, axis=1)
        tau = np.subtract(Jk, Gk)
        np.abs(tau, out=tau)
        tau /= limit
        np.minimum(tau, dt, out=tau)
        k = tau.shape[1]
        lengths = np.empty((3, k))
        e1 = np.minimum(tau[0], tau[1], out=lengths[0])
        e2 = np.maximum(tau[0], tau[1])
        np.subtract(e2, e1, out=lengths[1])
        np.subtract(dt, e2, out=lengths[2])
        steps = lengths * limit
        low = -steps
        grounds = np.empty((4, 2, k))  # the ground speeds at the pieces' ends
        grounds[0] = Gk
        for j in range(3):
            Nk = np.subtract(Jk, grounds[j], out=grounds[j + 1])
            np.maximum(Nk, low[j], out=Nk)
            np.minimum(Nk, steps[j], out=Nk)
            Nk += grounds[j]
        means = np.add(grounds[:3], grounds[1:])
        means *= 0.5
        N[0, idx] = grounds[3, 0]
        N[1, idx] = grounds[3, 1]
        split.append((r, idx, lengths, means))
        self.G = N
        return dt

    def _targets(self, t_ns: int) -> np.ndarray:
        prof = self.cfg.profile
        v, w = self.cv, self.cw
        if self.pipe:
            self.pipe.append((v, w))
            v, w = self.pipe.pop(0)
        if prof.command_timeout is not None and (
            self.last_cmd_ns is None or t_ns - self.last_cmd_ns > prof.command_timeout * NS_PER_S
        ):
            v, w = np.zeros_like(v), np.zeros_like(w)
        if prof.clamp:
            g = self.cfg.geometry
            v = np.minimum(np.maximum(v, -g.max_linear), g.max_linear)
            w = np.minimum(np.maximum(w, -g.max_angular), g.max_angular)
        half = self.half_sep * w
        return np.stack((v - half, v + half))

    def _update_wheels(self, t_ns: int, max_change: float) -> None:
        prof = self.cfg.profile
        if self.targets is None or self.pipe or prof.command_timeout is not None:
            self.targets = self._targets(t_ns)
            self.settled = False
        elif self.settled:
            return  # same targets, and the joints already hold them
        T = self.targets
        if self.rule == "none":
            self.J = T
            self.settled = True
            return
        D = T - self.J
        near = np.abs(D) < 0.01
        snap = np.logical_or(near[0], near[1])
        if snap.all():
            self.J = T
            self.settled = True
            return
        self.settled = False
        step = np.maximum(D, -max_change, out=D)
        np.minimum(step, max_change, out=step)
        if self.rule == "plugin":
            # the accumulators move only where the wheels ramp
            np.add(self.A, step, out=self.A, where=~snap)
            ramped = self.A
        else:  # simplified
            ramped = self.J + step
        self.J = np.where(snap, T, ramped)

    # -- the robot, phase 2: the pose along the arcs ---------------------------------
    def _advance(self, R: int, P: np.ndarray, Mv: np.ndarray, split: list):
        """Move the poses along ``R`` segments; returns x, y (2, R+1, n) and th (R+1, n).

        The headings are the model's sums ``th + 2 half``, arc after arc; the chords'
        directions ``exp(i (th + half))`` come from ``exp(i th)`` by unit rotations. The
        missions in ``split`` go through their segment's three pieces instead.
        """
        n = self.x.shape[0]
        XY = np.empty((2, R + 1, n))
        TH = np.empty((R + 1, n))
        XY[0, 0] = self.x
        XY[1, 0] = self.y
        TH[0] = self.th
        z = self.z
        if R == 0:
            return XY, TH
        # v dt = ((m0 + m1) / 2) dt and half = (omega / 2) dt, with the exact halving moved
        # onto dt (the same products, bit for bit)
        half_dt = 0.5 * P[:, None]
        V = np.add(Mv[:, 0], Mv[:, 1])
        H = np.subtract(Mv[:, 1], Mv[:, 0])
        H /= self.sep  # omega
        H *= half_dt
        E, chord = _arcs(V, H, half_dt)
        np.multiply(H, 2.0, out=TH[1:])
        pieces = {}
        if split:
            # the split segments' pieces, all at once: (3, K)
            Ls = np.concatenate([s[2] for s in split], axis=1)
            Ms = np.concatenate([s[3] for s in split], axis=2)
            Ls *= 0.5
            Vs = np.add(Ms[:, 0], Ms[:, 1])
            Hs = np.subtract(Ms[:, 1], Ms[:, 0])
            Hs /= self.sep
            Hs *= Ls
            Es, chords = _arcs(Vs, Hs, Ls)
            Hs *= 2.0
            a = 0
            for r, idx, lengths, _ in split:
                b = a + lengths.shape[1]
                pieces[r] = (idx, Hs[:, a:b], Es[:, a:b], chords[:, a:b])
                a = b
        D = np.empty(n, dtype=np.complex128)
        X, Y = XY[0], XY[1]
        for r in range(R):  # the model's order: one arc after the other
            sub = pieces.get(r)
            if sub is not None:
                idx = sub[0]
                th0, z0, x0, y0 = TH[r][idx], z[idx], X[r][idx], Y[r][idx]
            TH[r + 1] += TH[r]  # th + 2 half
            np.multiply(z, E[r], out=D)  # exp(i (th + half)): the chord's direction
            z = D * E[r]  # exp(i th) after the arc
            np.multiply(chord[r], D.real, out=X[r + 1])
            X[r + 1] += X[r]
            np.multiply(chord[r], D.imag, out=Y[r + 1])
            Y[r + 1] += Y[r]
            if sub is not None:
                _, H2s, Es, cs = sub
                for j in range(3):
                    th0 = th0 + H2s[j]
                    Dj = z0 * Es[j]
                    z0 = Dj * Es[j]
                    x0 = x0 + cs[j] * Dj.real
                    y0 = y0 + cs[j] * Dj.imag
                TH[r + 1][idx] = th0
                z[idx] = z0
                X[r + 1][idx] = x0
                Y[r + 1][idx] = y0
        self.x, self.y, self.th, self.z = X[R], Y[R], TH[R], z
        return XY, TH

    def _interval(self, events: list) -> None:
        """Run the robot from one tick to the next: ``events`` are its (time, kind, ...)."""
        n = self.x.shape[0]
        Mv = np.empty((len(events), 2, n))
        P = np.empty(len(events))
        split: list = []
        marks = []  # (segments so far, ground speeds, message, read) at each update
        R = 0
        t_prev = self.t_ns
        for t, kind, mc, u, read in events:
            if t > t_prev:
                P[R] = self._segment(t_prev, t - t_prev, Mv[R], R, split)
                R += 1
                t_prev = t
            if kind & _UPDATE:
                marks.append((R, self.G, u, read))
                self._update_wheels(t, mc)
        self.t_ns = t_prev
        XY, TH = self._advance(R, P[:R], Mv[:R], split)
        for r, G, u, read in marks:
            x, y = XY[0, r], XY[1, r]
            self._record_sample(x, y)
            self._publish(u, x, y, TH[r], G, read=read)

    def _publish(self, u: int, x, y, th, G, *, read: bool) -> None:
        """Message number ``u`` (0 = spawn): what the controller receives."""
        if not (read or self.drops):
            return
        th = _wrap(th)
        if self.noise or self.drops:
            b, r = divmod(u, BLOCK)
            if b != self.block:
                self._draw_block(b)
        if self.noise:
            nz = self.noise_block[:, r, :]
            x = x + nz[:, 0]
            y = y + nz[:, 1]
            th = _wrap(th + nz[:, 2])
        if self.drops:
            keep = ~self.drop_block[:, r]
            self.ox = np.where(keep, x, self.ox)
            self.oy = np.where(keep, y, self.oy)
            self.oth = np.where(keep, th, self.oth)
            self.oG = np.where(keep, G, self.oG)
        else:
            self.ox, self.oy, self.oth, self.oG = x, y, th, G

    # -- the navigator ---------------------------------------------------------------
    def _control(self, now_ns: int) -> None:
        cfg = self.cfg
        alive = self.alive
        done = self.phase == 2
        at_limit = now_ns >= self.clock.limit_ns
        # at rest, from the odometry's twist: needed where a mission may stop (or all at the end)
        cols = slice(None) if at_limit else np.flatnonzero(alive & done)
        og = self.oG[:, cols]
        v_od = og[0] + og[1]
        v_od *= 0.5
        w_od = og[1] - og[0]
        w_od /= self.sep
        rest = np.abs(v_od) < STOPPED_SPEED
        rest &= np.abs(w_od) < STOPPED_SPEED
        if at_limit:
            stop = np.flatnonzero(alive & done & rest)
        else:
            stop = cols[rest]
        if stop.size:
            self._finish(stop, now_ns, stopped=True, rest=rest)
        if at_limit:
            live = np.flatnonzero(self.alive)
            if live.size:
                self._finish(live, now_ns, stopped=False, rest=rest)
            return
        alive = self.alive
        self.mission_ticks += int(np.count_nonzero(alive))
        idx = np.minimum(self.index, self.M - 1)
        tx, ty = self.WX[idx], self.WY[idx]
        dx = tx - self.ox
        dy = ty - self.oy
        dist = dx * dx
        dist += dy * dy
        np.sqrt(dist, out=dist)
        reach = self.phase == 1
        reach &= dist < cfg.stop_tolerance
        reach &= alive
        pd = alive & ~done
        pd &= ~reach
        e = _wrap_small(np.arctan2(dy, dx) - self.oth)
        prev = np.where(self.first, 0.0, self.eprev)
        omega = self.kp * e
        omega += self.kd * (e - prev)
        self.eprev = np.where(pd, e, self.eprev)
        self.first &= ~pd
        align = np.abs(e) < cfg.align_tolerance
        align &= pd
        align &= self.phase == 0
        self.phase[align] = 1
        drive = self.phase == 1
        drive &= pd
        v = np.minimum(self.kv * dist, self.vmax)
        v *= drive
        omega *= pd
        if reach.any():
            i = np.flatnonzero(reach)
            j = self.index[i]
            orig = self.ids[i]
            self.visit_time[orig, j] = now_ns / NS_PER_S
            self.visit_dist[orig, j] = np.hypot(tx[i] - self.x[i], ty[i] - self.y[i])
            nxt = j + 1
            self.index[i] = nxt
            self.phase[i] = np.where(nxt == self.M, 2, 0).astype(np.int8)
            self.first[i] = True
        self.cv, self.cw = v, omega
        self.last_cmd_ns = now_ns
        self.targets = None

    def _finish(self, i: np.ndarray, now_ns: int, *, stopped: bool, rest: np.ndarray) -> None:
        orig = self.ids[i]
        self.out_time[orig] = now_ns / NS_PER_S
        self.out_stopped[orig] = True if stopped else rest[i]
        self.out_timed_out[orig] = (not stopped) and now_ns >= self.clock.limit_ns
        self.end_sample[orig] = self.n_samples - 1
        self.alive[i] = False

    # -- the grader's bookkeeping ----------------------------------------------------
    def _record_sample(self, x: np.ndarray, y: np.ndarray) -> None:
        c = self.buf_count
        if c == self.buf.shape[1]:  # more updates a chunk than foreseen: grow the buffer
            self.buf = np.concatenate([self.buf, np.empty_like(self.buf)], axis=1)
        self.buf[0, c] = x
        self.buf[1, c] = y
        self.buf_count = c + 1
        self.n_samples += 1

    def _samples(self, cols: np.ndarray, nvalid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return the buffered samples of some columns, (S, c); inf after a column's end."""
        S = self.buf_count
        X = np.take(self.buf[0, :S], cols, axis=1)
        Y = np.take(self.buf[1, :S], cols, axis=1)
        nv = nvalid[cols]
        if (nv < S).any():
            invalid = np.arange(S)[:, None] >= nv[None, :]
            X[invalid] = np.inf
            Y[invalid] = np.inf
        return X, Y

    def _grade_buffer(self) -> None:
        """Fold the buffered samples into each mission's segments and vertex entries.

        The bounding box of each column's samples tells, per vertex, whether the chunk stays
        outside the tolerance, stays inside it, or may cross it, and whether it can come
        closer than the segment's minimum so far. Only columns that may cross (or where a
        segment starts) are checked sample by sample, and only columns that may improve a
        minimum have their distances computed.
        """
        S = self.buf_count
        if not S:
            return
        first = self.buf_first
        n = self.ids.shape[0]
        nvalid = np.full(n, S, dtype=np.int64)
        ended = ~self.alive
        if ended.any():
            e = np.flatnonzero(ended)
            nvalid[e] = np.clip(self.end_sample[self.ids[e]] - first + 1, 0, S)
        lo, hi = self.buf[:, :S].min(axis=1), self.buf[:, :S].max(axis=1)
        xmin, xmax, ymin, ymax = lo[0], hi[0], lo[1], hi[1]
        tol2 = self.tol2
        M = self.M
        lb2 = np.empty((M, n))
        ub2 = np.empty((M, n))
        for k in range(M):
            vx, vy = self.WX[k], self.WY[k]
            ax, bx = xmin - vx, xmax - vx
            ay, by = ymin - vy, ymax - vy
            lx = np.maximum(np.maximum(ax, -bx), 0.0)
            ly = np.maximum(np.maximum(ay, -by), 0.0)
            lb2[k] = lx * lx + ly * ly
            ux = np.maximum(np.abs(ax), np.abs(bx))
            uy = np.maximum(np.abs(ay), np.abs(by))
            ub2[k] = ux * ux + uy * uy
        outside = lb2 >= tol2  # every sample outside the vertex's tolerance
        inside = ub2 < tol2  # every sample inside
        cross = ~outside & ~(inside & self.in_prev)
        cand = self.pending | cross.any(axis=0)
        not_started = ~self.started
        if not_started.any():
            far2 = np.maximum(
                np.maximum(xmin * xmin, xmax * xmax), np.maximum(ymin * ymin, ymax * ymax)
            )
            cand |= not_started & (2.0 * far2 >= tol2)
        cand &= nvalid > 0
        cand_cols = np.flatnonzero(cand)
        for b0 in range(0, cand_cols.size, _GRADE_BLOCK):  # in blocks: bounded memory
            ci = cand_cols[b0 : b0 + _GRADE_BLOCK]
            Xc, Yc = self._samples(ci, nvalid)
            dx = Xc[:, None, :] - self.WX[None, :, None]
            dy = Yc[:, None, :] - self.WY[None, :, None]
            D2 = dx * dx
            D2 += dy * dy  # (S, M, c)
            del dx, dy
            inn = D2 < tol2
            prev = np.concatenate([self.in_prev[None, :, ci], inn[:-1]], axis=0)
            entering = (inn & ~prev).any(axis=(0, 1))
            leave = (Xc * Xc + Yc * Yc) >= tol2  # distance from the spawn point (0, 0)
            loud = self.pending[ci] | entering | (~self.started[ci] & leave.any(axis=0))
            li = np.flatnonzero(loud)
            if li.size:
                self._grade_runs(
                    D2[:, :, li], inn[:, :, li], leave[:, li], ci[li], nvalid[ci[li]], first
                )
            qi = np.flatnonzero(~loud)
            if qi.size:
                cols = ci[qi]
                self.segmin[:, cols] = np.minimum(self.segmin[:, cols], D2[:, :, qi].min(axis=0))
                last = np.clip(nvalid[cols] - 1, 0, S - 1)
                self.in_prev[:, cols] = inn[last, :, qi].T
        # the other columns stay on one side of each tolerance: only minima can change
        rest = ~cand
        np.copyto(self.in_prev, inside & self.in_prev, where=rest[None, :])
        need = (lb2 < self.segmin).any(axis=0)
        need &= rest
        need_cols = np.flatnonzero(need)
        for b0 in range(0, need_cols.size, _GRADE_BLOCK):
            cols = need_cols[b0 : b0 + _GRADE_BLOCK]
            X, Y = self._samples(cols, nvalid)
            for k in range(M):  # a minimum that cannot improve stays as it is
                dx = X - self.WX[k]
                dy = Y - self.WY[k]
                dx *= dx
                dy *= dy
                dx += dy
                np.minimum(self.segmin[k, cols], dx.min(axis=0), out=dx[0])
                self.segmin[k, cols] = dx[0]
        self.buf_count = 0
        self.buf_first = first + S

    def _grade_runs(self, D2, inn, leave, cols, nvalid, first) -> None:
        """Do the bookkeeping of :meth:`_grade_events` for all samples at once.

        Where no sample is inside two tolerances at once (the usual case), an entry is just
        a sample inside a tolerance after one outside it, segments start at the first sample
        away from the spawn point and after each entry, and their minima are reductions over
        the runs of samples between them. Columns with overlapping insides (where a segment
        start may count a vertex already inside) go through :meth:`_grade_events`.
        """
        if self.overlapping:
            overlap = (np.count_nonzero(inn, axis=1) >= 2).any(axis=0)
            overlap |= np.count_nonzero(self.in_prev[:, cols], axis=0) >= 2
        else:  # no point is inside two tolerances
            overlap = np.zeros(cols.size, dtype=bool)
        if overlap.any():
            o = np.flatnonzero(overlap)
            self._grade_events(D2[:, :, o], inn[:, :, o], leave[:, o], cols[o], nvalid[o], first)
            k = np.flatnonzero(~overlap)
            if not k.size:
                return
            D2, inn, leave, cols, nvalid = (
                D2[:, :, k],
                inn[:, :, k],
                leave[:, k],
                cols[k],
                nvalid[k],
            )
        S, M, c = D2.shape
        ar = np.arange(c)
        srange = np.arange(S)[:, None]
        valid = srange < nvalid[None, :]
        started0 = self.started[cols]
        lv = leave & valid
        lv &= ~started0[None, :]
        new = lv.any(axis=0)
        start_at = np.where(new, lv.argmax(axis=0), S)
        act = srange >= start_at[None, :]
        act |= started0[None, :]
        act &= valid
        inn_s = inn & act[:, None, :]
        prev = np.empty_like(inn_s)
        prev[0] = self.in_prev[:, cols]
        prev[1:] = inn_s[:-1]
        entry = inn_s & ~prev
        has = entry[:, 0].copy()  # (S, c): any vertex entered
        for k in range(1, M):
            has |= entry[:, k]
        boundary = np.empty((S, c), dtype=bool)
        boundary[0] = self.pending[cols]
        boundary[1:] = has[:-1]
        boundary[start_at[new], ar[new]] = True
        boundary &= valid
        orig = self.ids[cols]
        # vertex entries
        es, ev, ec = np.nonzero(entry)
        if es.size:
            entries = self.entries
            for s, v, j in zip((es + first).tolist(), ev.tolist(), orig[ec].tolist(), strict=True):
                entries[j].append((s, v))
        self.start_index[orig[new]] = first + start_at[new]
        # segment minima: runs between boundaries (and from the chunk's start), per column
        bc, bs = np.nonzero(boundary.T)  # by column, then sample
        base = ar * S
        mark = boundary.T.copy()
        mark[:, 0] = True
        offsets = np.flatnonzero(mark)  # run starts: boundaries and each column's start
        flat = np.ascontiguousarray(D2.transpose(2, 0, 1)).reshape(c * S, M)
        mins = np.minimum.reduceat(flat, offsets, axis=0)
        run0 = np.searchsorted(offsets, base)  # the run from the chunk's first sample
        carried = self.segmin[:, cols].T  # (c, M)
        seg_start = self.seg_start[cols]
        if not bc.size:
            self.segmin[:, cols] = np.minimum(carried, mins[run0]).T
        else:
            runb = np.searchsorted(offsets, bc * S + bs)  # the run from each boundary
            lead = np.ones(bc.size, dtype=bool)  # the column's first boundary
            lead[1:] = bc[1:] != bc[:-1]
            closed = np.empty((bc.size, M))
            closed[1:] = mins[runb[:-1]]
            lc = bc[lead]
            closed_lead = carried[lc]
            after = bs[lead] > 0  # samples of the carried segment before the first boundary
            np.minimum(closed_lead, mins[run0[lc]], out=closed_lead, where=after[:, None])
            closed[lead] = closed_lead
            starts = np.empty(bc.size, dtype=np.int64)
            starts[1:] = bs[:-1] + first
            starts[lead] = seg_start[lc]
            segments = self.segments
            for j, st, m in zip(orig[bc].tolist(), starts.tolist(), closed, strict=True):
                segments[j].append((st, m))
            tail = np.ones(bc.size, dtype=bool)  # the column's last boundary
            tail[:-1] = bc[:-1] != bc[1:]
            new_min = np.minimum(carried, mins[run0])
            new_min[bc[tail]] = mins[runb[tail]]
            seg_start[bc[tail]] = bs[tail] + first
            self.segmin[:, cols] = new_min.T
            self.seg_start[cols] = seg_start
        last = nvalid - 1
        self.started[cols] = started0 | new
        self.pending[cols] = has[last, ar]
        self.in_prev[:, cols] = inn_s[last, :, ar].T
        e_last = entry[last, :, ar]  # (c, M)
        self.kmin[cols] = np.where(e_last.any(axis=1), e_last.argmax(axis=1), -1)

    def _grade_events(self, D2, inn, leave, cols, nvalid, first) -> None:
        """Sample-by-sample bookkeeping for the columns where a segment or entry happens."""
        started = self.started[cols]
        pending = self.pending[cols]
        in_prev = self.in_prev[:, cols]
        segmin = self.segmin[:, cols]
        seg_start = self.seg_start[cols]
        kmin = self.kmin[cols]
        orig = self.ids[cols]
        vrow = np.arange(self.M)[:, None]
        for s in range(D2.shape[0]):
            ok = s < nvalid
            if not ok.any():
                break
            g = first + s
            d2 = D2[s]
            new_start = ok & ~started & leave[s]
            boundary = ok & (pending | new_start)
            if boundary.any():
                for c in np.flatnonzero(boundary):
                    self.segments[orig[c]].append((int(seg_start[c]), segmin[:, c].copy()))
                    if new_start[c]:
                        self.start_index[orig[c]] = g
                seg_start = np.where(boundary, g, seg_start)
                segmin = np.where(boundary, np.inf, segmin)
            started |= new_start
            inn_s = inn[s] & started
            # A run entry is a possible first hit. At a segment start w = r + 1 (after a hit
            # of vertex k at r) a chain then searches the vertices after k from w: those
            # already inside their tolerance are hit at w, so they count as entering there.
            # (At the start every vertex may be searched.) The vertex index rises along such
            # a cascade, so it ends.
            pseudo = boundary & (vrow > kmin[None, :])
            entry = inn_s & (~in_prev | pseudo)
            segmin = np.where(ok, np.minimum(segmin, d2), segmin)
            if entry.any():
                vs, cs = np.nonzero(entry)
                for v, c in zip(vs.tolist(), cs.tolist(), strict=True):
                    self.entries[orig[c]].append((g, v))
            has = entry.any(axis=0)
            kmin = np.where(has, np.argmax(entry, axis=0), -1)
            pending = np.where(ok, has, pending)
            in_prev = np.where(ok, inn_s, in_prev)
        self.started[cols] = started
        self.pending[cols] = pending
        self.in_prev[:, cols] = in_prev
        self.segmin[:, cols] = segmin
        self.seg_start[cols] = seg_start
        self.kmin[cols] = kmin

    def _compact(self) -> None:
        """Drop the missions that have ended (after their samples are graded)."""
        if self.alive.all():
            return
        gone = np.flatnonzero(~self.alive)
        orig = self.ids[gone]
        self.final_segmin[orig] = self.segmin[:, gone].T
        self.final_seg_start[orig] = self.seg_start[gone]
        keep = np.flatnonzero(self.alive)
        for name in _COLUMNS:
            setattr(self, name, getattr(self, name)[..., keep])
        self.buf = np.empty((2, self.buf.shape[1], keep.size))  # graded: empty
        self.pipe = [(a[keep], b[keep]) for a, b in self.pipe]
        if self.targets is not None:
            self.targets = self.targets[:, keep]
        if self.scale is not None:
            self.scale = self.scale[:, keep]
        if self.noise:
            self.std = self.std[keep]
            self.noise_block = self.noise_block[keep]
            self.rng_noise = [self.rng_noise[i] for i in keep]
        if self.drops:
            self.p_drop = self.p_drop[keep]
            self.drop_block = self.drop_block[keep]
            self.rng_drop = [self.rng_drop[i] for i in keep]

    # -- the loop --------------------------------------------------------------------
    def run(self) -> _Out:
        clock = self.clock
        times = clock.times.tolist()
        kinds = clock.kinds.tolist()
        mcs = clock.max_change.tolist()
        # group the events by tick interval; mark the update each tick reads
        intervals: list[list] = []
        current: list = []
        u = 0
        last_update = None
        for t, kind, mc in zip(times, kinds, mcs, strict=True):
            if kind & _UPDATE:
                u += 1
                last_update = [t, kind, mc, u, False]
                current.append(last_update)
            elif t > 0:
                current.append([t, kind, mc, 0, False])
            if kind & _TICK:
                if last_update is not None:
                    last_update[4] = True
                if t > 0:
                    intervals.append(current)
                current = []
        self.t_ns = 0
        chunk = self.cfg.chunk
        ticks_since = 0
        reported = 0
        self._control(0)
        for k, events in enumerate(intervals, start=1):
            self._interval([tuple(e) for e in events])
            t = events[-1][0]
            self._control(t)
            ticks_since += 1
            if ticks_since >= chunk or not self.alive.any():
                self._grade_buffer()
                self._compact()
                # keep exp(i th) in step with the heading itself
                self.z = np.exp(1j * self.th)
                ticks_since = 0
                if self.progress is not None:
                    self.progress(k - reported)
                    reported = k
            if self.ids.shape[0] == 0:
                break
        self._grade_buffer()
        self._compact()
        if self.progress is not None:
            self.progress(clock.n_ticks - reported)
        return self._results()

    # -- the grader's verdict from the bookkeeping ------------------------------------
    def _results(self) -> _Out:
        n, M = self.N, self.M
        tol2 = self.tol2
        st = self.clock.sample_times
        reached = np.zeros((n, M), dtype=bool)
        vdist = np.full((n, M), np.inf)
        vtime = np.full((n, M), np.nan)
        closest = np.full((n, M), np.inf)
        for i in range(n):
            segs = [*self.segments[i], (int(self.final_seg_start[i]), self.final_segmin[i])]
            starts = np.array([s for s, _ in segs])
            mins = np.array([m for _, m in segs])  # (nseg, M)
            closest[i] = mins.min(axis=0)
            w = int(self.start_index[i])
            if w < 0:
                continue
            # suffix minima over segments: min d^2 from segment j to the end
            suffix = np.minimum.accumulate(mins[::-1], axis=0)[::-1]
            ent = self.entries[i]
            for k in range(M):
                j = int(np.searchsorted(starts, w))  # w is always a segment start
                vdist[i, k] = suffix[j, k] if j < len(segs) else np.inf
                hit = min((g for g, v in ent if v == k and g >= w), default=None)
                if hit is not None:
                    reached[i, k] = True
                    vtime[i, k] = st[hit]
                    w = hit + 1
                    if w > self.end_sample[i]:
                        # the window is empty: later vertices have nothing to search
                        for kk in range(k + 1, M):
                            vdist[i, kk] = np.inf
                        break
        del tol2
        vdist = np.sqrt(vdist)
        visit_dist = np.where(np.isnan(self.visit_time), np.sqrt(closest), self.visit_dist)
        return _Out(
            mission_time=self.out_time,
            timed_out=self.out_timed_out,
            stopped=self.out_stopped,
            visit_time=self.visit_time,
            visit_distance=visit_dist,
            vertex_reached=reached,
            vertex_distance=vdist,
            vertex_time=vtime,
            mission_ticks=self.mission_ticks,
        )


# ---------------------------------------------------------------------------------------------
# Public entry point
# ---------------------------------------------------------------------------------------------


def _gain_array(name: str, value: ArrayLike) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number or an array of numbers, not {value!r}") from None
    if arr.size and not np.all(np.isfinite(arr)):
        bad = arr.ravel()[~np.isfinite(arr.ravel())][0]
        raise InputError(f"{name} must be finite everywhere, found {bad}")
    return arr


_PROGRESS_QUEUE = None  # set in worker processes that report progress


def _init_worker(queue) -> None:
    global _PROGRESS_QUEUE
    _PROGRESS_QUEUE = queue


def _run_part(args: tuple) -> _Out:
    cfg, kp, kd, kv, vmax, fa = args
    queue = _PROGRESS_QUEUE
    callback = None if queue is None else queue.put
    return _simulate(cfg, kp, kd, kv, vmax, fa, callback)


def _fault_list(faults: object) -> list[Faults] | None:
    """Check ``faults`` (None, a Faults, or one per mission) and return them as a list."""
    if faults is None:
        return None
    items = [faults] if isinstance(faults, Faults) else None
    if items is None:
        try:
            items = list(faults)  # type: ignore[call-overload]
        except TypeError:
            raise InputError(
                f"faults must be a turtlesim2d.faults.Faults or a list of them, not {faults!r}"
            ) from None
    for f in items:
        if not isinstance(f, Faults):
            raise InputError(
                f"faults must be a turtlesim2d.faults.Faults or a list of them, not {f!r}"
            )
        if (
            f.command_latency
            or f.command_latency_ticks
            or f.odometry_latency
            or (f.odometry_latency_ticks)
        ):
            raise InputError(
                "run_batch does not vectorise command or odometry latency: run those missions "
                "with run_mission(robot=FaultyBurger(profile, faults=...))"
            )
    if not items:
        raise InputError("faults is an empty list: give one Faults or one per mission")
    episodes = {f.slip if f.slip is not None and f.slip.duration > 0 else None for f in items}
    if len(episodes) > 1:
        raise InputError(
            "every mission of a batch must have the same slip episode (or none); run "
            "different episodes as separate batches"
        )
    return items


def _fault_arrays(
    items: list[Faults] | None, n: int, seeds: np.ndarray | None
) -> tuple[_FaultArrays, tuple | None]:
    """Per-mission arrays of the faults the batch vectorises, and the common episode."""
    if items is None:
        return _FaultArrays(
            None, None, None, None if seeds is None else seeds.astype(np.int64)
        ), None
    if len(items) == 1:
        items = items * n
    scale = np.array([f.wheel_scale for f in items], dtype=float)
    std = np.array([f.odom_noise for f in items], dtype=float)
    p = np.array([f.drop_probability for f in items], dtype=float)
    seed = seeds.astype(np.int64) if seeds is not None else np.array([f.seed for f in items])
    ep = items[0].slip
    episode = None
    if ep is not None and ep.duration > 0:
        episode = (round(ep.start * NS_PER_S), round(ep.end * NS_PER_S), ep.scale)
    # a Faults whose scale is exactly (1, 1) and has no episode does not scale at all
    has_scale = (scale != 1.0).any() or episode is not None
    fa = _FaultArrays(
        scale=scale if has_scale else None,
        std=std if std.any() else None,
        p_drop=p if p.any() else None,
        seeds=seed,
    )
    return fa, episode


def run_batch(
    kp: ArrayLike,
    kd: ArrayLike,
    *,
    kv: ArrayLike = DEFAULT_GAINS.kv,
    max_speed: ArrayLike = DEFAULT_GAINS.max_speed,
    waypoints: Sequence[tuple[float, float]] = SQUARE,
    profile: str | Profile = "gazebo",
    dt: float = 1.0 / CONTROL_RATE,
    time_limit: float = TIME_LIMIT,
    faults: Faults | Sequence[Faults] | None = None,
    seeds: ArrayLike | None = None,
    align_tolerance: float = DEFAULT_GAINS.align_tolerance,
    stop_tolerance: float = DEFAULT_GAINS.stop_tolerance,
    tolerance: float = TOLERANCE,
    geometry: Geometry = BURGER,
    chunk: int = 32,
    workers: int = 1,
    progress: bool | Callable[[int], None] = False,
    **profile_options: object,
) -> BatchResult:
    """Fly the waypoint mission for many gain sets (and fault seeds) at once.

    Parameters
    ----------
    kp, kd : array_like
        Heading PD gains, broadcast against each other and ``kv``, ``max_speed``, ``seeds``;
        the result has one row per element of the broadcast shape (flattened, C order).
    kv : array_like, optional
        Distance P gain(s) (m/s per m).
    max_speed : array_like, optional
        Cap(s) on the forward speed command (m/s).
    waypoints : sequence of (x, y), optional
        Waypoints (m); the assignment's square by default.
    profile : str or Profile, optional
        ``"gazebo"`` (default) or ``"burger"``, or a :class:`~turtlesim2d.model.Profile`.
    dt : float, optional
        Control period (s).
    time_limit : float, optional
        Simulated time after which a run is ended (s).
    faults : Faults or sequence of Faults, optional
        Noise, drops and slip for every mission, or one :class:`~turtlesim2d.faults.Faults`
        per mission (then they may differ in noise, wheel scale, drop probability and seed,
        but must share one slip episode). Latency is not vectorised.
    seeds : array_like of int, optional
        Fault seed of each mission, broadcast with the gains (default: each Faults' seed).
    align_tolerance, stop_tolerance : float, optional
        The navigator's thresholds (rad, m).
    tolerance : float, optional
        The grader's tolerance (m).
    geometry : Geometry, optional
        Wheel geometry and limits.
    chunk : int, optional
        Ticks between compactions and grading passes (default 32).
    workers : int, optional
        Processes to split the missions over (default 1; each part needs at least a few
        hundred missions to pay for its process).
    progress : bool or callable, optional
        True shows a tqdm bar (ticks of simulated time); a callable receives tick increments.
    **profile_options
        Profile options to change (see :func:`~turtlesim2d.model.get_profile`).

    Returns
    -------
    BatchResult
        One row per mission.

    Raises
    ------
    InputError
        For non-finite gains, bad waypoints, profile, faults with latency, or tolerances.

    Examples
    --------
    >>> r = run_batch([2.0, 25.0], 0.5, profile="burger")
    >>> r.vertices_reached.tolist(), r.timed_out.tolist()
    ([4, 4], [False, False])
    """
    t_start = time.perf_counter()
    prof = get_profile(profile, **profile_options)
    wp = np.array(validate_waypoints(waypoints), dtype=float)
    if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
        raise InputError(f"dt must be a positive number of seconds, not {dt!r}")
    if not (isinstance(time_limit, int | float) and math.isfinite(time_limit) and time_limit > 0):
        raise InputError(f"time_limit must be a positive number of seconds, not {time_limit!r}")
    Gains(align_tolerance=align_tolerance, stop_tolerance=stop_tolerance)  # validates
    if not (isinstance(tolerance, int | float) and math.isfinite(tolerance) and tolerance > 0):
        raise InputError(f"tolerance must be a positive number of metres, not {tolerance!r}")
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise InputError(f"chunk must be a whole number of ticks >= 1, not {chunk!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"workers must be a whole number >= 1, not {workers!r}")
    fault_list = _fault_list(faults)
    arrays = [
        _gain_array(n, a) for n, a in (("kp", kp), ("kd", kd), ("kv", kv), ("max_speed", max_speed))
    ]
    seed_arr = None
    if seeds is not None:
        seed_arr = np.asarray(seeds)
        if seed_arr.size and (
            not np.issubdtype(seed_arr.dtype, np.integer) or (seed_arr < 0).any()
        ):
            raise InputError("seeds must be whole numbers >= 0")
        arrays.append(seed_arr)
    if fault_list is not None and len(fault_list) > 1:
        arrays.append(np.zeros(len(fault_list)))  # one mission per Faults
    try:
        shaped = np.broadcast_arrays(*arrays)
    except ValueError:
        shapes = ", ".join(str(np.shape(a)) for a in arrays)
        raise InputError(
            f"kp, kd, kv, max_speed (and seeds, faults) must broadcast to one shape, got {shapes}"
        ) from None
    flat = [np.ascontiguousarray(a).ravel() for a in shaped]
    kp_f, kd_f, kv_f, vmax_f = (a.astype(float) for a in flat[:4])
    if np.any(vmax_f <= 0):
        raise InputError("max_speed must be positive")
    n = kp_f.shape[0]
    if fault_list is not None and len(fault_list) not in (1, n):
        raise InputError(
            f"give one Faults or one per mission: got {len(fault_list)} for {n} missions"
        )
    fa, episode = _fault_arrays(fault_list, n, flat[4] if seed_arr is not None else None)
    seeds_f = fa.seeds
    cfg = _Config(
        waypoints=wp,
        profile=prof,
        geometry=geometry,
        dt=float(dt),
        time_limit=float(time_limit),
        align_tolerance=float(align_tolerance),
        stop_tolerance=float(stop_tolerance),
        tolerance=float(tolerance),
        episode=episode,
        chunk=chunk,
    )
    parts = max(1, min(workers, n // _MIN_PER_WORKER))
    bar = None
    callback: Callable[[int], None] | None = None
    if progress is True:
        from tqdm.auto import tqdm

        n_ticks = -(-round(time_limit * NS_PER_S) // round(dt * NS_PER_S))
        bar = tqdm(total=n_ticks, unit="tick", desc=f"{n} missions", leave=False)
        callback = bar.update
    elif callable(progress):
        callback = progress
    try:
        if parts == 1:
            out = _simulate(cfg, kp_f, kd_f, kv_f, vmax_f, fa, callback)
            outs = [out]
        else:
            outs = _parallel(cfg, kp_f, kd_f, kv_f, vmax_f, fa, parts, callback)
    finally:
        if bar is not None:
            bar.close()
    cat = {
        name: np.concatenate([getattr(o, name) for o in outs])
        for name in (
            "mission_time",
            "timed_out",
            "stopped",
            "visit_time",
            "visit_distance",
            "vertex_reached",
            "vertex_distance",
            "vertex_time",
        )
    }
    wall = time.perf_counter() - t_start
    stats = {
        "missions": n,
        "wall_time_s": wall,
        "missions_per_s": n / wall if wall > 0 else math.inf,
        "mission_ticks": int(sum(o.mission_ticks for o in outs)),
        "workers": parts,
        "state_bytes_estimate": int(
            n * (2048 + chunk * 3 * 2 * 8)
            + (n * BLOCK * 4 * 8 if fa.std is not None or fa.p_drop is not None else 0)
        ),
    }
    return BatchResult(
        kp=kp_f,
        kd=kd_f,
        kv=kv_f,
        max_speed=vmax_f,
        seed=seeds_f,
        waypoints=tuple((float(x), float(y)) for x, y in wp),
        profile=prof,
        faults=faults if faults is None or isinstance(faults, Faults) else tuple(fault_list),
        tolerance=float(tolerance),
        stats=stats,
        **cat,
    )


def _parallel(cfg, kp, kd, kv, vmax, fa, parts, callback) -> list[_Out]:
    """Run contiguous parts of the missions in worker processes (results in order).

    Each worker reports the ticks it has simulated through a queue; the callback receives
    their mean, so that a bar over the simulated time fills once.
    """
    import multiprocessing as mp
    import queue as queue_module
    import sys
    from concurrent.futures import ProcessPoolExecutor, wait

    bounds = np.linspace(0, kp.shape[0], parts + 1).astype(int)
    jobs = [
        (cfg, kp[a:b], kd[a:b], kv[a:b], vmax[a:b], fa.part(a, b))
        for a, b in itertools.pairwise(bounds)
    ]
    # fork is the fastest start; Python 3.12+ warns about forking a threaded process, so
    # use the fork server there.
    methods = mp.get_all_start_methods()
    if "fork" in methods and sys.version_info < (3, 12):
        ctx = mp.get_context("fork")
    elif "forkserver" in methods:
        ctx = mp.get_context("forkserver")
    else:
        ctx = mp.get_context("spawn")
    q = ctx.Queue() if callback is not None else None
    done_ticks = 0.0
    reported = 0
    with ProcessPoolExecutor(
        max_workers=parts, mp_context=ctx, initializer=_init_worker, initargs=(q,)
    ) as pool:
        futures = [pool.submit(_run_part, job) for job in jobs]
        pending = set(futures)
        while pending:
            _, pending = wait(pending, timeout=0.2)
            if q is None:
                continue
            try:
                while True:
                    done_ticks += q.get_nowait() / parts
            except queue_module.Empty:
                pass
            step = int(done_ticks) - reported
            if step > 0:
                callback(step)
                reported += step
        outs = [f.result() for f in futures]
    if callback is not None:
        total = -(-round(cfg.time_limit * NS_PER_S) // round(cfg.dt * NS_PER_S))
        if total > reported:
            callback(total - reported)
    return outs

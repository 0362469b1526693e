"""The 10 Hz heading loop as discrete transfer functions (python-control).

The sample code of the assignment runs its loop at ``rospy.Rate(10)``: at tick ``k`` it reads
the heading ``phi[k]``, the seed's :class:`~turtlesim2d.controller.Controller` turns the error
``e[k] = phi_d - phi[k]`` into an angular rate, and the robot turns at that rate until the next
tick. With the sample time ``T = 0.1 s`` that is, in the ideal case (no wheel ramp, no delay,
no limit),

* the plant ``phi[k+1] = phi[k] + T * omega[k]``, i.e. ``P(z) = T / (z - 1)``;
* the seed's per-tick PD ``omega[k] = Kp e[k] + Kd (e[k] - e[k-1])`` (the 1/T of the
  derivative is merged into ``Kd``, seed 4.5 viii), i.e.
  ``C(z) = Kp + Kd (1 - z^-1) = ((Kp + Kd) z - Kd) / z``;
* the closed loop ``z^2 + (T (Kp + Kd) - 1) z - T Kd = 0``, stable (Jury) exactly when
  ``Kp > 0``, ``Kp + 2 Kd < 2 / T`` and ``|Kd| < 1 / T``.

Everything here is exact for that linear loop; :func:`saturated_step_response` adds the
``|omega| <= omega_max`` clamp of the real Burger. What the simulator adds on top (the wheel
ramp of Gazebo's diff-drive plugin, its 30 Hz update) is compared in notebook 02.

A pitfall: ``control.stability_margins`` reports an infinite gain margin for this loop, because
the phase of ``L`` reaches -180 degrees only at the Nyquist frequency, where its crossing search
finds nothing. :func:`gain_margin` checks ``z = -1`` as well and gives the true value
(``1 / |L(-1)|``, 1.667 for Kp = 8, Kd = 2).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from turtlesim2d.assignment import CONTROL_RATE
from turtlesim2d.errors import InputError

if TYPE_CHECKING:  # pragma: no cover - typing only
    import control
    from matplotlib.axes import Axes

#: The sample time of the seed's loop, 1 / 10 Hz (s).
SAMPLE_TIME: float = 1.0 / CONTROL_RATE

#: The Burger's angular-rate limit (rad/s): ``turtlebot3_teleop`` and the OpenCR firmware.
BURGER_OMEGA_MAX: float = 2.84

__all__ = [
    "BURGER_OMEGA_MAX",
    "SAMPLE_TIME",
    "Margins",
    "StepResponse",
    "characteristic_polynomial",
    "closed_loop",
    "closed_loop_poles",
    "compare_turn",
    "gain_margin",
    "is_stable",
    "jury_region",
    "kp_locus_system",
    "loop_transfer",
    "margins",
    "pd_controller",
    "plant",
    "plot_root_locus",
    "plot_stability_region",
    "plot_step_responses",
    "root_locus",
    "saturated_step_response",
    "simulated_turn",
    "spectral_radius",
    "step_response",
    "z_variable",
]


def _control():
    """Import python-control on first use, with a message saying how to get it."""
    try:
        import control
    except ImportError as exc:  # pragma: no cover - the kit's environment has it
        raise InputError(
            "turtlesim2d.analysis needs python-control: install it with "
            "`pip install 'control>=0.10.1'` (it is in environment.txt)"
        ) from exc
    return control


def _check_sample_time(T: float) -> float:
    T = float(T)
    if not math.isfinite(T) or T <= 0.0:
        raise InputError(f"sample time T must be a positive number of seconds, got {T!r}")
    return T


def _check_gain(name: str, value: float) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a number, got {value!r}") from exc
    if not math.isfinite(value):
        raise InputError(f"{name} must be finite, got {value!r}")
    return value


# ---------------------------------------------------------------------------------------------
# Transfer functions
# ---------------------------------------------------------------------------------------------


def z_variable(T: float = SAMPLE_TIME) -> control.TransferFunction:
    """Return the discrete-time variable ``z`` as a transfer function of sample time ``T``.

    ``control.tf('z', dt=T)`` is a ``TypeError`` in python-control 0.10, so ``z`` is built from
    its coefficients.

    Parameters
    ----------
    T : float
        Sample time (s).

    Returns
    -------
    control.TransferFunction
        ``z``, with ``dt = T``.
    """
    ct = _control()
    return ct.tf([1.0, 0.0], [1.0], dt=_check_sample_time(T))


def plant(T: float = SAMPLE_TIME) -> control.TransferFunction:
    """Return the heading plant ``P(z) = T / (z - 1)``: the heading integrates ``omega``.

    Parameters
    ----------
    T : float
        Sample time (s).

    Returns
    -------
    control.TransferFunction
        From the commanded angular rate (rad/s) to the heading (rad).
    """
    z = z_variable(T)
    return T / (z - 1)


def pd_controller(kp: float, kd: float, T: float = SAMPLE_TIME) -> control.TransferFunction:
    """Return the seed's per-tick PD, ``C(z) = Kp + Kd (1 - z^-1)``.

    Parameters
    ----------
    kp, kd : float
        Proportional gain (1/s) and the per-tick derivative gain (1/s; the seed merges the
        1/T of the difference quotient into ``Kd``).
    T : float
        Sample time (s).

    Returns
    -------
    control.TransferFunction
        From the heading error (rad) to the angular-rate command (rad/s).
    """
    kp, kd = _check_gain("Kp", kp), _check_gain("Kd", kd)
    ct = _control()
    T = _check_sample_time(T)
    # ((Kp + Kd) z - Kd) / z, written by coefficients so that no pole-zero pair appears.
    return ct.tf([kp + kd, -kd], [1.0, 0.0], dt=T)


def loop_transfer(kp: float, kd: float, T: float = SAMPLE_TIME) -> control.TransferFunction:
    """Return the open-loop transfer function ``L(z) = C(z) P(z)``.

    Parameters
    ----------
    kp, kd : float
        The PD gains (1/s).
    T : float
        Sample time (s).

    Returns
    -------
    control.TransferFunction
        ``T ((Kp + Kd) z - Kd) / (z (z - 1))``.
    """
    return pd_controller(kp, kd, T) * plant(T)


def closed_loop(kp: float, kd: float, T: float = SAMPLE_TIME) -> control.TransferFunction:
    """Return the closed loop from the heading set point to the heading, ``L / (1 + L)``.

    Parameters
    ----------
    kp, kd : float
        The PD gains (1/s).
    T : float
        Sample time (s).

    Returns
    -------
    control.TransferFunction
        The complementary sensitivity of the heading loop.
    """
    ct = _control()
    return ct.feedback(loop_transfer(kp, kd, T), 1)


def characteristic_polynomial(kp: float, kd: float, T: float = SAMPLE_TIME) -> np.ndarray:
    """Return the coefficients of ``z^2 + (T (Kp + Kd) - 1) z - T Kd``, highest power first.

    Parameters
    ----------
    kp, kd : float
        The PD gains (1/s).
    T : float
        Sample time (s).

    Returns
    -------
    numpy.ndarray
        ``[1, T (Kp + Kd) - 1, -T Kd]``.
    """
    kp, kd = _check_gain("Kp", kp), _check_gain("Kd", kd)
    T = _check_sample_time(T)
    return np.array([1.0, T * (kp + kd) - 1.0, -T * kd])


def _quadratic_roots(kp, kd, T: float) -> tuple[np.ndarray, np.ndarray]:
    kp = np.asarray(kp, dtype=float)
    kd = np.asarray(kd, dtype=float)
    a1 = T * (kp + kd) - 1.0
    a0 = -T * kd
    disc = np.sqrt((a1 * a1 - 4.0 * a0).astype(complex))
    return (-a1 + disc) / 2.0, (-a1 - disc) / 2.0


def closed_loop_poles(kp: float, kd: float, T: float = SAMPLE_TIME) -> np.ndarray:
    """Return the two closed-loop poles, sorted by real part then imaginary part.

    Parameters
    ----------
    kp, kd : float
        The PD gains (1/s).
    T : float
        Sample time (s).

    Returns
    -------
    numpy.ndarray
        Two complex poles in the z-plane; the loop is stable when both lie inside the unit
        circle. Kp = 8, Kd = 2 gives -0.447 and +0.447.
    """
    kp, kd = _check_gain("Kp", kp), _check_gain("Kd", kd)
    p1, p2 = _quadratic_roots(kp, kd, _check_sample_time(T))
    return np.sort_complex(np.array([complex(p1), complex(p2)]))


def spectral_radius(kp, kd, T: float = SAMPLE_TIME) -> np.ndarray:
    """Return the largest closed-loop pole magnitude for arrays of gains (vectorised).

    Parameters
    ----------
    kp, kd : array_like
        PD gains, broadcast against each other.
    T : float
        Sample time (s).

    Returns
    -------
    numpy.ndarray
        ``max |z_i|``; below 1 means stable. Each step of the loop shrinks the slowest error
        mode by this factor, so ``-T / ln(rho)`` is its time constant.
    """
    p1, p2 = _quadratic_roots(kp, kd, _check_sample_time(T))
    return np.maximum(np.abs(p1), np.abs(p2))


def is_stable(kp, kd, T: float = SAMPLE_TIME) -> np.ndarray:
    """Return whether the closed loop is stable, by the Jury conditions (vectorised).

    For ``z^2 + a1 z + a0`` the Jury test is ``|a0| < 1``, ``1 + a1 + a0 > 0`` and
    ``1 - a1 + a0 > 0``; here that is ``|Kd| < 1/T``, ``Kp > 0`` and ``Kp + 2 Kd < 2/T``.

    Parameters
    ----------
    kp, kd : array_like
        PD gains, broadcast against each other.
    T : float
        Sample time (s).

    Returns
    -------
    numpy.ndarray of bool
        True where both poles are strictly inside the unit circle.
    """
    T = _check_sample_time(T)
    kp = np.asarray(kp, dtype=float)
    kd = np.asarray(kd, dtype=float)
    a1 = T * (kp + kd) - 1.0
    a0 = -T * kd
    return (np.abs(a0) < 1.0) & (1.0 + a1 + a0 > 0.0) & (1.0 - a1 + a0 > 0.0)


def jury_region(T: float = SAMPLE_TIME) -> np.ndarray:
    """Return the corners of the stable region in the (Kp, Kd) plane.

    The three Jury inequalities bound a triangle: ``Kp > 0``, ``Kd > -1/T`` and
    ``Kp + 2 Kd < 2/T`` (the fourth, ``Kd < 1/T``, only touches its corner at Kp = 0).

    Parameters
    ----------
    T : float
        Sample time (s).

    Returns
    -------
    numpy.ndarray
        Shape (3, 2): the corners ``(Kp, Kd)``: (0, -1/T), (4/T, -1/T), (0, 1/T).
    """
    T = _check_sample_time(T)
    return np.array([[0.0, -1.0 / T], [4.0 / T, -1.0 / T], [0.0, 1.0 / T]])


# ---------------------------------------------------------------------------------------------
# Step responses
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class StepResponse:
    """The heading loop's answer to a set-point step.

    Attributes
    ----------
    t : numpy.ndarray
        Tick times (s), ``k T``.
    heading : numpy.ndarray
        Heading at each tick (rad), starting from 0.
    omega : numpy.ndarray
        Angular-rate command sent at each tick (rad/s), after any clamp.
    step : float
        The set point (rad).
    """

    t: np.ndarray
    heading: np.ndarray
    omega: np.ndarray
    step: float

    @property
    def overshoot(self) -> float:
        """Largest excursion past the set point, as a fraction of the step (0 if none)."""
        if self.step == 0.0:
            return 0.0
        return max(0.0, float(np.max(self.heading / self.step)) - 1.0)

    def settling_time(self, band: float = 0.02) -> float:
        """Return the first time after which the heading stays within ``band`` of the step.

        Parameters
        ----------
        band : float
            Relative band (0.02 is the usual 2 %).

        Returns
        -------
        float
            Time (s); ``inf`` if the response is still outside the band at its end.
        """
        err = np.abs(self.heading - self.step) > band * abs(self.step)
        if not err.any():
            return float(self.t[0])
        last = int(np.nonzero(err)[0][-1])
        return float(self.t[last + 1]) if last + 1 < len(self.t) else math.inf


def _ticks(duration: float, T: float) -> np.ndarray:
    duration = float(duration)
    if not math.isfinite(duration) or duration <= 0.0:
        raise InputError(f"duration must be a positive number of seconds, got {duration!r}")
    n = round(duration / T) + 1
    return np.arange(n) * T


def step_response(
    kp: float, kd: float, step: float = math.pi / 2, duration: float = 3.0, T: float = SAMPLE_TIME
) -> StepResponse:
    """Return the linear loop's response to a heading step, computed with python-control.

    Parameters
    ----------
    kp, kd : float
        The PD gains (1/s).
    step : float
        Set-point step (rad); the default is a 90 degree turn, the square's corner.
    duration : float
        Length of the response (s).
    T : float
        Sample time (s).

    Returns
    -------
    StepResponse
        Heading and command at each tick (the controller starts with ``previous_error = 0``,
        as the seed's ``setPoint`` leaves it).
    """
    ct = _control()
    T = _check_sample_time(T)
    t = _ticks(duration, T)
    step = _check_gain("step", step)
    heading = ct.step_response(closed_loop(kp, kd, T), T=t).outputs * step
    # Command = C S r: the controller fed by the error of the closed loop.
    command = ct.feedback(pd_controller(kp, kd, T), plant(T))
    omega = ct.step_response(command, T=t).outputs * step
    return StepResponse(t=t, heading=np.asarray(heading), omega=np.asarray(omega), step=step)


def saturated_step_response(
    kp: float,
    kd: float,
    step: float = math.pi / 2,
    omega_max: float = BURGER_OMEGA_MAX,
    duration: float = 3.0,
    T: float = SAMPLE_TIME,
) -> StepResponse:
    """Return the heading loop's step response with the command clamped to ``|omega| <= max``.

    The same loop as :func:`step_response`, stepped tick by tick: ``e = step - phi``,
    ``u = Kp e + Kd (e - e_prev)``, ``omega = clip(u, -omega_max, omega_max)``,
    ``phi += T omega``. With ``omega_max = inf`` it equals the linear response.

    Parameters
    ----------
    kp, kd : float
        The PD gains (1/s).
    step : float
        Set-point step (rad).
    omega_max : float
        Angular-rate limit (rad/s), 2.84 on the Burger; ``math.inf`` for none (Gazebo's
        plugin clamps nothing).
    duration : float
        Length of the response (s).
    T : float
        Sample time (s).

    Returns
    -------
    StepResponse
        Heading and (clamped) command at each tick.
    """
    kp, kd = _check_gain("Kp", kp), _check_gain("Kd", kd)
    step = _check_gain("step", step)
    omega_max = float(omega_max)
    if not omega_max > 0.0:
        raise InputError(f"omega_max must be a positive rate in rad/s (or inf), got {omega_max!r}")
    T = _check_sample_time(T)
    t = _ticks(duration, T)
    heading = np.zeros_like(t)
    omega = np.zeros_like(t)
    phi = 0.0
    e_prev = 0.0
    for k in range(len(t)):
        heading[k] = phi
        e = step - phi
        u = kp * e + kd * (e - e_prev)
        e_prev = e
        w = min(max(u, -omega_max), omega_max)
        omega[k] = w
        phi += T * w
    return StepResponse(t=t, heading=heading, omega=omega, step=step)


# ---------------------------------------------------------------------------------------------
# Margins
# ---------------------------------------------------------------------------------------------


def gain_margin(loop: control.TransferFunction, n: int = 4096) -> tuple[float, float]:
    """Return the gain margin of a discrete SISO loop and its phase-crossover frequency.

    Every real frequency where ``L(e^{jwT})`` is real and negative is a phase crossover; the
    gain margin is the smallest ``1 / |L|`` there. Unlike ``control.stability_margins`` this
    also checks the Nyquist frequency ``z = -1``, where a real-coefficient ``L`` is always
    real, which is where this loop crosses.

    Parameters
    ----------
    loop : control.TransferFunction
        Discrete open-loop transfer function (``dt`` set).
    n : int
        Number of grid points on the upper unit half-circle before refinement.

    Returns
    -------
    (float, float)
        The gain margin (a factor, ``inf`` if the phase never crosses -180 degrees) and the
        frequency (rad/s) where it does (``nan`` if never).
    """
    from scipy.optimize import brentq

    dt = loop.dt
    if dt is None or dt is True or not dt:
        raise InputError("gain_margin needs a discrete-time loop with a numeric dt (sample time)")
    num = np.asarray(loop.num[0][0], dtype=float)
    den = np.asarray(loop.den[0][0], dtype=float)

    def value(theta):
        z = np.exp(1j * np.asarray(theta))
        return np.polyval(num, z) / np.polyval(den, z)

    theta = np.linspace(0.0, math.pi, n + 1)[1:]  # z = 1 is the integrator's pole
    values = value(theta)
    candidates: list[tuple[float, float]] = []
    # The Nyquist end: L(-1) is real.
    end = values[-1].real
    if end < 0.0:
        candidates.append((1.0 / abs(end), math.pi / dt))
    im = values.imag
    for i in np.nonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0)[0]:
        th = brentq(lambda x: value(x).imag, theta[i], theta[i + 1], xtol=1e-14)
        lv = value(th)
        if lv.real < 0.0:
            candidates.append((1.0 / abs(lv.real), th / dt))
    if not candidates:
        return math.inf, math.nan
    return min(candidates)


@dataclass(frozen=True)
class Margins:
    """Stability margins of the heading loop.

    Attributes
    ----------
    gain_margin : float
        Factor by which both gains may grow before the loop goes unstable.
    phase_crossover : float
        Frequency where the phase of L is -180 degrees (rad/s); the Nyquist frequency
        ``pi / T`` for this loop.
    phase_margin : float
        Phase margin (degrees).
    gain_crossover : float
        Frequency where ``|L| = 1`` (rad/s).
    stability_margin : float
        Smallest distance from ``L`` to -1 on the unit circle.
    python_control_gain_margin : float
        What ``control.stability_margins`` reports for the gain margin (``inf`` here: the
        pitfall this class exists to show).
    """

    gain_margin: float
    phase_crossover: float
    phase_margin: float
    gain_crossover: float
    stability_margin: float
    python_control_gain_margin: float

    @property
    def gain_margin_db(self) -> float:
        """The gain margin in decibels, ``20 log10(gm)``."""
        return 20.0 * math.log10(self.gain_margin) if self.gain_margin > 0 else -math.inf


def margins(kp: float, kd: float, T: float = SAMPLE_TIME) -> Margins:
    """Return the gain, phase and stability margins of the heading loop.

    Parameters
    ----------
    kp, kd : float
        The PD gains (1/s).
    T : float
        Sample time (s).

    Returns
    -------
    Margins
        Kp = 8, Kd = 2: gain margin 1.667 (4.4 dB) at 31.4 rad/s, phase margin 73.7 degrees
        at 9.27 rad/s.
    """
    ct = _control()
    loop = loop_transfer(kp, kd, T)
    with warnings.catch_warnings():
        # python-control evaluates L at the integrator's pole z = 1 on the way (a harmless
        # "divide by zero" RuntimeWarning when Kd = 0).
        warnings.simplefilter("ignore", RuntimeWarning)
        gm_ct, pm, sm, _wpc, wgc, _wms = ct.stability_margins(loop)
    gm, wpc = gain_margin(loop)
    return Margins(
        gain_margin=float(gm),
        phase_crossover=float(wpc),
        phase_margin=float(pm),
        gain_crossover=float(wgc),
        stability_margin=float(sm),
        python_control_gain_margin=float(gm_ct),
    )


# ---------------------------------------------------------------------------------------------
# Root locus
# ---------------------------------------------------------------------------------------------


def kp_locus_system(kd: float, T: float = SAMPLE_TIME) -> control.TransferFunction:
    """Return ``G`` with ``1 + Kp G(z) = 0`` the characteristic equation at fixed ``Kd``.

    ``z^2 + (T Kd - 1) z - T Kd + Kp T z = 0`` gives ``G = T z / ((z - 1)(z + T Kd))``: its
    root locus in ``Kp`` starts at the poles 1 and ``-T Kd`` and ends at the zero 0 and at
    infinity.

    Parameters
    ----------
    kd : float
        The fixed derivative gain (1/s).
    T : float
        Sample time (s).

    Returns
    -------
    control.TransferFunction
        The root-locus system in ``Kp``.
    """
    ct = _control()
    kd = _check_gain("Kd", kd)
    T = _check_sample_time(T)
    return ct.tf([T, 0.0], np.polymul([1.0, -1.0], [1.0, T * kd]), dt=T)


def root_locus(kd: float, kp_values, T: float = SAMPLE_TIME) -> np.ndarray:
    """Return the closed-loop poles for each ``Kp`` at fixed ``Kd`` (``control.root_locus_map``).

    Parameters
    ----------
    kd : float
        The fixed derivative gain (1/s).
    kp_values : array_like
        Proportional gains to evaluate (1/s).
    T : float
        Sample time (s).

    Returns
    -------
    numpy.ndarray
        Shape ``(len(kp_values), 2)``: complex poles per gain.
    """
    ct = _control()
    kp_values = np.atleast_1d(np.asarray(kp_values, dtype=float))
    data = ct.root_locus_map(kp_locus_system(kd, T), gains=kp_values)
    return np.asarray(data.loci)


def plot_root_locus(
    kd: float,
    kp_max: float = 30.0,
    mark: tuple[float, ...] = (),
    T: float = SAMPLE_TIME,
    ax: Axes | None = None,
) -> Axes:
    """Plot the root locus in ``Kp`` at fixed ``Kd`` with ``control.root_locus_plot``.

    Parameters
    ----------
    kd : float
        The fixed derivative gain (1/s).
    kp_max : float
        Largest ``Kp`` drawn.
    mark : tuple of float
        Values of ``Kp`` whose poles are marked.
    T : float
        Sample time (s).
    ax : matplotlib.axes.Axes, optional
        Axes to draw in; a new figure if omitted.

    Returns
    -------
    matplotlib.axes.Axes
        The axes, with the unit circle.
    """
    import matplotlib.pyplot as plt

    ct = _control()
    if ax is None:
        _, ax = plt.subplots(figsize=(5.5, 5.0))
    gains = np.linspace(0.0, float(kp_max), 1500)
    ct.root_locus_plot(kp_locus_system(kd, T), gains=gains, ax=ax, title=None)
    for line in ax.get_lines():  # python-control labels its branches "sys[0]"
        line.set_label("_nolegend_")
    if ax.get_legend() is not None:
        ax.get_legend().remove()
    theta = np.linspace(0.0, 2.0 * math.pi, 361)
    ax.plot(np.cos(theta), np.sin(theta), color="0.5", lw=0.8, ls="--")
    for kp in mark:
        poles = closed_loop_poles(kp, kd, T)
        ax.plot(poles.real, poles.imag, "s", ms=7, mfc="none", label=f"Kp = {kp:g}")
    ax.set_aspect("equal")
    ax.set_xlim(-1.6, 1.3)
    ax.set_ylim(-1.3, 1.3)
    ax.set_xlabel("Re z")
    ax.set_ylabel("Im z")
    ax.set_title(f"Root locus in Kp, Kd = {kd:g}")
    if mark:
        ax.legend(loc="lower left", fontsize="small")
    return ax


# ---------------------------------------------------------------------------------------------
# Plots
# ---------------------------------------------------------------------------------------------


def plot_stability_region(
    kp_range: tuple[float, float] = (-2.0, 42.0),
    kd_range: tuple[float, float] = (-12.0, 12.0),
    n: int = 300,
    mark: tuple[tuple[float, float], ...] = (),
    T: float = SAMPLE_TIME,
    ax: Axes | None = None,
) -> Axes:
    """Plot the spectral radius over the (Kp, Kd) plane with the Jury triangle on top.

    Parameters
    ----------
    kp_range, kd_range : tuple of float
        Extent of the plane (1/s).
    n : int
        Grid points per axis (vectorised: 300 x 300 takes milliseconds).
    mark : tuple of (Kp, Kd)
        Gain sets to mark.
    T : float
        Sample time (s).
    ax : matplotlib.axes.Axes, optional
        Axes to draw in; a new figure if omitted.

    Returns
    -------
    matplotlib.axes.Axes
        The axes.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6.5, 4.5))
    kp = np.linspace(*kp_range, n)
    kd = np.linspace(*kd_range, n)
    KP, KD = np.meshgrid(kp, kd)
    rho = spectral_radius(KP, KD, T)
    levels = np.linspace(0.0, 1.0, 11)
    cs = ax.contourf(KP, KD, np.where(rho < 1.0, rho, np.nan), levels=levels, cmap="viridis")
    ax.figure.colorbar(cs, ax=ax, label="largest |pole| (stable region)")
    corners = jury_region(T)
    ax.fill(corners[:, 0], corners[:, 1], fill=False, ec="k", lw=1.5, label="Jury boundary")
    for kp_m, kd_m in mark:
        ax.plot(kp_m, kd_m, "o", mfc="w", mec="k")
    if mark:
        from turtlesim2d.plotting import label_points

        label_points(ax, [(float(a), float(b)) for a, b in mark],
                     [f"({a:g}, {b:g})" for a, b in mark])
    ax.set_xlim(*kp_range)
    ax.set_ylim(*kd_range)
    ax.set_xlabel("Kp (1/s)")
    ax.set_ylabel("Kd (1/s)")
    ax.set_title(f"Stable gains of the {1 / T:g} Hz heading loop")
    ax.legend(loc="upper right", fontsize="small")
    return ax


def plot_step_responses(
    gains: list[tuple[float, float]],
    step: float = math.pi / 2,
    duration: float = 3.0,
    omega_max: float | None = None,
    T: float = SAMPLE_TIME,
    axes: tuple[Axes, Axes] | None = None,
) -> tuple[Axes, Axes]:
    """Plot heading and command step responses for several gain sets.

    Parameters
    ----------
    gains : list of (Kp, Kd)
        Gain sets.
    step : float
        Set-point step (rad).
    duration : float
        Length of each response (s).
    omega_max : float, optional
        If given, the clamped responses (:func:`saturated_step_response`) are drawn instead of
        the linear ones.
    T : float
        Sample time (s).
    axes : (Axes, Axes), optional
        Axes for heading and command; a new figure if omitted.

    Returns
    -------
    (Axes, Axes)
        The heading and the command axes; the legend is below the command axes, outside
        the curves.
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(2, 1, sharex=True, figsize=(6.5, 5.0), layout="constrained")
    ax_h, ax_w = axes
    for kp, kd in gains:
        if omega_max is None:
            r = step_response(kp, kd, step, duration, T)
        else:
            r = saturated_step_response(kp, kd, step, omega_max, duration, T)
        label = f"Kp = {kp:g}, Kd = {kd:g}"
        # The heading ramps at a constant rate between ticks: a line, not a staircase.
        ax_h.plot(r.t, np.degrees(r.heading), ".-", ms=3, label=label)
        ax_w.step(r.t, r.omega, where="post", label=label)
    ax_h.axhline(math.degrees(step), color="0.4", lw=0.8, ls="--")
    ax_h.set_ylabel("heading (deg)")
    ax_w.set_ylabel("ω command (rad/s)")
    ax_w.set_xlabel("t (s)")
    # Below the command axes, clear of every curve (a layout engine or tight_layout makes room).
    ax_w.legend(*ax_h.get_legend_handles_labels(), loc="upper center",
                bbox_to_anchor=(0.5, -0.3), ncols=min(len(gains), 3), fontsize="small",
                frameon=False)
    ax_h.grid(True)
    ax_w.grid(True)
    return ax_h, ax_w


# ---------------------------------------------------------------------------------------------
# Theory against simulation
# ---------------------------------------------------------------------------------------------


def simulated_turn(
    kp: float,
    kd: float,
    step: float = math.pi / 2,
    duration: float = 3.0,
    profile: str = "gazebo",
    **profile_options: object,
) -> StepResponse:
    """Turn the simulated Burger in place under the seed's PD, like the linear loop's step.

    The robot starts at rest facing +x; every 0.1 s the heading PD
    (:class:`~turtlesim2d.controller.HeadingController`, set point ``step``) reads the latest
    odometry yaw and sends ``cmd_vel = (0, omega)``. The simulator adds what the linear model
    leaves out: the 30 Hz plugin update, the wheel ramp, slip, and (``"burger"``) the clamp.

    Parameters
    ----------
    kp, kd : float
        The PD gains (1/s).
    step : float
        Heading set point (rad), within (-pi, pi).
    duration : float
        Length of the run (s).
    profile : str
        ``"gazebo"`` or ``"burger"``.
    **profile_options
        Profile options to change (see :func:`turtlesim2d.model.get_profile`).

    Returns
    -------
    StepResponse
        The odometry heading (unwrapped) and the command at each tick, on the same time grid
        as :func:`step_response`.
    """
    from turtlesim2d.controller import HeadingController
    from turtlesim2d.model import NS_PER_S, Burger

    kp, kd = _check_gain("Kp", kp), _check_gain("Kd", kd)
    step = _check_gain("step", step)
    t = _ticks(duration, SAMPLE_TIME)
    robot = Burger(profile, record=False, **profile_options)
    pd = HeadingController(kp, kd)
    pd.setPoint(step)
    heading = np.zeros_like(t)
    omega = np.zeros_like(t)
    period_ns = round(SAMPLE_TIME * NS_PER_S)
    for k in range(len(t)):
        theta = robot.odometry.theta
        heading[k] = theta
        omega[k] = pd.update(theta)
        robot.command(0.0, omega[k])
        robot.advance_to((k + 1) * period_ns)
    return StepResponse(t=t, heading=np.unwrap(heading), omega=omega, step=step)


def compare_turn(
    kp: float,
    kd: float,
    step: float = math.pi / 2,
    duration: float = 3.0,
    profile: str = "gazebo",
) -> dict[str, Any]:
    """Compare the linear prediction of a turn with the simulator's, as numbers.

    Parameters
    ----------
    kp, kd : float
        The PD gains (1/s).
    step : float
        Heading set point (rad).
    duration : float
        Length of the runs (s).
    profile : str
        Simulator profile.

    Returns
    -------
    dict
        ``"linear"``, ``"clamped"`` (the linear loop with the Burger's 2.84 rad/s clamp) and
        ``"simulated"`` (StepResponse); ``"rms"`` and ``"max"``: the heading difference
        simulated - linear over the run (rad); ``"rms_clamped"``: the same against the clamped
        loop; the overshoots (fractions of the step) and 2 % settling times (s).
    """
    lin = step_response(kp, kd, step, duration)
    clamped = saturated_step_response(kp, kd, step, BURGER_OMEGA_MAX, duration)
    sim = simulated_turn(kp, kd, step, duration, profile)
    diff = sim.heading - lin.heading
    return {
        "linear": lin,
        "clamped": clamped,
        "simulated": sim,
        "rms": float(np.sqrt(np.mean(diff**2))),
        "max": float(np.max(np.abs(diff))),
        "rms_clamped": float(np.sqrt(np.mean((sim.heading - clamped.heading) ** 2))),
        "overshoot_linear": lin.overshoot,
        "overshoot_simulated": sim.overshoot,
        "settling_linear": lin.settling_time(),
        "settling_simulated": sim.settling_time(),
    }

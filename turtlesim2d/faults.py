"""Disturbances and faults, seeded and reproducible: what the real robot does to a controller.

A :class:`Faults` describes everything that can go wrong between the controller and the
robot, and :class:`FaultyBurger` is a :class:`~turtlesim2d.model.Burger` that suffers it. It
is a drop-in robot: ``run_mission(robot=FaultyBurger("gazebo", faults=...))`` flies the
mission under the faults, and the student-script runtime drives the same object through
``command`` / ``advance_to`` / ``reset``.

The faults, each off by default:

odometry noise
    Gaussian noise of standard deviation ``odom_noise = (x, y, theta)`` (m, m, rad) added to
    every odometry message's pose (a fresh draw per message). The twist (v, omega) in the
    message stays true, so "the robot is at rest" is still seen.
wheel slip
    ``wheel_scale = (left, right)``: each wheel's speed over the ground is that factor times
    its joint speed, all the time (0.95 is a wheel that slips 5 %). A :class:`SlipEpisode`
    multiplies the factors by ``scale`` from ``start`` for ``duration`` seconds (a patch of
    ice, a wheel on a cable). The slip acts on what the ground speed follows: with the
    gazebo profile's traction limit it still ramps at that limit.
command latency
    A ``cmd_vel`` reaches the robot ``command_latency`` seconds after it is sent (then takes
    effect at the next plugin update, as any command), or ``command_latency_ticks`` plugin
    updates later than it would have.
odometry latency
    An odometry message is delivered ``odometry_latency`` seconds after its stamp, or
    ``odometry_latency_ticks`` plugin updates after it was published.
dropped odometry
    Each published message (except the spawn message) is lost with probability
    ``drop_probability``; the controller keeps the last message it received.

Reproducibility: the random numbers come from ``numpy.random.SeedSequence(seed)``, spawned
into one stream for the noise and one for the drops, drawn in fixed blocks of
:data:`BLOCK` messages, so message *k* of a run always gets the same noise and drop verdict,
whatever else is switched on, and the batch simulator (:mod:`turtlesim2d.batch`) reproduces
a :class:`FaultyBurger` run exactly. The ground truth (``history()``, ``pose``) is never
disturbed: the grader judges where the robot really went.
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from turtlesim2d.angles import wrap_angle
from turtlesim2d.errors import InputError
from turtlesim2d.model import (
    BURGER,
    NS_PER_S,
    Burger,
    Geometry,
    Odometry,
    Profile,
    finite_command,
)

__all__ = ["BLOCK", "NOMINAL", "FaultStreams", "Faults", "FaultyBurger", "SlipEpisode"]

#: Messages per block of random numbers (noise rows and drop verdicts).
BLOCK = 1024


def _number(
    name: str,
    value: object,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InputError(f"{name} must be a number, not {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise InputError(f"{name} must be finite, not {out}")
    if low is not None and (out < low or (low_open and out == low)):
        bound = ">" if low_open else ">="
        raise InputError(f"{name} must be {bound} {low:g}, not {out:g}")
    if high is not None and (out > high or (high_open and out == high)):
        bound = "<" if high_open else "<="
        raise InputError(f"{name} must be {bound} {high:g}, not {out:g}")
    return out


def _pair(name: str, value: object, **bounds: Any) -> tuple[float, float]:
    if isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool):
        v = _number(name, value, **bounds)
        return v, v
    try:
        items = tuple(value)  # type: ignore[arg-type]
    except TypeError:
        raise InputError(
            f"{name} must be a number or a (left, right) pair, not {value!r}"
        ) from None
    if len(items) != 2:
        raise InputError(f"{name} must be a (left, right) pair, not {value!r}")
    return _number(f"{name}[0]", items[0], **bounds), _number(f"{name}[1]", items[1], **bounds)


def _ticks(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
        raise InputError(f"{name} counts plugin updates: give a whole number >= 0, not {value!r}")
    return int(value)


@dataclass(frozen=True)
class SlipEpisode:
    """A stretch of time during which the wheels slip more.

    Parameters
    ----------
    start : float
        When it begins (s of simulated time).
    duration : float
        How long it lasts (s).
    scale : float or (float, float)
        Factor on each wheel's ground speed while it lasts (left, right); one number for
        both wheels. 0.5 is a wheel that delivers half its speed, 0 a wheel spinning on ice.
    """

    start: float
    duration: float
    scale: tuple[float, float] | float = 0.5

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _number("slip start", self.start, low=0.0))
        object.__setattr__(self, "duration", _number("slip duration", self.duration, low=0.0))
        object.__setattr__(self, "scale", _pair("slip scale", self.scale, low=0.0))

    @property
    def end(self) -> float:
        """When it ends (s)."""
        return self.start + self.duration


@dataclass(frozen=True)
class Faults:
    """What goes wrong between the controller and the robot (all off by default).

    Parameters
    ----------
    odom_noise : (float, float, float)
        Standard deviation of the Gaussian noise on odometry x, y (m) and theta (rad).
    wheel_scale : float or (float, float)
        Ground speed over joint speed of the left and right wheel (1 = no slip).
    slip : SlipEpisode, optional
        A slip episode on top of ``wheel_scale``.
    command_latency : float
        Delay of each ``cmd_vel`` on its way to the robot (s).
    command_latency_ticks : int
        Extra plugin updates (1/30 s each) before a command takes effect.
    odometry_latency : float
        Delay of each odometry message on its way to the controller (s).
    odometry_latency_ticks : int
        Plugin updates by which each odometry message is late.
    drop_probability : float
        Probability that an odometry message is lost, in [0, 1).
    seed : int
        Seed of the noise and the drops.
    odom_bias : (float, float, float)
        A constant error added to odometry x, y (m) and theta (rad) from ``bias_start`` on:
        the robot is not where its odometry says (the closed-loop check of
        :mod:`turtlesim2d.closedloop` injects one mid-leg and watches the commands react).
    bias_start : float
        Simulated time from which ``odom_bias`` applies (s).

    Examples
    --------
    >>> f = Faults(odom_noise=(0.01, 0.01, 0.005), wheel_scale=(1.0, 0.97), seed=3)
    >>> f.is_nominal, f.with_seed(4).seed
    (False, 4)
    >>> Faults().is_nominal
    True
    """

    odom_noise: tuple[float, float, float] = (0.0, 0.0, 0.0)
    wheel_scale: tuple[float, float] | float = (1.0, 1.0)
    slip: SlipEpisode | None = None
    command_latency: float = 0.0
    command_latency_ticks: int = 0
    odometry_latency: float = 0.0
    odometry_latency_ticks: int = 0
    drop_probability: float = 0.0
    seed: int = 0
    odom_bias: tuple[float, float, float] = (0.0, 0.0, 0.0)
    bias_start: float = 0.0

    def __post_init__(self) -> None:
        try:
            noise = tuple(self.odom_noise)
        except TypeError:
            raise InputError(
                f"odom_noise must be three standard deviations (x, y, theta), not "
                f"{self.odom_noise!r}"
            ) from None
        if len(noise) != 3:
            raise InputError(
                f"odom_noise must be three standard deviations (x, y, theta), not {noise!r}"
            )
        noise = tuple(_number(f"odom_noise[{i}]", s, low=0.0) for i, s in enumerate(noise))
        object.__setattr__(self, "odom_noise", noise)
        object.__setattr__(self, "wheel_scale", _pair("wheel_scale", self.wheel_scale, low=0.0))
        if self.slip is not None and not isinstance(self.slip, SlipEpisode):
            raise InputError(f"slip must be a SlipEpisode or None, not {self.slip!r}")
        for name in ("command_latency", "odometry_latency"):
            object.__setattr__(self, name, _number(name, getattr(self, name), low=0.0))
        for name in ("command_latency_ticks", "odometry_latency_ticks"):
            object.__setattr__(self, name, _ticks(name, getattr(self, name)))
        for kind in ("command", "odometry"):
            if getattr(self, f"{kind}_latency") > 0 and getattr(self, f"{kind}_latency_ticks") > 0:
                raise InputError(
                    f"give {kind}_latency in seconds or in ticks ({kind}_latency_ticks), not both"
                )
        object.__setattr__(
            self,
            "drop_probability",
            _number("drop_probability", self.drop_probability, low=0.0, high=1.0, high_open=True),
        )
        try:
            bias = tuple(self.odom_bias)
        except TypeError:
            bias = ()
        if len(bias) != 3:
            raise InputError(
                f"odom_bias must be three errors (x m, y m, theta rad), not {self.odom_bias!r}"
            )
        object.__setattr__(self, "odom_bias",
                           tuple(_number(f"odom_bias[{i}]", b) for i, b in enumerate(bias)))
        object.__setattr__(self, "bias_start", _number("bias_start", self.bias_start, low=0.0))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer):
            raise InputError(f"seed must be a whole number, not {self.seed!r}")
        if self.seed < 0:
            raise InputError(f"seed must be >= 0, not {self.seed}")
        object.__setattr__(self, "seed", int(self.seed))

    # -- views -----------------------------------------------------------------------
    @property
    def is_nominal(self) -> bool:
        """True when nothing is switched on (a FaultyBurger then behaves as a Burger)."""
        return (
            not self.has_noise
            and not self.has_slip
            and self.command_latency == 0
            and self.command_latency_ticks == 0
            and self.odometry_latency == 0
            and self.odometry_latency_ticks == 0
            and self.drop_probability == 0
            and not self.has_bias
        )

    @property
    def has_bias(self) -> bool:
        """True when an odometry bias is set."""
        return any(b != 0 for b in self.odom_bias)

    @property
    def has_noise(self) -> bool:
        """True when odometry noise is on."""
        return any(s > 0 for s in self.odom_noise)

    @property
    def has_slip(self) -> bool:
        """True when a wheel scale differs from 1 or a slip episode is set."""
        return self.wheel_scale != (1.0, 1.0) or (
            self.slip is not None and self.slip.duration > 0 and self.slip.scale != (1.0, 1.0)
        )

    def with_seed(self, seed: int) -> Faults:
        """Return the same faults with another seed.

        Parameters
        ----------
        seed : int
            The new seed.

        Returns
        -------
        Faults
            A copy.
        """
        return replace(self, seed=seed)

    def scale_at(self, t: float) -> tuple[float, float]:
        """Return the wheels' ground-speed factors (left, right) at time ``t`` (s).

        Parameters
        ----------
        t : float
            Simulated time (s).

        Returns
        -------
        tuple of float
            ``wheel_scale``, times the episode's scale while it lasts.
        """
        s0, s1 = self.wheel_scale
        ep = self.slip
        if ep is not None and ep.start <= t < ep.end:
            return s0 * ep.scale[0], s1 * ep.scale[1]
        return s0, s1

    def to_dict(self) -> dict[str, Any]:
        """Return the faults as plain JSON-ready types."""
        d = asdict(self)
        d["odom_noise"] = list(self.odom_noise)
        d["odom_bias"] = list(self.odom_bias)
        d["wheel_scale"] = list(self.wheel_scale)  # type: ignore[arg-type]
        if self.slip is not None:
            d["slip"]["scale"] = list(self.slip.scale)  # type: ignore[arg-type]
        return d

    def describe(self) -> str:
        """Return a one-line, human-readable summary, e.g. ``noise 0.01 m / 0.005 rad``."""
        parts = []
        if self.has_noise:
            sx, sy, st = self.odom_noise
            parts.append(f"odometry noise ({sx:g}, {sy:g}) m, {st:g} rad")
        if self.wheel_scale != (1.0, 1.0):
            parts.append(f"wheel scale L {self.wheel_scale[0]:g} R {self.wheel_scale[1]:g}")
        if self.slip is not None and self.has_slip and self.slip.duration > 0:
            ep = self.slip
            parts.append(
                f"slip x({ep.scale[0]:g}, {ep.scale[1]:g}) from {ep.start:g} s for "
                f"{ep.duration:g} s"
            )
        if self.command_latency:
            parts.append(f"command latency {self.command_latency:g} s")
        if self.command_latency_ticks:
            parts.append(f"command latency {self.command_latency_ticks} updates")
        if self.odometry_latency:
            parts.append(f"odometry latency {self.odometry_latency:g} s")
        if self.odometry_latency_ticks:
            parts.append(f"odometry latency {self.odometry_latency_ticks} updates")
        if self.drop_probability:
            parts.append(f"{100 * self.drop_probability:g} % odometry dropped")
        if self.has_bias:
            bx, by, bt = self.odom_bias
            parts.append(
                f"odometry off by ({bx:g}, {by:g}) m, {bt:g} rad from {self.bias_start:g} s"
            )
        return ", ".join(parts) if parts else "no faults"


#: No faults at all.
NOMINAL = Faults()


@dataclass
class FaultStreams:
    """The random numbers of one seeded run, message by message.

    Row *k* (the *k*-th odometry message, 0 = the spawn message) of the noise and of the
    drop verdicts is the same however the rows are consumed.

    Parameters
    ----------
    faults : Faults
        The faults; only ``odom_noise``, ``drop_probability`` and ``seed`` matter here.
    """

    faults: Faults
    _noise_rng: np.random.Generator = field(init=False, repr=False)
    _drop_rng: np.random.Generator = field(init=False, repr=False)
    _noise: np.ndarray = field(init=False, repr=False)
    _drop: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        noise_seq, drop_seq = np.random.SeedSequence(self.faults.seed).spawn(2)
        self._noise_rng = np.random.default_rng(noise_seq)
        self._drop_rng = np.random.default_rng(drop_seq)
        self._noise = np.empty((0, 3))
        self._drop = np.empty(0, dtype=bool)

    def noise(self, upto: int) -> np.ndarray:
        """Return the noise rows of messages 0 .. ``upto - 1``.

        Parameters
        ----------
        upto : int
            Number of messages.

        Returns
        -------
        numpy.ndarray
            Shape (upto, 3): x, y (m) and theta (rad) noise of each message.
        """
        std = np.asarray(self.faults.odom_noise)
        while self._noise.shape[0] < upto:
            block = self._noise_rng.standard_normal((BLOCK, 3)) * std
            self._noise = np.concatenate([self._noise, block])
        return self._noise[:upto]

    def dropped(self, upto: int) -> np.ndarray:
        """Return the drop verdicts of messages 0 .. ``upto - 1``.

        Parameters
        ----------
        upto : int
            Number of messages.

        Returns
        -------
        numpy.ndarray of bool
            True where the message is lost (message 0, the spawn message, never is).
        """
        p = self.faults.drop_probability
        while self._drop.shape[0] < upto:
            block = self._drop_rng.random(BLOCK) < p
            if self._drop.shape[0] == 0:
                block[0] = False
            self._drop = np.concatenate([self._drop, block])
        return self._drop[:upto]


class FaultyBurger(Burger):
    """A :class:`~turtlesim2d.model.Burger` under :class:`Faults`.

    ``odometry`` and the messages :meth:`advance_to` returns are what the controller
    receives (noisy, late, some lost); ``pose``, ``history()`` and :attr:`true_odometry` are
    the truth. With ``Faults()`` it behaves exactly as a :class:`Burger`.

    Parameters
    ----------
    profile : str or Profile, optional
        ``"gazebo"`` (default) or ``"burger"``, or a :class:`~turtlesim2d.model.Profile`.
    faults : Faults, optional
        The faults (none by default).
    geometry : Geometry, optional
        Wheel radius, separation and limits.
    pose : tuple of float, optional
        Spawn pose (x, y, theta).
    record : bool, optional
        Keep the ground truth for ``history()`` (default True).
    **overrides
        Profile options to change.

    Examples
    --------
    >>> from turtlesim2d.mission import run_mission
    >>> robot = FaultyBurger("gazebo", faults=Faults(wheel_scale=(1.0, 0.9)))
    >>> run_mission(robot=robot).grade().vertices_reached
    4
    """

    def __init__(
        self,
        profile: str | Profile = "gazebo",
        *,
        faults: Faults = NOMINAL,
        geometry: Geometry = BURGER,
        pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
        record: bool = True,
        **overrides: object,
    ) -> None:
        if not isinstance(faults, Faults):
            raise InputError(f"faults must be a turtlesim2d.faults.Faults, not {faults!r}")
        self.faults = faults
        self._bias_start_ns = round(faults.bias_start * NS_PER_S)
        self._streams = FaultStreams(faults)
        self._n_published = 0
        self._cmd_queue: deque[tuple[int, float, float]] = deque()  # (due ns, v, omega)
        self._cmd_ticks: deque[list] = deque()  # [updates to wait, v, omega]
        self._odom_queue: deque[tuple[int, Odometry]] = deque()  # (due ns or update, msg)
        self._updates = 0
        super().__init__(profile, geometry=geometry, pose=pose, record=record, **overrides)
        self.true_odometry = self.odometry
        first = self._disturb(self.odometry)  # the spawn message is never late or lost
        assert first is not None
        self.odometry = first
        self._cmd_latency_ns = round(faults.command_latency * NS_PER_S)
        self._odom_latency_ns = round(faults.odometry_latency * NS_PER_S)
        ep = faults.slip
        self._slip_ns = (
            (round(ep.start * NS_PER_S), round(ep.end * NS_PER_S))
            if ep is not None and ep.duration > 0
            else None
        )

    # -- messages in -----------------------------------------------------------------
    def command(self, v: float, omega: float) -> None:
        """Send a ``cmd_vel`` now; it reaches the robot after the command latency.

        Parameters
        ----------
        v : float
            ``linear.x`` (m/s).
        omega : float
            ``angular.z`` (rad/s).
        """
        v, omega = finite_command(v, omega)
        f = self.faults
        if f.command_latency_ticks:
            self._cmd_ticks.append([f.command_latency_ticks, v, omega])
        elif self._cmd_latency_ns:
            self._cmd_queue.append((self.time_ns + self._cmd_latency_ns, v, omega))
        else:
            super().command(v, omega)

    # -- time ------------------------------------------------------------------------
    def advance_to(self, t_ns: int) -> list[Odometry]:
        """Run the robot up to simulated time ``t_ns``.

        Parameters
        ----------
        t_ns : int
            Target time (ns).

        Returns
        -------
        list of Odometry
            The messages *delivered* to the controller on the way (noisy, late, some lost),
            oldest first.
        """
        t_ns = int(t_ns)
        out: list[Odometry] = []
        queue = self._cmd_queue
        while True:
            nxt = self._next_update_ns
            # Commands that arrive before the next update (one arriving at the very time of
            # an update is read at the following one, as a command sent then would be).
            while queue and queue[0][0] < nxt and queue[0][0] <= t_ns:
                due, v, omega = queue.popleft()
                self._move_faulty(due - self.time_ns)
                self.time_ns = max(self.time_ns, due)
                Burger.command(self, v, omega)
            if nxt > t_ns:
                break
            self._move_faulty(nxt - self.time_ns)
            self.time_ns = nxt
            truth = self._publish()
            self.true_odometry = truth
            self._updates += 1
            self._queue_odometry(truth)
            self._deliver_odometry(out)
            self._tick_commands()
            self._update_wheels(nxt)
            self._last_update_ns += self._period_ns
            self._next_update_ns = self._schedule(self._last_update_ns)
        if t_ns > self.time_ns:
            self._move_faulty(t_ns - self.time_ns)
            self.time_ns = t_ns
        self._deliver_odometry(out)
        return out

    # -- internals -------------------------------------------------------------------
    def _disturb(self, msg: Odometry) -> Odometry | None:
        """Apply noise and drops to message number ``_n_published``."""
        k = self._n_published
        self._n_published += 1
        f = self.faults
        if f.drop_probability and self._streams.dropped(k + 1)[k]:
            return None
        if f.has_noise:
            nx, ny, nth = self._streams.noise(k + 1)[k]
            msg = replace(msg, x=msg.x + float(nx), y=msg.y + float(ny),
                          theta=wrap_angle(msg.theta + float(nth)))
        if f.has_bias and msg.stamp_ns >= self._bias_start_ns:
            bx, by, bt = f.odom_bias
            msg = replace(msg, x=msg.x + bx, y=msg.y + by, theta=wrap_angle(msg.theta + bt))
        return msg

    def _queue_odometry(self, truth: Odometry) -> None:
        msg = self._disturb(truth)
        if msg is None:
            return
        f = self.faults
        if f.odometry_latency_ticks:
            due = self._updates + f.odometry_latency_ticks
        else:
            due = truth.stamp_ns + self._odom_latency_ns
        self._odom_queue.append((due, msg))

    def _deliver_odometry(self, out: list[Odometry]) -> None:
        queue = self._odom_queue
        ticks = self.faults.odometry_latency_ticks > 0
        now = self._updates if ticks else self.time_ns
        while queue and queue[0][0] <= now:
            msg = queue.popleft()[1]
            self.odometry = msg
            out.append(msg)

    def _tick_commands(self) -> None:
        """At an update: deliver the commands whose extra updates are over."""
        if not self._cmd_ticks:
            return
        for entry in list(self._cmd_ticks):
            if entry[0] == 0:
                self._cmd_ticks.popleft()
                Burger.command(self, entry[1], entry[2])
            else:
                entry[0] -= 1

    def _move_faulty(self, dt_ns: int) -> None:
        """Move for ``dt_ns`` from ``time_ns`` with the wheels' ground speeds scaled."""
        if dt_ns <= 0:
            return
        if not self.faults.has_slip:
            self._move(dt_ns)
            return
        start = self.time_ns
        end = start + dt_ns
        cuts = [start]
        if self._slip_ns is not None:
            cuts += [c for c in self._slip_ns if start < c < end]
        cuts.append(end)
        joint = self._joint
        f = self.faults
        for a, b in itertools.pairwise(cuts):
            s0, s1 = f.wheel_scale
            if self._slip_ns is not None and self._slip_ns[0] <= a < self._slip_ns[1]:
                assert f.slip is not None
                s0, s1 = s0 * f.slip.scale[0], s1 * f.slip.scale[1]
            self._joint = [joint[0] * s0, joint[1] * s1]
            try:
                self._move(b - a)
            finally:
                self._joint = joint

"""The kinematic TurtleBot3 Burger and the two behaviour profiles.

The model has three layers, each usable on its own:

* geometry: :data:`BURGER` and the conversions :func:`wheel_speeds` / :func:`body_twist`
  between the body twist (v, omega) and the wheels' rim speeds;
* the integrator: :func:`arc_step`, the exact solution of the unicycle equations for a
  constant (v, omega) over one step (the robot moves on a circular arc, or a straight line
  when omega = 0), not an Euler step;
* the robot: :class:`Burger`, which receives ``cmd_vel`` and ``/reset`` messages, runs the
  wheel controller at its 30 Hz update and publishes odometry, under a :class:`Profile`.

Two profiles are built in (:data:`PROFILES`):

``gazebo`` (the default: the autograder runs Gazebo)
    What ``gazebo_ros_diff_drive`` does as TurtleBot3 configures it: the last command is held
    until the next one (no timeout, no speed clamp), only ``linear.x`` and ``angular.z``
    count, the wheels follow the plugin's 1 m/s^2 ramp exactly as its code runs (including
    the snap rule and the stale accumulator it leaves behind), the wheels slip on Gazebo's
    low friction (a traction limit of 0.9 m/s^2 on each wheel's ground speed), odometry is
    the true pose at 30 Hz and ``/reset`` does nothing.
``burger`` (the real robot)
    The OpenCR firmware: v and omega each clamped to 0.22 m/s and 2.84 rad/s, the wheels stop
    when no command has come for 0.5 s, ``/reset`` zeroes the odometry, no slip.

Sources and measurements are in ``shared/notes/facts.md``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field, fields, replace
from typing import Literal

import numpy as np

from turtlesim2d.angles import wrap_angle
from turtlesim2d.errors import InputError

__all__ = [
    "BURGER",
    "PROFILES",
    "Burger",
    "Geometry",
    "Odometry",
    "Profile",
    "arc_step",
    "body_twist",
    "finite_command",
    "get_profile",
    "wheel_speeds",
]

NS_PER_S = 1_000_000_000
_TWO_PI = 2.0 * math.pi
_PI = math.pi
_remainder = math.remainder
_new = object.__new__


@dataclass(frozen=True)
class Geometry:
    """Geometry and speed limits of a differential-drive robot.

    Parameters
    ----------
    wheel_radius : float
        Wheel radius (m).
    wheel_separation : float
        Distance between the two wheels' contact points (m).
    max_linear : float
        Largest forward speed the firmware accepts (m/s).
    max_angular : float
        Largest turn rate the firmware accepts (rad/s).
    """

    wheel_radius: float = 0.033
    wheel_separation: float = 0.160
    max_linear: float = 0.22
    max_angular: float = 2.84


#: The TurtleBot3 Burger (ROBOTIS turtlebot3 description and OpenCR firmware).
BURGER = Geometry()


def wheel_speeds(
    v: float, omega: float, wheel_separation: float = BURGER.wheel_separation
) -> tuple[float, float]:
    """Convert a body twist to the wheels' rim speeds.

    Parameters
    ----------
    v : float
        Forward speed of the point midway between the wheels (m/s).
    omega : float
        Turn rate, counter-clockwise positive (rad/s).
    wheel_separation : float, optional
        Distance between the wheels (m).

    Returns
    -------
    left, right : float
        Rim speeds of the left and right wheel (m/s); divide by the wheel radius for the
        joint speed in rad/s.

    Examples
    --------
    >>> wheel_speeds(0.0, 1.0)
    (-0.08, 0.08)
    """
    half = 0.5 * wheel_separation * omega
    return v - half, v + half


def body_twist(
    left: float, right: float, wheel_separation: float = BURGER.wheel_separation
) -> tuple[float, float]:
    """Convert the wheels' rim speeds to a body twist, the inverse of :func:`wheel_speeds`.

    Parameters
    ----------
    left, right : float
        Rim speeds of the left and right wheel (m/s).
    wheel_separation : float, optional
        Distance between the wheels (m).

    Returns
    -------
    v, omega : float
        Forward speed (m/s) and turn rate (rad/s, counter-clockwise positive).

    Examples
    --------
    >>> body_twist(-0.08, 0.08)
    (0.0, 1.0)
    """
    return 0.5 * (left + right), (right - left) / wheel_separation


def arc_step(
    x: float, y: float, theta: float, v: float, omega: float, dt: float
) -> tuple[float, float, float]:
    """Advance a unicycle pose exactly for a constant twist over one step.

    With v and omega constant the robot moves on a circular arc of radius v/omega. The step
    uses the chord form of the closed-form solution: the chord has length
    ``v dt sinc(omega dt / 2)`` and points along ``theta + omega dt / 2``, which is exact for
    every omega and stays accurate as omega goes to 0 (where it becomes the straight line).

    Parameters
    ----------
    x, y : float
        Position (m).
    theta : float
        Heading (rad); the result is not wrapped.
    v : float
        Forward speed (m/s).
    omega : float
        Turn rate (rad/s).
    dt : float
        Step length (s).

    Returns
    -------
    x, y, theta : float
        The pose after the step.

    Examples
    --------
    Half a turn on a circle of radius 1 m ends 2 m to the left:

    >>> x, y, th = arc_step(0.0, 0.0, 0.0, 1.0, 1.0, math.pi)
    >>> round(x, 12) + 0.0, round(y, 12), round(th, 12)
    (0.0, 2.0, 3.14159265359)
    """
    half = 0.5 * omega * dt
    # sin(h)/h, with its Taylor series where the division would lose digits.
    sinc = 1.0 - half * half / 6.0 if abs(half) < 1e-4 else math.sin(half) / half
    chord = v * dt * sinc
    heading = theta + half
    return x + chord * math.cos(heading), y + chord * math.sin(heading), theta + 2.0 * half


WheelRule = Literal["plugin", "simplified", "none"]


@dataclass(frozen=True)
class Profile:
    """How the robot turns commands into motion: one of :data:`PROFILES`, or a variant.

    Parameters
    ----------
    name : str
        The profile's name.
    clamp : bool
        Clamp v and omega each to the geometry's limits (the real firmware does; the Gazebo
        plugin does not).
    command_timeout : float or None
        Stop the wheels when no command has come for this long (s); None holds the last
        command forever (Gazebo).
    wheel_rule : {"plugin", "simplified", "none"}
        How wheel speeds approach their targets at each update. ``"plugin"``: the
        gazebo_ros_diff_drive rule exactly as its code runs (snap both wheels to their
        targets when either is within 0.01 m/s; otherwise ramp each wheel's own accumulator
        by at most ``wheel_acceleration * dt``; a snap leaves the accumulators stale).
        ``"simplified"``: the same ramp without the stale accumulator (each wheel ramps from
        its present speed). ``"none"``: the wheels take their targets at once.
    wheel_acceleration : float
        The ramp's acceleration limit (m/s^2 at the rim).
    traction_limit : float or None
        Largest rate at which a wheel's ground speed can follow its joint speed (m/s^2);
        None for no slip. Gazebo's contact friction mu = 0.1 bounds it by mu g = 0.98.
    command_latency : int
        Plugin updates between the update at which a command is first seen and the one that
        applies it (0 as in the plugin; 1 models a command that misses an update).
    reset_odometry : bool
        ``/reset`` moves the odometry origin to the present pose (real robot) or is ignored
        (Gazebo: nothing subscribes to it).
    update_rate : float
        Wheel-controller and odometry rate (Hz).
    physics_step : float
        The physics clock's step (s): an update runs at the first physics step at least one
        update period after the previous update's nominal time, as the plugin does at
        Gazebo's 1000 Hz.
    """

    name: str
    clamp: bool
    command_timeout: float | None
    wheel_rule: WheelRule
    wheel_acceleration: float = 1.0
    traction_limit: float | None = None
    command_latency: int = 0
    reset_odometry: bool = False
    update_rate: float = 30.0
    physics_step: float = 0.001

    def __post_init__(self) -> None:
        if self.wheel_rule not in ("plugin", "simplified", "none"):
            raise InputError(
                f"unknown wheel_rule {self.wheel_rule!r}: use 'plugin', 'simplified' or 'none'"
            )
        for name in ("wheel_acceleration", "update_rate", "physics_step"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise InputError(f"profile option {name} must be a positive number, not {value!r}")
        if self.traction_limit is not None and not (
            math.isfinite(self.traction_limit) and self.traction_limit > 0
        ):
            raise InputError(
                f"traction_limit must be a positive number (m/s^2) or None, "
                f"not {self.traction_limit!r}"
            )
        if self.command_timeout is not None and not self.command_timeout > 0:
            raise InputError(
                f"command_timeout must be positive or None, not {self.command_timeout!r}"
            )
        if self.command_latency not in (0, 1, 2, 3):
            raise InputError(
                "command_latency counts plugin updates: use 0, 1, 2 or 3, "
                f"not {self.command_latency!r}"
            )


#: The built-in profiles, by name.
PROFILES: dict[str, Profile] = {
    "gazebo": Profile(
        name="gazebo",
        clamp=False,
        command_timeout=None,
        wheel_rule="plugin",
        wheel_acceleration=1.0,
        traction_limit=0.9,
        reset_odometry=False,
    ),
    "burger": Profile(
        name="burger",
        clamp=True,
        command_timeout=0.5,
        wheel_rule="none",
        traction_limit=None,
        reset_odometry=True,
    ),
}


def get_profile(profile: str | Profile = "gazebo", **overrides: object) -> Profile:
    """Look up a profile by name, optionally with some options changed.

    Parameters
    ----------
    profile : str or Profile
        ``"gazebo"``, ``"burger"``, or a :class:`Profile` to start from.
    **overrides
        :class:`Profile` fields to change, e.g. ``traction_limit=None``.

    Returns
    -------
    Profile
        The profile, with ``name`` left as it was.

    Raises
    ------
    InputError
        For an unknown profile name or option.

    Examples
    --------
    >>> get_profile("gazebo", traction_limit=None).wheel_rule
    'plugin'
    """
    if isinstance(profile, Profile):
        base = profile
    elif isinstance(profile, str) and profile in PROFILES:
        base = PROFILES[profile]
    else:
        raise InputError(f"unknown profile {profile!r}: choose one of {', '.join(PROFILES)}")
    known = {f.name for f in fields(Profile)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise InputError(
            f"unknown profile option(s) {', '.join(unknown)}: known are {', '.join(sorted(known))}"
        )
    return replace(base, **overrides) if overrides else base


@dataclass(frozen=True)
class Odometry:
    """One odometry message, as ``nav_msgs/Odometry`` carries it, in SI units.

    Parameters
    ----------
    stamp_ns : int
        Simulated time of the message (ns).
    x, y : float
        Position in the odometry frame (m).
    theta : float
        Yaw in [-pi, pi) (rad), what ``euler_from_quaternion`` returns for the message.
    v, omega : float
        Body twist (m/s, rad/s).
    """

    stamp_ns: int
    x: float
    y: float
    theta: float
    v: float
    omega: float

    @property
    def stamp(self) -> float:
        """Simulated time of the message (s)."""
        return self.stamp_ns / NS_PER_S


def finite_command(v: float, omega: float) -> tuple[float, float]:
    """Check a ``cmd_vel`` and return it as floats.

    Parameters
    ----------
    v, omega : float
        ``linear.x`` (m/s) and ``angular.z`` (rad/s).

    Returns
    -------
    v, omega : float
        The command.

    Raises
    ------
    InputError
        If either is NaN or infinite (the plugin would pass it on to the physics engine).
    """
    v, omega = float(v), float(omega)
    if not (math.isfinite(v) and math.isfinite(omega)):
        raise InputError(f"cmd_vel must be finite, got linear.x={v}, angular.z={omega}")
    return v, omega


def _toward(value: float, target: float, max_change: float) -> float:
    """Move ``value`` toward ``target`` by at most ``max_change``."""
    return value + min(max(target - value, -max_change), max_change)


@dataclass
class _History:
    t: list[float] = field(default_factory=list)
    x: list[float] = field(default_factory=list)
    y: list[float] = field(default_factory=list)
    theta: list[float] = field(default_factory=list)
    v: list[float] = field(default_factory=list)
    omega: list[float] = field(default_factory=list)


def _copy_state(value: object) -> object:
    """Copy a list or queue of a robot's state (and the lists inside); the rest as is."""
    if isinstance(value, list):
        return [list(v) if isinstance(v, list) else v for v in value]
    if isinstance(value, deque):
        return deque(list(v) if isinstance(v, list) else v for v in value)
    return value


class Burger:
    """A simulated TurtleBot3 Burger that takes ``cmd_vel`` and publishes odometry.

    Time is kept in integer nanoseconds, so that a 10 Hz loop lands exactly on 0.1 s steps.
    Between two wheel-controller updates each wheel's speed is constant (or ramps at the
    traction limit), and the pose is advanced with :func:`arc_step`: exactly for constant
    wheel speeds; while a wheel slips, each ramp segment is one arc at the segment's mean
    speeds (exact heading and path length, lateral error of order a omega dt^3, under 1e-6 m
    a step).

    Parameters
    ----------
    profile : str or Profile, optional
        ``"gazebo"`` (default) or ``"burger"``, or a :class:`Profile`.
    geometry : Geometry, optional
        Wheel radius, separation and limits; :data:`BURGER` by default.
    pose : tuple of float, optional
        Spawn pose (x, y, theta) in m and rad.
    record : bool, optional
        Keep the ground truth of every update for :meth:`history` (default True).
    **overrides
        Profile options to change (see :func:`get_profile`).

    Examples
    --------
    >>> robot = Burger("gazebo")
    >>> robot.command(0.2, 0.0)
    >>> messages = robot.advance_to(10 * NS_PER_S)
    >>> len(messages), round(robot.odometry.v, 3)
    (300, 0.2)
    """

    def __init__(
        self,
        profile: str | Profile = "gazebo",
        *,
        geometry: Geometry = BURGER,
        pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
        record: bool = True,
        **overrides: object,
    ) -> None:
        self.profile = get_profile(profile, **overrides)
        self.geometry = geometry
        self.time_ns = 0
        self._x, self._y, self._theta = (float(p) for p in pose)
        self._period_ns = round(NS_PER_S / self.profile.update_rate)
        self._physics_ns = round(NS_PER_S * self.profile.physics_step)
        self._last_update_ns = 0  # the plugin's nominal last update time
        self._next_update_ns = self._schedule(0)
        self._cmd = (0.0, 0.0)
        self._cmd_received_ns: int | None = None
        self._cmd_pipeline: list[tuple[float, float]] = [(0.0, 0.0)] * self.profile.command_latency
        self._joint = [0.0, 0.0]  # joint (set) rim speeds, left and right (m/s)
        self._accumulator = [0.0, 0.0]  # the plugin's wheel_speed_instr_
        self._ground = [0.0, 0.0]  # the wheels' speeds over the ground (m/s)
        self._odom_origin = (0.0, 0.0, 0.0)  # odometry frame in the world, moved by /reset
        self._origin_seen, self._origin_cs = self._odom_origin, (math.cos(0.0), math.sin(0.0))
        self._record = record
        self._history = _History()
        self.odometry = self._publish()

    # -- messages in ---------------------------------------------------------------
    def command(self, v: float, omega: float) -> None:
        """Receive a ``cmd_vel`` now; it takes effect at the next wheel update.

        Parameters
        ----------
        v : float
            ``linear.x`` (m/s).
        omega : float
            ``angular.z`` (rad/s).
        """
        self._cmd = finite_command(v, omega)
        self._cmd_received_ns = self.time_ns

    def reset(self) -> None:
        """Receive a ``/reset`` now: zero the odometry (real robot) or nothing (Gazebo)."""
        if self.profile.reset_odometry:
            self._odom_origin = (self._x, self._y, self._theta)

    # -- time ----------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated time (s)."""
        return self.time_ns / NS_PER_S

    @property
    def pose(self) -> tuple[float, float, float]:
        """True pose (x, y, theta) in the world frame; theta is not wrapped."""
        return self._x, self._y, self._theta

    @property
    def next_update_ns(self) -> int:
        """Simulated time of the next wheel update and odometry message (ns)."""
        return self._next_update_ns

    @property
    def ground_speeds(self) -> tuple[float, float]:
        """Present speeds of the left and right wheel over the ground (m/s)."""
        return self._ground[0], self._ground[1]

    @property
    def joint_speeds(self) -> tuple[float, float]:
        """Rim speeds the wheel joints are set to, left and right (m/s)."""
        return self._joint[0], self._joint[1]

    def _schedule(self, last_ns: int) -> int:
        # The plugin updates at the first physics step whose time since the last nominal
        # update exceeds the period (Gazebo compares doubles; in whole ns that is >= p + 1).
        step = self._physics_ns
        earliest = last_ns + self._period_ns + 1
        return -(-earliest // step) * step

    def advance_to(self, t_ns: int) -> list[Odometry]:
        """Run the robot up to simulated time ``t_ns``.

        Parameters
        ----------
        t_ns : int
            Target time (ns); updates stamped at or before it are run.

        Returns
        -------
        list of Odometry
            The odometry messages published on the way, oldest first.
        """
        t_ns = int(t_ns)
        out: list[Odometry] = []
        while self._next_update_ns <= t_ns:
            now = self._next_update_ns
            self._move(now - self.time_ns)
            self.time_ns = now
            # The plugin publishes odometry first, then reads the latest command.
            self.odometry = self._publish()
            out.append(self.odometry)
            self._update_wheels(now)
            self._last_update_ns += self._period_ns
            self._next_update_ns = self._schedule(self._last_update_ns)
        if t_ns > self.time_ns:
            self._move(t_ns - self.time_ns)
            self.time_ns = t_ns
        return out

    # -- internals -----------------------------------------------------------------
    # The hot path: each 30 Hz update runs _move, _publish and _update_wheels. They are
    # written out (no helper calls, no temporary tuples) but do exactly the arithmetic of
    # wheel_speeds, body_twist, _toward and arc_step, in the same order.
    def _targets(self, now_ns: int) -> tuple[float, float]:
        profile = self.profile
        v, omega = self._cmd
        if profile.command_latency:
            self._cmd_pipeline.append((v, omega))
            v, omega = self._cmd_pipeline.pop(0)
        if profile.command_timeout is not None and (
            self._cmd_received_ns is None
            or now_ns - self._cmd_received_ns > profile.command_timeout * NS_PER_S
        ):
            v, omega = 0.0, 0.0
        if profile.clamp:
            g = self.geometry
            v = min(max(v, -g.max_linear), g.max_linear)
            omega = min(max(omega, -g.max_angular), g.max_angular)
        half = 0.5 * self.geometry.wheel_separation * omega
        return v - half, v + half

    def _update_wheels(self, now_ns: int) -> None:
        profile = self.profile
        t0, t1 = self._targets(now_ns)
        m0, m1 = self._joint  # the joints reach their set speed within a physics step
        rule = profile.wheel_rule
        if rule == "none" or abs(t0 - m0) < 0.01 or abs(t1 - m1) < 0.01:
            self._joint = [t0, t1]
            return
        max_change = profile.wheel_acceleration * (now_ns - self._last_update_ns) / NS_PER_S
        d0 = min(max(t0 - m0, -max_change), max_change)
        d1 = min(max(t1 - m1, -max_change), max_change)
        if rule == "plugin":
            acc = self._accumulator
            acc[0] += d0
            acc[1] += d1
            self._joint = [acc[0], acc[1]]
        else:  # simplified
            self._joint = [m0 + d0, m1 + d1]

    def _move(self, dt_ns: int) -> None:
        if dt_ns <= 0:
            return
        dt = dt_ns / NS_PER_S
        sep = self.geometry.wheel_separation
        limit = self.profile.traction_limit
        sin, cos = math.sin, math.cos
        x, y, th = self._x, self._y, self._theta
        if limit is None:
            g0, g1 = self._joint
            self._ground = [g0, g1]
            v = 0.5 * (g0 + g1)
            omega = (g1 - g0) / sep
            half = 0.5 * omega * dt
            sinc = 1.0 - half * half / 6.0 if abs(half) < 1e-4 else sin(half) / half
            chord = v * dt * sinc
            heading = th + half
            self._x = x + chord * cos(heading)
            self._y = y + chord * sin(heading)
            self._theta = th + 2.0 * half
            return
        # Each wheel's ground speed ramps toward its joint speed at the traction limit, then
        # holds. Split the step where a wheel stops slipping; every piece is one arc.
        g0, g1 = self._ground
        j0, j1 = self._joint
        # min(x, dt) and min(max(d, -mc), mc) below are written as the builtins evaluate them
        t0 = abs(j0 - g0) / limit
        if dt < t0:
            t0 = dt
        t1 = abs(j1 - g1) / limit
        if dt < t1:
            t1 = dt
        if t1 < t0:
            t0, t1 = t1, t0
        elapsed = 0.0
        # the distinct ends in order, as sorted({t0, t1, dt}); a repeated end gives an
        # empty piece, which is skipped
        for end in (t0, t1, dt):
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
            half = 0.5 * omega * piece
            sinc = 1.0 - half * half / 6.0 if abs(half) < 1e-4 else sin(half) / half
            chord = v * piece * sinc
            heading = th + half
            x = x + chord * cos(heading)
            y = y + chord * sin(heading)
            th = th + 2.0 * half
            g0, g1, elapsed = n0, n1, end
        self._x, self._y, self._theta = x, y, th
        self._ground = [g0, g1]

    def _publish(self) -> Odometry:
        ox, oy, oth = self._odom_origin
        x, y, th = self._x, self._y, self._theta
        dx, dy = x - ox, y - oy
        if self._odom_origin is self._origin_seen:
            c, s = self._origin_cs
        else:  # /reset moved the odometry frame
            c, s = math.cos(oth), math.sin(oth)
            self._origin_seen, self._origin_cs = self._odom_origin, (c, s)
        g0, g1 = self._ground
        v = 0.5 * (g0 + g1)
        omega = (g1 - g0) / self.geometry.wheel_separation
        # wrap_angle, written out for finite angles (it raises for the others)
        a = th - oth
        if a - a == 0.0:
            r = _remainder(a, _TWO_PI)
            theta = r - _TWO_PI if r >= _PI else r
        else:
            theta = wrap_angle(a)
        stamp = self.time_ns
        odom = _new(Odometry)
        d = odom.__dict__  # a frozen dataclass, filled without its __init__'s overhead
        d["stamp_ns"] = stamp
        d["x"] = c * dx + s * dy
        d["y"] = -s * dx + c * dy
        d["theta"] = theta
        d["v"] = v
        d["omega"] = omega
        if self._record:
            h = self._history
            h.t.append(stamp / NS_PER_S)
            h.x.append(x)
            h.y.append(y)
            if th - th == 0.0:
                r = _remainder(th, _TWO_PI)
                h.theta.append(r - _TWO_PI if r >= _PI else r)
            else:
                h.theta.append(wrap_angle(th))
            h.v.append(v)
            h.omega.append(omega)
        return odom

    def snapshot(self) -> dict[str, object]:
        """Return the robot's whole state, for :meth:`restore` to go back to.

        The grader's simulator runs a little ahead of a graded script and comes back when
        the script publishes in between (:mod:`turtlesim2d.runtime.simulator`); coming back
        must give the very bits of never having gone ahead. The ground truth is kept by its
        length; lists and queues of the state are copied, the rest is immutable.

        Returns
        -------
        dict
            The state (opaque).

        Examples
        --------
        >>> robot = Burger("gazebo")
        >>> robot.command(0.2, 0.5)
        >>> state = robot.snapshot()
        >>> _ = robot.advance_to(2 * NS_PER_S)
        >>> robot.restore(state)
        >>> robot.time_ns, len(robot.history()["t"])
        (0, 1)
        """
        state = {k: _copy_state(v) for k, v in self.__dict__.items() if k != "_history"}
        state["_history_len"] = len(self._history.t)
        return state

    def restore(self, state: dict[str, object]) -> None:
        """Go back to a :meth:`snapshot` taken earlier in this run.

        Parameters
        ----------
        state : dict
            What :meth:`snapshot` returned (it can be restored more than once).
        """
        n = int(state["_history_len"])  # type: ignore[call-overload]
        for name in _History.__annotations__:
            del getattr(self._history, name)[n:]
        self.__dict__.update(
            {k: _copy_state(v) for k, v in state.items() if k != "_history_len"}
        )

    def history(self) -> dict[str, np.ndarray]:
        """Return the ground truth at every update since the start (world frame, full rate).

        Returns
        -------
        dict of numpy.ndarray
            Arrays ``t`` (s), ``x``, ``y`` (m), ``theta`` (rad, wrapped), ``v`` (m/s) and
            ``omega`` (rad/s) of equal length, starting with the spawn pose at t = 0.
        """
        h = self._history
        return {
            name: np.asarray(getattr(h, name), dtype=float) for name in _History.__annotations__
        }

"""The waypoint mission: the seed's turn-then-drive algorithm (4.5 vii) on the simulated Burger.

For each waypoint in order:

1. **turn**: the desired heading is the direction to the waypoint; the PD on heading
   (:class:`~turtlesim2d.controller.HeadingController`) turns the robot with v = 0 until the
   heading error is below ``align_tolerance``;
2. **drive**: a P controller on the remaining distance sets v (capped at ``max_speed``) while
   the same PD keeps steering toward the waypoint (its set point follows the direction to the
   waypoint every tick, keeping the previous error so the derivative stays meaningful);
3. when the robot is within ``stop_tolerance`` of the waypoint it commands v = 0 and moves on
   to the next waypoint (``setPoint`` resets the PD's memory, as the seed's class does).

After the last waypoint the robot is commanded to stop and the mission ends once odometry
shows it at rest. The loop runs at 10 Hz on simulated time, reading the latest 30 Hz odometry
each tick, like ``rospy.Rate(10)`` in the template; a hard limit of 240 s of simulated time
ends any run, so that no gains can hang it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from turtlesim2d.assignment import CONTROL_RATE, SQUARE, TIME_LIMIT
from turtlesim2d.controller import Controller, HeadingController
from turtlesim2d.errors import InputError
from turtlesim2d.model import BURGER, NS_PER_S, Burger, Profile, get_profile
from turtlesim2d.trajectory import Trajectory

__all__ = [
    "DEFAULT_GAINS",
    "CommandLog",
    "Gains",
    "MissionResult",
    "Navigator",
    "WaypointVisit",
    "run_mission",
    "validate_waypoints",
]

#: Speed below which the robot counts as stopped (m/s and rad/s).
STOPPED_SPEED = 1e-3


@dataclass(frozen=True)
class Gains:
    """Gains and thresholds of the turn-then-drive navigator.

    Parameters
    ----------
    kp : float
        Heading PD proportional gain (rad/s per rad).
    kd : float
        Heading PD derivative gain, per tick (rad/s per rad of error change).
    kv : float
        Distance P gain (m/s per m).
    max_speed : float
        Cap on the forward speed command (m/s).
    align_tolerance : float
        Heading error below which the turn phase ends (rad).
    stop_tolerance : float
        Distance below which a waypoint counts as reached and the robot stops (m).
    """

    kp: float = 2.0
    kd: float = 0.5
    kv: float = 1.0
    max_speed: float = 0.5
    align_tolerance: float = 0.02
    stop_tolerance: float = 0.03

    def __post_init__(self) -> None:
        for name in ("kp", "kd", "kv", "max_speed", "align_tolerance", "stop_tolerance"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InputError(f"{name} must be a number, not {value!r}")
            if not math.isfinite(value):
                raise InputError(f"{name} must be finite, not {value}")
        for name in ("max_speed", "align_tolerance", "stop_tolerance"):
            if getattr(self, name) <= 0:
                raise InputError(f"{name} must be positive, not {getattr(self, name)}")


#: The kit's default gains: well inside the Jury region (Kp + 2 Kd < 20), robust to the
#: Gazebo wheel rule and slip.
DEFAULT_GAINS = Gains()


def validate_waypoints(waypoints: object) -> tuple[tuple[float, float], ...]:
    """Check a waypoint list and return it as a tuple of (x, y) float pairs.

    Parameters
    ----------
    waypoints : sequence of (x, y)
        Waypoints in metres.

    Returns
    -------
    tuple of (float, float)
        The waypoints.

    Raises
    ------
    InputError
        For an empty list, an entry that is not a pair of finite numbers.
    """
    try:
        points = [tuple(p) for p in waypoints]  # type: ignore[union-attr]
    except TypeError:
        raise InputError(f"waypoints must be a list of (x, y) pairs, not {waypoints!r}") from None
    if not points:
        raise InputError("the waypoint list is empty: give at least one (x, y) pair")
    out = []
    for i, p in enumerate(points, 1):
        if len(p) != 2:
            raise InputError(f"waypoint {i} is {p!r}: each waypoint must be a pair (x, y)")
        try:
            x, y = float(p[0]), float(p[1])
        except (TypeError, ValueError):
            raise InputError(f"waypoint {i} is {p!r}: x and y must be numbers") from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise InputError(f"waypoint {i} is {p!r}: x and y must be finite")
        out.append((x, y))
    return tuple(out)


def _at_rest(robot: Burger) -> bool:
    odom = robot.odometry
    return abs(odom.v) < STOPPED_SPEED and abs(odom.omega) < STOPPED_SPEED


class Navigator:
    """The seed's turn-then-drive waypoint follower, one control tick at a time.

    Parameters
    ----------
    waypoints : sequence of (x, y)
        Waypoints in metres, visited in order.
    gains : Gains, optional
        Gains and thresholds.
    wrap_heading : bool, optional
        Wrap the heading error into [-pi, pi) (default). ``False`` reproduces the classic
        bug of seed 4.5 iv: past the +-pi jump of the odometry yaw the robot spins in place.
    heading_pd : callable, optional
        Makes the heading PD as ``heading_pd(kp, kd)`` instead of
        :class:`~turtlesim2d.controller.HeadingController` (or ``Controller`` when
        ``wrap_heading`` is false): any object with the seed's API (``setPoint``, ``update``,
        ``set_point``, ``previous_error``), e.g. a student's ``Controller`` (notebook 02).

    Attributes
    ----------
    index : int
        Index of the waypoint being approached (``len(waypoints)`` when done).
    phase : str
        ``"turn"``, ``"drive"`` or ``"done"``.
    heading_error : float
        The wrapped heading error of the last tick (rad).
    """

    def __init__(
        self,
        waypoints: Sequence[tuple[float, float]],
        gains: Gains = DEFAULT_GAINS,
        *,
        wrap_heading: bool = True,
        heading_pd: Callable[[float, float], Controller] | None = None,
    ) -> None:
        self.waypoints = validate_waypoints(waypoints)
        self.gains = gains
        if heading_pd is None:
            heading_pd = HeadingController if wrap_heading else Controller
        self.heading = heading_pd(gains.kp, gains.kd)
        self.distance = Controller(gains.kv, 0.0, set_point=0.0)
        self.index = 0
        self.phase = "turn"
        self.heading_error = 0.0
        self._first = True

    def step(self, x: float, y: float, theta: float) -> tuple[float, float]:
        """Compute one tick's command from the odometry pose.

        Parameters
        ----------
        x, y : float
            Position from odometry (m).
        theta : float
            Heading from odometry (rad).

        Returns
        -------
        v, omega : float
            The command (m/s, rad/s).
        """
        if self.phase == "done":
            return 0.0, 0.0
        g = self.gains
        tx, ty = self.waypoints[self.index]
        dx, dy = tx - x, ty - y
        dist = math.hypot(dx, dy)
        if self.phase == "drive" and dist < g.stop_tolerance:
            self.index += 1
            self.phase = "done" if self.index == len(self.waypoints) else "turn"
            self._first = True
            self.heading_error = 0.0
            return 0.0, 0.0
        desired = math.atan2(dy, dx)
        if self._first:
            self.heading.setPoint(desired)
            self._first = False
        else:
            self.heading.set_point = desired
        omega = self.heading.update(theta)
        self.heading_error = self.heading.previous_error
        if self.phase == "turn":
            if abs(self.heading_error) < g.align_tolerance:
                self.phase = "drive"
            else:
                return 0.0, omega
        # P on distance: the error is -dist for a set point of 0, so negate the output.
        v = min(-self.distance.update(dist), g.max_speed)
        return v, omega


@dataclass(frozen=True)
class CommandLog:
    """What the controller did at each 10 Hz tick.

    Parameters
    ----------
    t : numpy.ndarray
        Tick times (s).
    v, omega : numpy.ndarray
        Commands sent (m/s, rad/s).
    heading_error : numpy.ndarray
        Wrapped heading error seen by the PD (rad).
    waypoint : numpy.ndarray
        Index of the waypoint being approached.
    """

    t: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    heading_error: np.ndarray
    waypoint: np.ndarray


@dataclass(frozen=True)
class WaypointVisit:
    """When the navigator reached a waypoint.

    Parameters
    ----------
    target : tuple of float
        The waypoint (m).
    reached : bool
        Whether the navigator reached it within its stop tolerance.
    time : float or None
        Simulated time it was reached (s).
    distance : float
        True distance to the waypoint at that moment (m); the closest approach if missed.
    """

    target: tuple[float, float]
    reached: bool
    time: float | None
    distance: float


@dataclass(frozen=True)
class MissionResult:
    """The outcome of :func:`run_mission`.

    Parameters
    ----------
    trajectory : Trajectory
        Ground truth at the full odometry rate (t, x, y, theta, v, omega).
    commands : CommandLog
        The 10 Hz commands and heading errors.
    visits : tuple of WaypointVisit
        When each waypoint was reached, and how close.
    mission_time : float
        Simulated time at the end of the run (s).
    timed_out : bool
        Whether the time limit ended the run.
    stopped : bool
        Whether the robot was at rest at the end.
    gains : Gains
        The gains used.
    profile : Profile
        The robot profile used.
    """

    trajectory: Trajectory
    commands: CommandLog
    visits: tuple[WaypointVisit, ...]
    mission_time: float
    timed_out: bool
    stopped: bool
    gains: Gains
    profile: Profile

    @property
    def waypoints(self) -> tuple[tuple[float, float], ...]:
        """The waypoints, in order."""
        return tuple(v.target for v in self.visits)

    def grade(self, **kwargs: object):
        """Grade the ground-truth trajectory with the seed's rubric.

        Parameters
        ----------
        **kwargs
            Passed to :func:`turtlesim2d.grading.grade` (e.g. ``tolerance``).

        Returns
        -------
        turtlesim2d.grading.Grade
            The verdict.
        """
        from turtlesim2d.grading import grade

        kwargs.setdefault("waypoints", self.waypoints)
        kwargs.setdefault("mission_time", self.mission_time)
        kwargs.setdefault("timed_out", self.timed_out)
        kwargs.setdefault("exited", not self.timed_out)
        return grade(self.trajectory, **kwargs)


def run_mission(
    waypoints: Sequence[tuple[float, float]] = SQUARE,
    *,
    kp: float = DEFAULT_GAINS.kp,
    kd: float = DEFAULT_GAINS.kd,
    kv: float = DEFAULT_GAINS.kv,
    max_speed: float = DEFAULT_GAINS.max_speed,
    profile: str | Profile = "gazebo",
    dt: float = 1.0 / CONTROL_RATE,
    time_limit: float = TIME_LIMIT,
    robot: Burger | None = None,
    wrap_heading: bool = True,
    engine: Literal["auto", "compiled", "python"] = "auto",
    heading_pd: Callable[[float, float], Controller] | None = None,
    **profile_options: object,
) -> MissionResult:
    """Fly the waypoint mission on the simulated Burger.

    Parameters
    ----------
    waypoints : sequence of (x, y), optional
        Waypoints (m), visited in order; the assignment's square by default.
    kp, kd : float, optional
        Heading PD gains (per tick, as in the seed).
    kv : float, optional
        Distance P gain (m/s per m).
    max_speed : float, optional
        Cap on the forward speed command (m/s).
    profile : str or Profile, optional
        ``"gazebo"`` (default) or ``"burger"``, or a :class:`~turtlesim2d.model.Profile`.
    dt : float, optional
        Control period (s); 0.1 s is the template's ``rospy.Rate(10)``.
    time_limit : float, optional
        Simulated time after which the run is ended (s).
    robot : Burger, optional
        A robot to drive instead of a new one (its profile options then apply).
    wrap_heading : bool, optional
        Wrap the heading error (default); ``False`` shows the +-pi bug (see :class:`Navigator`).
    engine : {"auto", "compiled", "python"}, optional
        ``"python"`` runs :class:`Navigator` on a :class:`~turtlesim2d.model.Burger`, the
        reference; ``"compiled"`` runs :mod:`turtlesim2d.kernel`, their compiled transcription
        (the same numbers, about 50 times faster); ``"auto"`` (default) takes the compiled one
        unless a ``robot`` or a ``heading_pd`` is given (those run in Python).
    heading_pd : callable, optional
        Makes the heading PD as ``heading_pd(kp, kd)`` instead of the kit's (see
        :class:`Navigator`); :mod:`turtlesim2d.exercises` flies a student's controller with it.
    **profile_options
        Profile options to change (see :func:`~turtlesim2d.model.get_profile`).

    Returns
    -------
    MissionResult
        Trajectory, commands, waypoint visits, time, and whether it timed out or stopped.

    Raises
    ------
    InputError
        For non-finite gains, ``dt <= 0``, a bad waypoint list or profile.

    Examples
    --------
    >>> result = run_mission()
    >>> all(v.reached for v in result.visits), result.stopped, result.timed_out
    (True, True, False)
    """
    gains = Gains(kp=kp, kd=kd, kv=kv, max_speed=max_speed)
    targets = validate_waypoints(waypoints)
    if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
        raise InputError(f"dt must be a positive number of seconds, not {dt!r}")
    if not (isinstance(time_limit, int | float) and math.isfinite(time_limit) and time_limit > 0):
        raise InputError(f"time_limit must be a positive number of seconds, not {time_limit!r}")
    if engine not in ("auto", "compiled", "python"):
        raise InputError(f"engine must be 'auto', 'compiled' or 'python', not {engine!r}")
    if engine == "compiled" and robot is not None:
        raise InputError("engine='compiled' builds its own robot: leave robot out")
    if heading_pd is not None:
        if not callable(heading_pd):
            raise InputError(f"heading_pd must make a controller from (kp, kd), not {heading_pd!r}")
        if engine == "compiled":
            raise InputError("engine='compiled' runs the kit's own PD: leave heading_pd out")
        if not wrap_heading:
            raise InputError("give heading_pd or wrap_heading=False, not both")
    if robot is None and engine != "python" and heading_pd is None:
        compiled = _run_compiled(
            targets, gains, get_profile(profile, **profile_options), dt, time_limit, wrap_heading
        )
        if compiled is not None:
            return compiled
    if robot is None:
        robot = Burger(get_profile(profile, **profile_options))
    nav = Navigator(targets, gains, wrap_heading=wrap_heading, heading_pd=heading_pd)
    period_ns = round(dt * NS_PER_S)
    limit_ns = round(time_limit * NS_PER_S)

    log_t: list[float] = []
    log_v: list[float] = []
    log_w: list[float] = []
    log_e: list[float] = []
    log_i: list[int] = []
    reach_time: list[float | None] = [None] * len(targets)
    reach_dist: list[float] = [math.inf] * len(targets)
    stopped = False
    tick = 0
    while True:
        now_ns = tick * period_ns
        odom = robot.odometry
        if nav.phase == "done" and _at_rest(robot):
            stopped = True
            break
        if now_ns >= limit_ns:
            break
        index = nav.index
        v, omega = nav.step(odom.x, odom.y, odom.theta)
        if nav.index != index:
            x, y, _ = robot.pose
            reach_time[index] = now_ns / NS_PER_S
            reach_dist[index] = math.hypot(targets[index][0] - x, targets[index][1] - y)
        robot.command(v, omega)
        log_t.append(now_ns / NS_PER_S)
        log_v.append(v)
        log_w.append(omega)
        log_e.append(nav.heading_error)
        log_i.append(index)
        tick += 1
        robot.advance_to(tick * period_ns)

    history = robot.history()
    trajectory = Trajectory(**history)
    for i, visit_time in enumerate(reach_time):
        if visit_time is None:  # report the closest approach instead
            d = np.hypot(history["x"] - targets[i][0], history["y"] - targets[i][1])
            reach_dist[i] = float(d.min())
    commands = CommandLog(
        t=np.asarray(log_t),
        v=np.asarray(log_v),
        omega=np.asarray(log_w),
        heading_error=np.asarray(log_e),
        waypoint=np.asarray(log_i, dtype=int),
    )
    end_ns = tick * period_ns
    return MissionResult(
        trajectory=trajectory,
        commands=commands,
        visits=tuple(
            WaypointVisit(
                target=targets[i],
                reached=reach_time[i] is not None,
                time=reach_time[i],
                distance=reach_dist[i],
            )
            for i in range(len(targets))
        ),
        mission_time=end_ns / NS_PER_S,
        timed_out=not stopped and end_ns >= limit_ns,
        stopped=stopped or _at_rest(robot),
        gains=gains,
        profile=robot.profile,
    )


def _run_compiled(
    targets: tuple[tuple[float, float], ...],
    gains: Gains,
    profile: Profile,
    dt: float,
    time_limit: float,
    wrap_heading: bool,
) -> MissionResult | None:
    """Fly the mission with :func:`turtlesim2d.kernel.fly`; None if it stopped on bad input."""
    from turtlesim2d import kernel

    fcfg, icfg = kernel.configure(
        profile,
        BURGER,
        dt=float(dt),
        time_limit=float(time_limit),
        align_tolerance=gains.align_tolerance,
        stop_tolerance=gains.stop_tolerance,
        stopped_speed=STOPPED_SPEED,
        wrap_heading=wrap_heading,
    )
    size, n_ticks, _ = kernel.buffer_sizes(icfg)
    samples = np.empty((6, size))
    commands = np.empty((5, n_ticks))
    M = len(targets)
    visits = np.empty((2, M))
    wx = np.array([t[0] for t in targets], dtype=float)
    wy = np.array([t[1] for t in targets], dtype=float)
    status, ns, nt, end_ns, stopped, timed_out = kernel.fly(
        gains.kp,
        gains.kd,
        gains.kv,
        gains.max_speed,
        wx,
        wy,
        fcfg,
        icfg,
        kernel.schedule(fcfg, icfg),
        kernel.NO_NOISE,
        kernel.NO_DROPS,
        samples,
        True,
        commands,
        visits,
    )
    if status != kernel.OK:
        return None  # the Python path raises the error
    box = np.empty((4, -(-ns // kernel.BOX)))
    kernel.boxes(samples, ns, box)
    kernel.closest(samples, ns, box, wx, wy, visits)
    t, x, y, theta, v, omega = (samples[r, :ns].copy() for r in range(6))
    return MissionResult(
        trajectory=Trajectory(t=t, x=x, y=y, theta=theta, v=v, omega=omega),
        commands=CommandLog(
            t=commands[0, :nt].copy(),
            v=commands[1, :nt].copy(),
            omega=commands[2, :nt].copy(),
            heading_error=commands[3, :nt].copy(),
            waypoint=commands[4, :nt].astype(int),
        ),
        visits=tuple(
            WaypointVisit(
                target=targets[i],
                reached=not math.isnan(visits[0, i]),
                time=None if math.isnan(visits[0, i]) else float(visits[0, i]),
                distance=float(visits[1, i]),
            )
            for i in range(M)
        ),
        mission_time=end_ns / NS_PER_S,
        timed_out=bool(timed_out),
        stopped=bool(stopped),
        gains=gains,
        profile=profile,
    )

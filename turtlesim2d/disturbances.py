"""Why closed loop: the same square as a tuned open-loop script, under each fault.

The assignment forbids "finely tuned open-loop control" (seed 4.2). This module makes the
reason visible. :func:`tune_open_loop` builds the script a student might write instead of a
controller: timed straight drives and timed turns, tuned (by simulation, leg by leg) until it
passes the square in the nominal ``gazebo`` profile. :func:`compare_under_faults` then flies
that script and the closed-loop navigator under each fault of :data:`FAULT_CASES` and
reports how far each comes to each vertex; :func:`pass_map` scans wheel slip against
odometry noise with many seeds at once (:func:`~turtlesim2d.batch.run_batch`).

The expected lesson: the open-loop script ignores odometry, so noise and dropped messages do
not touch it, but the smallest slip or a slip episode puts it metres off, since nothing
corrects the error; the closed loop absorbs slip and latency and only fails when the
odometry noise is a sizeable fraction of the 0.1 m tolerance.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from turtlesim2d.angles import wrap_angle
from turtlesim2d.assignment import SQUARE, TIME_LIMIT, TOLERANCE
from turtlesim2d.errors import InputError
from turtlesim2d.faults import NOMINAL, Faults, FaultyBurger, SlipEpisode
from turtlesim2d.grading import Grade, grade
from turtlesim2d.mission import DEFAULT_GAINS, STOPPED_SPEED, Gains, run_mission
from turtlesim2d.model import NS_PER_S, Burger
from turtlesim2d.trajectory import Trajectory

__all__ = [
    "FAULT_CASES",
    "LoopOutcome",
    "OpenLoopScript",
    "compare_under_faults",
    "format_comparison",
    "pass_map",
    "run_open_loop",
    "tune_open_loop",
]

#: Control period of the scripts (s): the template's ``rospy.Rate(10)``.
TICK = 0.1
_TICK_NS = round(TICK * NS_PER_S)

#: The faults the comparison goes through, by name (all seeded with 0).
FAULT_CASES: dict[str, Faults] = {
    "nominal": NOMINAL,
    "odometry noise 1 cm": Faults(odom_noise=(0.01, 0.01, 0.005)),
    "odometry noise 5 cm": Faults(odom_noise=(0.05, 0.05, 0.02)),
    "dropped odometry 50 %": Faults(drop_probability=0.5),
    "right wheel slips 2 %": Faults(wheel_scale=(1.0, 0.98)),
    "both wheels slip 5 %": Faults(wheel_scale=0.95),
    "slip episode (left wheel 50 %, 2 s)": Faults(slip=SlipEpisode(14.0, 2.0, (0.5, 1.0))),
    "command latency 0.2 s": Faults(command_latency=0.2),
    "odometry latency 0.2 s": Faults(odometry_latency=0.2),
}


@dataclass(frozen=True)
class OpenLoopScript:
    """A timed command sequence at 10 Hz: no feedback at all.

    Parameters
    ----------
    steps : tuple of (int, float, float)
        ``(ticks, v, omega)``: send ``(v, omega)`` for that many 0.1 s ticks, in order. After
        the last step the script sends zero and waits until the robot is at rest.
    """

    steps: tuple[tuple[int, float, float], ...]

    def __post_init__(self) -> None:
        for i, step in enumerate(self.steps):
            if len(step) != 3 or int(step[0]) != step[0] or step[0] < 0:
                raise InputError(f"step {i} is {step!r}: give (ticks >= 0, v, omega)")
            if not (math.isfinite(step[1]) and math.isfinite(step[2])):
                raise InputError(f"step {i} is {step!r}: v and omega must be finite")

    @property
    def ticks(self) -> int:
        """Ticks of commands before the final stop."""
        return int(sum(s[0] for s in self.steps))

    def commands(self) -> list[tuple[float, float]]:
        """Return the command of every tick, in order."""
        out: list[tuple[float, float]] = []
        for n, v, w in self.steps:
            out.extend([(float(v), float(w))] * int(n))
        return out

    def describe(self) -> str:
        """Return the script as the lines a student would write."""
        lines = []
        for n, v, w in self.steps:
            what = "wait" if v == 0 and w == 0 else ("drive" if w == 0 else "turn")
            lines.append(f"{what:5s} {n * TICK:6.1f} s at v={v:g} m/s, omega={w:.6g} rad/s")
        return "\n".join(lines)


def _drive(robot: Burger, commands: Iterable[tuple[float, float]], tick: int = 0) -> int:
    """Send one command a tick from tick ``tick``; return the tick after the last one."""
    for v, w in commands:
        robot.command(v, w)
        tick += 1
        robot.advance_to(tick * _TICK_NS)
    return tick


def _settle(robot: Burger, tick: int, limit_ticks: int) -> int:
    """Send zero until the odometry shows the robot at rest (or the limit)."""
    while tick < limit_ticks:
        odom = robot.odometry
        if abs(odom.v) < STOPPED_SPEED and abs(odom.omega) < STOPPED_SPEED:
            break
        robot.command(0.0, 0.0)
        tick += 1
        robot.advance_to(tick * _TICK_NS)
    return tick


def tune_open_loop(
    waypoints: Sequence[tuple[float, float]] = SQUARE,
    *,
    profile: str = "gazebo",
    speed: float = 0.3,
    turn_rate: float = 0.6,
    wait: int = 10,
    **profile_options: object,
) -> OpenLoopScript:
    """Tune a timed drive-and-turn script on the nominal robot, leg by leg.

    For each leg the drive time (whole ticks) is the one that brings the robot to rest
    closest to the waypoint, and the turn rate (for a fixed number of ticks) is found by
    bisection so that the robot, once at rest, points at the next waypoint. Each choice is
    simulated on the real model (the plugin's ramp, the stale accumulator and the slip of
    the ``gazebo`` profile), so the script passes there, and only there.

    Parameters
    ----------
    waypoints : sequence of (x, y), optional
        The square by default.
    profile : str, optional
        The robot the script is tuned on (``"gazebo"``).
    speed : float, optional
        Forward speed of the drives (m/s).
    turn_rate : float, optional
        Nominal turn rate (rad/s); the tuned rates are close to it.
    wait : int, optional
        Ticks of zero command after each drive and turn (the robot settles).
    **profile_options
        Profile options of the robot tuned on.

    Returns
    -------
    OpenLoopScript
        The script.
    """
    targets = [tuple(map(float, p)) for p in waypoints]
    robot = Burger(profile, record=False, **profile_options)
    steps: list[tuple[int, float, float]] = []
    tick = 0
    heading_goal = math.atan2(targets[0][1], targets[0][0])
    # a first turn if the first waypoint is not straight ahead
    for k, target in enumerate(targets):
        # turn toward the target
        x, y, th = robot.pose
        goal = math.atan2(target[1] - y, target[0] - x) if k else heading_goal
        turn = wrap_angle(goal - th)
        if abs(turn) > 1e-3:
            robot, tick, step = _tune_turn(robot, tick, goal, turn, turn_rate, wait)
            steps.extend(step)
        # drive to it
        x, y, _ = robot.pose
        distance = math.hypot(target[0] - x, target[1] - y)
        robot, tick, step = _tune_drive(robot, tick, target, distance, speed, wait)
        steps.extend(step)
    return OpenLoopScript(steps=tuple(steps))


def _tune_drive(robot, tick, target, distance, speed, wait):
    guess = round(distance / speed / TICK)
    best = None
    for n in range(max(1, guess - 12), guess + 13):
        trial = copy.deepcopy(robot)
        t = _drive(trial, [(speed, 0.0)] * n + [(0.0, 0.0)] * wait, tick)
        t = _settle(trial, t, t + 100)
        x, y, _ = trial.pose
        err = math.hypot(target[0] - x, target[1] - y)
        if best is None or err < best[0]:
            best = (err, n, trial, t)
    _, n, trial, t = best
    return trial, t, [(n, speed, 0.0), (wait, 0.0, 0.0)]


def _tune_turn(robot, tick, goal, turn, turn_rate, wait):
    n = max(1, round(abs(turn) / turn_rate / TICK))
    sign = 1.0 if turn > 0 else -1.0
    nominal = abs(turn) / (n * TICK)

    def run(rate):
        trial = copy.deepcopy(robot)
        t = _drive(trial, [(0.0, sign * rate)] * n + [(0.0, 0.0)] * wait, tick)
        t = _settle(trial, t, t + 100)
        return trial, t, wrap_angle(goal - trial.pose[2]) * sign

    lo, hi = 0.5 * nominal, 2.0 * nominal
    for _ in range(40):  # the turn grows with the rate: bisect on the leftover angle
        mid = 0.5 * (lo + hi)
        _, _, left = run(mid)
        if left > 0:
            lo = mid
        else:
            hi = mid
    rate = 0.5 * (lo + hi)
    trial, t, _ = run(rate)
    return trial, t, [(n, 0.0, sign * rate), (wait, 0.0, 0.0)]


@dataclass(frozen=True)
class LoopOutcome:
    """One run of the closed loop or the open-loop script, as the grader sees it.

    Attributes
    ----------
    loop : str
        ``"closed"`` or ``"open"``.
    case : str
        The fault's name.
    faults : Faults
        The faults.
    grade : Grade
        The grader's verdict on the ground truth.
    trajectory : Trajectory
        The ground truth at 30 Hz.
    final_pose : tuple of float
        Where the robot came to rest (x, y, theta).
    mission_time : float
        When the run ended (s).
    """

    loop: str
    case: str
    faults: Faults
    grade: Grade
    trajectory: Trajectory = field(repr=False)
    final_pose: tuple[float, float, float]
    mission_time: float

    @property
    def distances(self) -> list[float]:
        """The grader's closest approach to each vertex (m)."""
        return [v.min_distance for v in self.grade.vertices]

    @property
    def passed(self) -> bool:
        """True if every vertex counted and the run ended on time."""
        return self.grade.vertices_reached == len(self.grade.vertices) and self.grade.on_time

    def to_dict(self) -> dict[str, Any]:
        """Return the outcome as plain types (inf as None)."""
        return {
            "loop": self.loop,
            "case": self.case,
            "faults": self.faults.to_dict(),
            "distances": [d if math.isfinite(d) else None for d in self.distances],
            "vertices_reached": self.grade.vertices_reached,
            "score": self.grade.score,
            "passed": self.passed,
            "final_pose": list(self.final_pose),
            "final_distance_to_start": math.hypot(self.final_pose[0], self.final_pose[1]),
            "mission_time": self.mission_time,
        }


def run_open_loop(
    script: OpenLoopScript,
    *,
    faults: Faults = NOMINAL,
    profile: str = "gazebo",
    case: str = "",
    time_limit: float = TIME_LIMIT,
    waypoints: Sequence[tuple[float, float]] = SQUARE,
    **profile_options: object,
) -> LoopOutcome:
    """Play an open-loop script on a (possibly faulty) robot and grade the ground truth.

    Parameters
    ----------
    script : OpenLoopScript
        The commands.
    faults : Faults, optional
        The faults (none by default).
    profile : str, optional
        The robot profile.
    case : str, optional
        A name for the run.
    time_limit : float, optional
        The grader's limit (s).
    waypoints : sequence of (x, y), optional
        The square by default.
    **profile_options
        Profile options.

    Returns
    -------
    LoopOutcome
        The verdict and the trajectory.
    """
    robot = FaultyBurger(profile, faults=faults, **profile_options)
    limit_ticks = round(time_limit / TICK)
    commands = script.commands()[:limit_ticks]
    tick = _drive(robot, commands)
    tick = _settle(robot, tick, limit_ticks)
    traj = Trajectory(**robot.history())
    mission_time = tick * TICK
    timed_out = mission_time >= time_limit
    verdict = grade(
        traj,
        waypoints=waypoints,
        mission_time=mission_time,
        timed_out=timed_out,
        exited=not timed_out,
    )
    x, y, th = robot.pose
    return LoopOutcome("open", case, faults, verdict, traj, (x, y, wrap_angle(th)), mission_time)


def _closed(case: str, faults: Faults, gains: Gains, profile: str) -> LoopOutcome:
    result = run_mission(
        kp=gains.kp,
        kd=gains.kd,
        kv=gains.kv,
        max_speed=gains.max_speed,
        robot=FaultyBurger(profile, faults=faults),
    )
    traj = result.trajectory
    final = (float(traj.x[-1]), float(traj.y[-1]), float(traj.theta[-1]))
    return LoopOutcome("closed", case, faults, result.grade(), traj, final, result.mission_time)


def compare_under_faults(
    cases: Mapping[str, Faults] | None = None,
    *,
    gains: Gains = DEFAULT_GAINS,
    script: OpenLoopScript | None = None,
    profile: str = "gazebo",
) -> list[LoopOutcome]:
    """Fly the closed loop and the tuned open-loop script under each fault.

    Parameters
    ----------
    cases : mapping of str to Faults, optional
        The faults by name (default :data:`FAULT_CASES`).
    gains : Gains, optional
        The closed loop's gains.
    script : OpenLoopScript, optional
        The open-loop script (default: :func:`tune_open_loop` on the nominal robot).
    profile : str, optional
        The robot profile.

    Returns
    -------
    list of LoopOutcome
        Closed then open, case by case.
    """
    cases = FAULT_CASES if cases is None else cases
    script = tune_open_loop(profile=profile) if script is None else script
    out: list[LoopOutcome] = []
    for name, faults in cases.items():
        out.append(_closed(name, faults, gains, profile))
        out.append(run_open_loop(script, faults=faults, profile=profile, case=name))
    return out


def format_comparison(outcomes: Sequence[LoopOutcome]) -> str:
    """Return a fixed-width table: per case and loop, the distance to each vertex.

    Parameters
    ----------
    outcomes : sequence of LoopOutcome
        From :func:`compare_under_faults`.

    Returns
    -------
    str
        The table, distances in m (``*`` marks a vertex missed by the 0.1 m tolerance).
    """
    head = (
        f"{'case':<36}{'loop':<8}{'[4,0]':>8}{'[4,4]':>8}{'[0,4]':>8}{'[0,0]':>8}"
        f"{'rest at':>16}{'score':>7}"
    )
    lines = [head, "-" * len(head)]
    for o in outcomes:
        cells = []
        for v in o.grade.vertices:
            d = v.min_distance
            text = "-" if not math.isfinite(d) else f"{d:.3f}"
            cells.append(f"{text + ('' if v.reached else '*'):>8}")
        x, y, _ = o.final_pose
        lines.append(
            f"{o.case:<36}{o.loop:<8}{''.join(cells)}{f'({x:.2f}, {y:.2f})':>16}"
            f"{o.grade.score:>7.1f}"
        )
    lines.append(f"distances: the grader's closest approach (m); * = not within {TOLERANCE:g} m")
    return "\n".join(lines)


def pass_map(
    slip: Sequence[float] = (1.0, 0.995, 0.99, 0.98, 0.95, 0.9),
    noise: Sequence[float] = (0.0, 0.01, 0.02, 0.03, 0.05, 0.08),
    *,
    seeds: int = 10,
    gains: Gains = DEFAULT_GAINS,
    script: OpenLoopScript | None = None,
    profile: str = "gazebo",
    theta_noise_ratio: float = 0.5,
) -> dict[str, Any]:
    """Closed-loop pass rates over (right-wheel slip, odometry noise), and the open loop's.

    The closed loop runs ``seeds`` noise draws per cell, all cells in one :func:`run_batch`;
    the open loop depends on the slip only (it never reads odometry), one run per slip value.

    Parameters
    ----------
    slip : sequence of float
        Right-wheel ground-speed scale factors (1 = no slip).
    noise : sequence of float
        Odometry position noise std (m); theta noise is ``theta_noise_ratio`` times it (rad).
    seeds : int, optional
        Noise draws per cell.
    gains : Gains, optional
        The closed loop's gains.
    script : OpenLoopScript, optional
        The open-loop script (default: tuned on the nominal robot).
    profile : str, optional
        The robot profile.
    theta_noise_ratio : float, optional
        Heading noise (rad) per metre of position noise.

    Returns
    -------
    dict
        ``slip``, ``noise``, ``closed_pass_rate`` (len(slip) x len(noise)),
        ``closed_worst_error`` (median over seeds of the worst vertex, m), ``open_passed``
        and ``open_worst_error`` (per slip value).
    """
    from turtlesim2d.batch import run_batch

    if seeds < 1:
        raise InputError(f"seeds must be >= 1, not {seeds}")
    script = tune_open_loop(profile=profile) if script is None else script
    cells = [
        Faults(odom_noise=(sd, sd, theta_noise_ratio * sd), wheel_scale=(1.0, float(s)), seed=k)
        for s in slip
        for sd in noise
        for k in range(seeds)
    ]
    b = run_batch(
        gains.kp,
        gains.kd,
        kv=gains.kv,
        max_speed=gains.max_speed,
        profile=profile,
        faults=cells,
    )
    shape = (len(slip), len(noise), seeds)
    rate = b.passed.reshape(shape).mean(axis=2)
    worst = np.median(b.worst_error.reshape(shape), axis=2)
    open_runs = [
        run_open_loop(script, faults=Faults(wheel_scale=(1.0, float(s))), profile=profile)
        for s in slip
    ]
    return {
        "slip": list(map(float, slip)),
        "noise": list(map(float, noise)),
        "seeds": seeds,
        "closed_pass_rate": rate.tolist(),
        "closed_worst_error": worst.tolist(),
        "open_passed": [o.passed for o in open_runs],
        "open_worst_error": [max(o.distances) for o in open_runs],
    }

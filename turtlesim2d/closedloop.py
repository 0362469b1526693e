"""Is a graded script closed loop? Perturb its odometry and see whether its commands react.

The assignment (seed 4.2) requires "a PD controller for the robot orientation, and at least
a simple proportional controller for the robot distance", and forbids "finely tuned
open-loop control", found today by a teaching assistant reading every script. This module
decides it automatically, the way one would test a controller on a bench: run the script
again with its odometry made to lie, and compare what it commands.

From two seconds after the robot first drives (on the first leg, for a square), the
odometry the script reads is shifted (the robot itself is not moved):

1. **heading**: its yaw reads :data:`HEADING_OFFSET` rad off. A heading controller steers
   against it at once; a script that ignores its heading commands the same as before.
2. **distance**: its position reads :data:`DISTANCE_OFFSET` m further along the way it is
   driving. A distance controller stops that much earlier; a timed leg stops at the same
   place.

The verdict: ``closed loop`` (both react), ``distance open loop`` (the heading reacts, the
leg lengths do not: the assignment's "at least a P controller on distance" is missing),
``heading open loop`` (the other way round), ``open loop`` (neither: timed drives and
turns), or ``not checked`` (it never drove, or a run failed). Each run is a full grade in
the script's box (:func:`turtlesim2d.runtime.grade_script`, with
:class:`~turtlesim2d.faults.Faults` ``odom_bias``), about half a second each.

Examples
--------
>>> from turtlesim2d.closedloop import check_closed_loop
>>> check = check_closed_loop("closed_loop.py")     # doctest: +SKIP
>>> check.verdict, check.why                       # doctest: +SKIP
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from turtlesim2d.faults import Faults

__all__ = [
    "DISTANCE_OFFSET",
    "HEADING_OFFSET",
    "ClosedLoopCheck",
    "check_closed_loop",
]

#: Heading error injected into the odometry (rad, about 17 degrees).
HEADING_OFFSET = 0.3
#: Position error injected along the direction of travel (m).
DISTANCE_OFFSET = 0.4
#: Seconds after the robot first drives at which the odometry starts to lie.
INJECT_AFTER = 2.0
#: Seconds after that in which a heading controller must react.
WINDOW = 3.0
#: Change of the angular command that counts as a reaction (rad/s).
HEADING_REACTS = 0.05
#: Part of the expected change of the stop time (offset / speed) that counts as a reaction.
DISTANCE_REACTS = 0.3
#: Speed below which the robot counts as stopped (m/s).
MOVING = 0.01


@dataclass(frozen=True)
class ClosedLoopCheck:
    """The closed-loop check of one script.

    Attributes
    ----------
    verdict : str
        ``"closed loop"``, ``"distance open loop"``, ``"heading open loop"``,
        ``"open loop"`` or ``"not checked"``.
    why : str
        What was done and what it showed, in a sentence or two.
    inject_at : float or None
        When the odometry started to lie (s).
    heading_response : float or None
        Largest change of the angular command within :data:`WINDOW` s (rad/s).
    distance_response : float or None
        How much sooner (or later) the script stopped the robot after the position lied (s).
    heading_reacts, distance_reacts : bool or None
        Whether each response counts as a reaction.
    """

    verdict: str
    why: str
    inject_at: float | None = None
    heading_response: float | None = None
    distance_response: float | None = None
    heading_reacts: bool | None = None
    distance_reacts: bool | None = None

    @property
    def open_loop(self) -> bool:
        """True for ``open loop``, ``distance open loop`` and ``heading open loop``."""
        return "open loop" in self.verdict

    def to_dict(self) -> dict[str, Any]:
        """Return the check as JSON-ready types."""
        return asdict(self)


def _first_motion(log: np.ndarray) -> float | None:
    moving = np.flatnonzero(np.abs(log[:, 1]) > MOVING) if len(log) else np.array([])
    return float(log[moving[0], 0]) if moving.size else None


def _command_at(log: np.ndarray, t: np.ndarray, column: int) -> np.ndarray:
    """Return the command in force at times ``t`` (the last one sent at or before each)."""
    k = np.searchsorted(log[:, 0], t, side="right") - 1
    out = np.where(k >= 0, log[np.clip(k, 0, None), column], 0.0)
    return out


def _heading_response(nominal: np.ndarray, lied: np.ndarray, t0: float) -> float:
    times = np.unique(np.concatenate([nominal[:, 0], lied[:, 0]]))
    times = times[(times >= t0) & (times <= t0 + WINDOW)]
    if not times.size:
        return 0.0
    return float(np.max(np.abs(_command_at(lied, times, 2) - _command_at(nominal, times, 2))))


def _stop_time(log: np.ndarray, t0: float) -> float | None:
    """When the script first commands the robot to stop after ``t0`` (speed back to zero)."""
    after = np.flatnonzero((log[:, 0] > t0) & (np.abs(log[:, 1]) <= MOVING)) if len(log) else []
    return float(log[after[0], 0]) if len(after) else None


def _stop_sentence(a: float | None, b: float | None, speed: float, expected: float) -> str:
    if a is None or b is None:
        return "it never stopped after that, so the leg's end cannot be compared"
    ideal = f"(a distance controller at {speed:g} m/s stops about {expected:.1f} s sooner)"
    if a == b:
        return f"it stopped at the same tick as before {ideal}"
    return f"it stopped {abs(a - b):.1f} s {'sooner' if b < a else 'later'} than before {ideal}"


def check_closed_loop(
    path: str | Path,
    *,
    nominal: Any = None,
    **grade_options: Any,
) -> ClosedLoopCheck:
    """Run ``path`` twice more with lying odometry and decide whether it is closed loop.

    Parameters
    ----------
    path : str or pathlib.Path
        The student's script.
    nominal : turtlesim2d.runtime.ScriptResult, optional
        Its nominal run, if it has been graded already (else it is graded here).
    **grade_options
        Passed to :func:`turtlesim2d.runtime.grade_script` for each run (``profile``,
        ``args``, ``limits``, ``submission``...); not ``ros`` or ``faults``. ``outdir``
        goes to the nominal run only (the lied runs would write over its files).

    Returns
    -------
    ClosedLoopCheck
        The verdict and what it rests on.
    """
    from turtlesim2d.runtime import grade_script

    for bad in ("ros", "faults"):
        grade_options.pop(bad, None)
    if nominal is None:
        nominal = grade_script(path, **grade_options)
    t_move = _first_motion(nominal.command_log)
    if t_move is None:
        return ClosedLoopCheck("not checked", "it never drove, so there is nothing to perturb")
    grade_options.pop("outdir", None)
    t0 = round(t_move + INJECT_AFTER, 3)
    if t0 >= nominal.mission_time:
        return ClosedLoopCheck("not checked", f"it stopped before t = {t0:g} s, when the "
                               "odometry would have started to lie", inject_at=t0)
    k = min(int(np.searchsorted(nominal.truth.t, t0)), len(nominal.truth) - 1)
    theta = float(nominal.truth.theta[k])
    ahead = (DISTANCE_OFFSET * math.cos(theta), DISTANCE_OFFSET * math.sin(theta), 0.0)
    turned = grade_script(path, faults=Faults(odom_bias=(0.0, 0.0, HEADING_OFFSET),
                                              bias_start=t0), **grade_options)
    pushed = grade_script(path, faults=Faults(odom_bias=ahead, bias_start=t0), **grade_options)
    heading = _heading_response(nominal.command_log, turned.command_log, t0)
    a, b = _stop_time(nominal.command_log, t0), _stop_time(pushed.command_log, t0)
    distance = None if a is None or b is None else abs(a - b)
    # A distance controller thinks the leg DISTANCE_OFFSET shorter: it stops that much
    # sooner at its speed; a timed leg stops at the same tick.
    speed = abs(float(_command_at(nominal.command_log, np.array([t0]), 1)[0])) or 0.2
    expected = DISTANCE_OFFSET / speed
    h = heading > HEADING_REACTS
    d = distance is not None and distance > DISTANCE_REACTS * expected
    verdict = {(True, True): "closed loop", (True, False): "distance open loop",
               (False, True): "heading open loop", (False, False): "open loop"}[(h, d)]
    same = np.array_equal(nominal.command_log, turned.command_log) and np.array_equal(
        nominal.command_log, pushed.command_log)
    why = (
        f"from t = {t0:g} s its odometry was made to read {HEADING_OFFSET:g} rad off in "
        f"heading: its angular command changed by up to {heading:.2f} rad/s within "
        f"{WINDOW:g} s; then {DISTANCE_OFFSET:g} m ahead along its way: "
        + _stop_sentence(a, b, speed, expected)
        + ("; its commands did not change at all: they do not depend on its odometry"
           if same else "")
    )
    return ClosedLoopCheck(verdict, why, inject_at=t0, heading_response=heading,
                           distance_response=distance, heading_reacts=h, distance_reacts=d)

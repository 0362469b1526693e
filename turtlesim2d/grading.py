"""The autograder: the seed's rubric (sections 4.8 and 4.9) applied to a trajectory.

Rules, as this module applies them
----------------------------------
* **Reached**: a vertex is reached at the first sample closer than the tolerance
  (0.1 m; the seed's "error < 0.1 m").
* **In order**: vertex *i* is searched only in the samples *after* the sample where the last
  *counted* vertex was reached. A missed vertex costs its own points and nothing else: the
  next vertex is searched from the same place. (So a path that visits [4,4] before [4,0]
  gets [4,0] but not [4,4], unless it comes back to [4,4] later.)
* **The start is not a visit**: samples count for no vertex until the robot has once been
  at least the tolerance away from its first sample. A robot that never leaves the origin
  reaches nothing, [0,0] included.
* **Time**: ``mission_time`` defaults to the trajectory's duration (last minus first time
  stamp). Over the time limit (240 s) the script counts as timed out: the autograder
  terminates it there, so samples later than the limit are not searched, and the 10 points
  for "on time and exits gracefully" are lost (this is the seed's 10 % timeout penalty;
  it is not taken a second time). Without a time column and without ``mission_time`` the
  time cannot be checked: ``timed_out`` is False and a warning says so.
* **Points**: 12.5 a vertex (50 in all) plus 10 for finishing on time *and* exiting by
  itself, 60 autograded points; the report's 40 % is graded by hand.
* **Sparse logs**: the seed's template logs one sample per 100 odometry messages (~3.3 s),
  far more than 0.1 m apart at any useful speed, so a vertex can be passed between two
  samples. When samples are further apart than the tolerance, the grade carries a warning,
  and each vertex also reports its distance to the polyline through the samples (same
  search window). The verdict itself is always taken on the samples, as the autograder
  does.

Times (``time``, ``closest_time``) are seconds since the trajectory's first sample.
"""

from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from turtlesim2d.assignment import (
    POINTS_ON_TIME,
    POINTS_PER_VERTEX,
    SQUARE,
    TIME_LIMIT,
    TOLERANCE,
)
from turtlesim2d.errors import InputError
from turtlesim2d.trajectory import Trajectory, _waypoint_array, as_trajectory

__all__ = ["Grade", "VertexResult", "grade"]

#: The in-order rule in one line, printed under the table.
IN_ORDER_NOTE = (
    "in order: each vertex is searched only after the sample where the last counted vertex "
    "was reached (a miss costs only its own points); the start is no visit until the robot "
    "has left it by the tolerance"
)


@dataclass(frozen=True)
class VertexResult:
    """How one vertex fared.

    Attributes
    ----------
    target : tuple of float
        The vertex ``(x, y)`` (m).
    reached : bool
        True if a sample in the vertex's search window was closer than the tolerance.
    min_distance : float
        Closest approach of a sample in the search window (m); ``inf`` when the window is
        empty (the robot never left its start, or the trajectory ended at the previous
        vertex). :meth:`Grade.to_dict` writes ``inf`` as null.
    time : float or None
        When the vertex was reached (s since the first sample); None if not reached or
        the trajectory has no time.
    closest_time : float or None
        When the closest approach happened (s since the first sample); None without time
        or with an empty window.
    polyline_distance : float
        Distance from the vertex to the segments between consecutive samples of the
        window (m); ``inf`` for an empty window. Differs from ``min_distance`` by about
        half the sample spacing or less; matters for sparse logs.
    index : int or None
        The sample (0-based) where the vertex was reached; None if not reached.
    closest_index : int or None
        The sample of the closest approach; None for an empty window.
    window_start : int
        First sample (0-based) of the search window.
    points : float
        Points earned for this vertex.
    """

    target: tuple[float, float]
    reached: bool
    min_distance: float
    time: float | None
    closest_time: float | None
    polyline_distance: float
    index: int | None
    closest_index: int | None = None
    window_start: int = 0
    points: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-ready dict (non-finite distances become None)."""
        return {
            "target": [float(self.target[0]), float(self.target[1])],
            "reached": bool(self.reached),
            "min_distance": _finite_or_none(self.min_distance),
            "time": self.time,
            "closest_time": self.closest_time,
            "polyline_distance": _finite_or_none(self.polyline_distance),
            "index": self.index,
            "closest_index": self.closest_index,
            "window_start": self.window_start,
            "points": self.points,
        }


@dataclass(frozen=True)
class Grade:
    """The autograder's verdict on one trajectory.

    Attributes
    ----------
    vertices : tuple of VertexResult
        One result per waypoint, in the required order.
    vertices_reached : int
        How many vertices counted.
    score : float
        Autograded points (out of :attr:`max_score`, 60 for the square).
    timed_out : bool
        True if the mission exceeded the time limit (or the caller said so).
    exited : bool
        True if the script ended by itself (as the caller reports it).
    mission_time : float or None
        Mission length (s); None when unknown.
    warnings : tuple of str
        Things the reader must know: sparse samples, unchecked time, a robot that never
        moved, vertices missed by samples but passed by the polyline.
    max_sample_gap : float
        Largest distance between consecutive samples (m); 0 for a single sample.
    time_limit : float
        The time limit applied (s).
    tolerance : float
        The tolerance applied (m).
    max_score : float
        Points available: 12.5 a vertex plus 10 for on time and exit.
    n_samples : int
        Samples in the trajectory.
    start_index : int or None
        First sample at least the tolerance away from the start (where the search begins);
        None if the robot never left its start.
    time_checked : bool
        False when neither a time column nor ``mission_time`` was available.
    """

    vertices: tuple[VertexResult, ...]
    vertices_reached: int
    score: float
    timed_out: bool
    exited: bool
    mission_time: float | None
    warnings: tuple[str, ...]
    max_sample_gap: float = 0.0
    time_limit: float = TIME_LIMIT
    tolerance: float = TOLERANCE
    max_score: float = len(SQUARE) * POINTS_PER_VERTEX + POINTS_ON_TIME
    n_samples: int = 0
    start_index: int | None = None
    time_checked: bool = True

    @property
    def on_time(self) -> bool:
        """True if the 10 points for finishing on time and exiting by itself are earned."""
        return not self.timed_out and self.exited

    @property
    def points(self) -> dict[str, float]:
        """Points by rubric item: ``{"vertices": ..., "on_time": ...}``."""
        return {
            "vertices": self.vertices_reached * POINTS_PER_VERTEX,
            "on_time": POINTS_ON_TIME if self.on_time else 0.0,
        }

    def to_dict(self) -> dict[str, Any]:
        """Return the grade as a JSON-ready dict (what ``turtlesim2d grade --json`` prints).

        The keys ``vertices_reached``, ``vertices`` (each with ``target``, ``reached``,
        ``min_distance``, ``time``), ``score`` and ``timed_out`` are stable: scripts depend on
        them. Distances that do not exist (empty search window) are None.

        Returns
        -------
        dict
            Plain Python types only (``json.dumps(..., allow_nan=False)`` accepts it).
        """
        return {
            "vertices_reached": self.vertices_reached,
            "vertices": [v.to_dict() for v in self.vertices],
            "score": self.score,
            "max_score": self.max_score,
            "timed_out": self.timed_out,
            "exited": self.exited,
            "on_time": self.on_time,
            "mission_time": self.mission_time,
            "time_limit": self.time_limit,
            "time_checked": self.time_checked,
            "tolerance": self.tolerance,
            "points": self.points,
            "max_sample_gap": self.max_sample_gap,
            "n_samples": self.n_samples,
            "start_index": self.start_index,
            "warnings": list(self.warnings),
        }

    @property
    def verdict(self) -> str:
        """One line: vertices, time, points, e.g. ``4/4 vertices, on time: 60.0/60 points``."""
        n = len(self.vertices)
        if self.timed_out:
            when = f"timed out (-{POINTS_ON_TIME:g})"
        elif not self.exited:
            when = f"did not exit by itself (-{POINTS_ON_TIME:g})"
        elif not self.time_checked:
            when = "time not checked"
        else:
            when = "on time"
        points = f"{self.score:.1f}/{self.max_score:g} points"
        return f"{self.vertices_reached}/{n} vertices, {when}: {points}"

    def table(self) -> str:
        """Return a fixed-width table of the vertices, the rules, warnings and the verdict.

        Returns
        -------
        str
            One row per vertex: target, reached or not, closest approach and when, the
            polyline distance, when it was reached and its points; then the time line, the
            in-order rule, the warnings and the verdict line.
        """
        head = (
            f"{'#':>2}  {'vertex':<14}{'reached':<9}{'closest (m)':>12}{'at t (s)':>10}"
            f"{'polyline (m)':>14}{'reached t (s)':>15}{'points':>8}"
        )
        lines = [head, "-" * len(head)]
        for k, v in enumerate(self.vertices, start=1):
            target = f"[{v.target[0]:.2f}, {v.target[1]:.2f}]"
            lines.append(
                f"{k:>2}  {target:<14}{'yes' if v.reached else 'NO':<9}"
                f"{_fmt(v.min_distance, '.3f'):>12}{_fmt(v.closest_time, '.1f'):>10}"
                f"{_fmt(v.polyline_distance, '.3f'):>14}{_fmt(v.time, '.1f'):>15}"
                f"{v.points:>8.1f}"
            )
        lines.append("-" * len(head))
        if self.mission_time is None:
            time_line = f"time: unknown (limit {self.time_limit:g} s not checked)"
        else:
            time_line = f"time: {self.mission_time:.1f} s of {self.time_limit:g} s"
            if self.timed_out:
                time_line += ", TIMED OUT (samples after the limit are not searched)"
        time_line += (
            f"; exited by itself: {'yes' if self.exited else 'no'}; "
            f"on time and exit: {self.points['on_time']:.1f}/{POINTS_ON_TIME:g}"
        )
        width = len(head)
        lines.append(textwrap.fill(time_line, width, subsequent_indent="  "))
        lines.append(
            textwrap.fill(
                f"tolerance {self.tolerance:g} m; {IN_ORDER_NOTE}", width, subsequent_indent="  "
            )
        )
        lines.extend(
            textwrap.fill(f"warning: {w}", width, subsequent_indent="  ") for w in self.warnings
        )
        lines.append(self.verdict)
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()


def _fmt(value: float | None, spec: str) -> str:
    """Format a number for the table; None and non-finite values show as ``-``."""
    if value is None or not math.isfinite(value):
        return "-"
    return format(value, spec)


def _finite_or_none(value: float) -> float | None:
    """Return ``value`` as a float, or None when it is not finite (JSON has no inf)."""
    return float(value) if math.isfinite(value) else None


def _segment_distance(px: float, py: float, x: np.ndarray, y: np.ndarray) -> float:
    """Return the distance from ``(px, py)`` to the polyline through ``(x, y)`` (vectorised).

    One point gives the point distance; no point gives ``inf``.
    """
    if x.size == 0:
        return math.inf
    if x.size == 1:
        return float(math.hypot(x[0] - px, y[0] - py))
    ax, ay = x[:-1], y[:-1]
    dx, dy = x[1:] - ax, y[1:] - ay
    wx, wy = px - ax, py - ay
    len2 = dx * dx + dy * dy
    u = np.divide(wx * dx + wy * dy, len2, out=np.zeros_like(len2), where=len2 > 0)
    np.clip(u, 0.0, 1.0, out=u)
    return float(np.hypot(wx - u * dx, wy - u * dy).min())


def _positive(name: str, value: float) -> float:
    """Return ``value`` as a float if it is a finite positive number, else raise InputError."""
    try:
        out = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a positive number, got {value!r}") from exc
    if not (math.isfinite(out) and out > 0):
        raise InputError(f"{name} must be a positive number, got {value!r}")
    return out


def grade(
    trajectory: Trajectory | ArrayLike,
    *,
    waypoints: ArrayLike = SQUARE,
    tolerance: float = TOLERANCE,
    time_limit: float = TIME_LIMIT,
    mission_time: float | None = None,
    timed_out: bool | None = None,
    exited: bool = True,
) -> Grade:
    """Grade a trajectory by the seed's rubric (see the module docstring for the rules).

    Parameters
    ----------
    trajectory : Trajectory or array_like
        The robot's path: a :class:`~turtlesim2d.trajectory.Trajectory`, or an ``(N, 2)``
        ``x, y`` / ``(N, 3)`` ``t, x, y`` array. At least one sample.
    waypoints : array_like
        The vertices in the required order, ``(M, 2)`` (m); default the square.
    tolerance : float
        A vertex is reached closer than this (m).
    time_limit : float
        Time limit (s).
    mission_time : float or None
        Mission length (s); None takes the trajectory's duration (needs a time column).
    timed_out : bool or None
        Whether the script was stopped at the limit; None decides from ``mission_time``
        (``mission_time > time_limit``), or False with a warning when the time is unknown.
    exited : bool
        Whether the script ended by itself (stopped and returned, not killed or hung).

    Returns
    -------
    Grade
        Per-vertex results, score, warnings; ``Grade.table()`` prints it.

    Raises
    ------
    InputError
        If the trajectory is empty or unreadable, the waypoints are not ``(M, 2)``, or the
        tolerance, time limit or mission time is not a positive number.
    """
    traj = as_trajectory(trajectory)
    wp = _waypoint_array(waypoints)
    tol = _positive("tolerance", tolerance)
    limit = _positive("time_limit", time_limit)
    n = len(traj)
    if n == 0:
        raise InputError(
            "the trajectory has no samples: nothing to grade (the seed's template logs its "
            "first sample at the 100th odometry message)"
        )
    warnings: list[str] = []
    x, y, t = traj.x, traj.y, traj.t
    t_rel = None if t is None else t - t[0]

    if mission_time is None:
        mission = traj.duration
    else:
        try:
            mission = float(mission_time)
        except (TypeError, ValueError) as exc:
            raise InputError(f"mission_time must be seconds, got {mission_time!r}") from exc
        if not (math.isfinite(mission) and mission >= 0):
            raise InputError(f"mission_time must be a non-negative number, got {mission_time!r}")
    time_checked = mission is not None or timed_out is not None
    if timed_out is None:
        timed_out = mission is not None and mission > limit
    timed_out = bool(timed_out)
    if not time_checked:
        warnings.append(
            f"the trajectory has no time column and no mission_time was given: the "
            f"{limit:g} s limit could not be checked (timed_out is False)"
        )

    # A timed-out script is terminated at the limit: later samples are not searched.
    end = n
    if timed_out and t_rel is not None and t_rel[-1] > limit:
        end = int(np.searchsorted(t_rel, limit, side="right"))
        warnings.append(
            f"the trajectory runs {t_rel[-1]:.1f} s, over the {limit:g} s limit: the "
            f"{n - end} samples after {limit:g} s are not searched"
        )

    gaps = np.hypot(np.diff(x), np.diff(y))
    max_gap = float(gaps.max()) if gaps.size else 0.0
    if max_gap > tol:
        warnings.append(
            f"samples are up to {max_gap:.3f} m apart, more than the {tol:g} m tolerance: the "
            "robot may have passed a vertex between two samples (the seed's template logs one "
            "point per 100 odometry messages, ~3.3 s at 30 Hz). The polyline column gives the "
            "distance to the path between samples; record a full-rate trajectory to grade"
        )

    # The start is no visit: search from the first sample at least `tol` from the start.
    left = np.flatnonzero(np.hypot(x[:end] - x[0], y[:end] - y[0]) >= tol)
    start_index = int(left[0]) if left.size else None
    if start_index is None:
        warnings.append(
            f"the robot never moved {tol:g} m from its start ({x[0]:.2f}, {y[0]:.2f}): the "
            "start is not a visit, so no vertex counts"
        )

    results: list[VertexResult] = []
    window = end if start_index is None else start_index
    for k, (vx, vy) in enumerate(wp, start=1):
        wx, wy = x[window:end], y[window:end]
        d = np.hypot(wx - vx, wy - vy)
        poly = _segment_distance(float(vx), float(vy), wx, wy)
        reached, index, closest, min_d = False, None, None, math.inf
        if d.size:
            j = int(np.argmin(d))
            closest, min_d = window + j, float(d[j])
            hits = np.flatnonzero(d < tol)
            if hits.size:
                reached, index = True, window + int(hits[0])
        results.append(
            VertexResult(
                target=(float(vx), float(vy)),
                reached=reached,
                min_distance=min_d,
                time=None if (t_rel is None or index is None) else float(t_rel[index]),
                closest_time=None if (t_rel is None or closest is None) else float(t_rel[closest]),
                polyline_distance=poly,
                index=index,
                closest_index=closest,
                window_start=window,
                points=POINTS_PER_VERTEX if reached else 0.0,
            )
        )
        if not reached and poly < tol:
            warnings.append(
                f"vertex {k} [{vx:.2f}, {vy:.2f}]: no sample within {tol:g} m (closest "
                f"{min_d:.3f} m), but the path between samples passes {poly:.3f} m from it: a "
                "full-rate log would likely count it"
            )
        if reached:
            assert index is not None
            window = index + 1

    reached_count = sum(r.reached for r in results)
    on_time = not timed_out and bool(exited)
    score = reached_count * POINTS_PER_VERTEX + (POINTS_ON_TIME if on_time else 0.0)
    return Grade(
        vertices=tuple(results),
        vertices_reached=reached_count,
        score=float(score),
        timed_out=timed_out,
        exited=bool(exited),
        mission_time=mission,
        warnings=tuple(warnings),
        max_sample_gap=max_gap,
        time_limit=limit,
        tolerance=tol,
        max_score=len(wp) * POINTS_PER_VERTEX + POINTS_ON_TIME,
        n_samples=n,
        start_index=start_index,
        time_checked=time_checked,
    )

"""The report of a student's own ``closed_loop.py``: ``ros4_report.pdf`` from its graded run.

The rubric's 40 % for the report (seed 4.8) is about the script the student hands in:
"describe your approach and explain your code", "plot the trajectory ... and discuss the
results of different values of K_p and K_d". :func:`build_report` grades the script in its
box (:func:`turtlesim2d.runtime.grade_script`) and gathers what the report shows, all of it
from that script:

* the seed's ``visualize.py`` figure of its own ``trajectory.csv`` beside the ground truth
  the grader recorded at 30 Hz, the vertices and their 0.1 m circles, the verdict in the
  caption, and a note where its sparse log does not show a vertex the robot did reach;
* the verdict table (vertices, closest approach, time, on time and exit, stopped at the
  origin), how sure it is (:func:`turtlesim2d.robust.robust_script`), the closed-loop check
  (:func:`turtlesim2d.closedloop.check_closed_loop`) and the rubric's readings;
* the heading error and its ``/cmd_vel`` over time, from its own run;
* excerpts of its code, with line numbers (:func:`turtlesim2d.source.code_excerpts`);
* the Kp/Kd discussion: the script itself re-run at each gain set when it reads ``~kp`` and
  ``~kd`` (:func:`turtlesim2d.source.gain_parameters`), otherwise the kit's own mission at
  those gains, and the report says which; optionally :func:`turtlesim2d.sweep.sweep_script`.

The prose is the student's: the template (:func:`template_notebook`, stored executed as
``notebooks/05_report.ipynb``) has marked placeholders where it goes, and each of its code
cells is one ``rep.show(part)``. :func:`render_report` runs the template (or the student's
own copy of it) for one script and exports the PDF through
:class:`turtlesim2d.report.TypstPDFExporter` (pip only: nbconvert, pandoc, Typst):
``turtlesim2d report closed_loop.py -o ros4_report.pdf``.
"""

from __future__ import annotations

import math
import re
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from turtlesim2d.assignment import SQUARE, TIME_LIMIT, TOLERANCE
from turtlesim2d.errors import InputError
from turtlesim2d.report import GAIN_SETS, _figure, _fmt_m, _path_deviation, _turn_overshoot

if TYPE_CHECKING:  # pragma: no cover - typing only
    from matplotlib.figure import Figure

__all__ = [
    "PARTS",
    "GainRun",
    "GainStudy",
    "ScriptReport",
    "arrivals",
    "build_report",
    "figure_script_timeline",
    "figure_script_trajectory",
    "heading_to_vertices",
    "pdf_pages",
    "render_report",
    "template_notebook",
]

#: What :meth:`ScriptReport.show` can show, in the template's order.
PARTS = ("title", "code", "trajectory", "verdict", "timeline", "robustness", "closed_loop",
         "gains", "analysis", "sweep")

#: The line a kit's example script carries (a report about it says so).
EXAMPLE_MARKER = "turtlesim2d example:"


# ---------------------------------------------------------------------------------------------
# From a run: heading error, overshoot, deviation
# ---------------------------------------------------------------------------------------------


def arrivals(truth: Any, grade: Any, slack: float = 0.01) -> np.ndarray:
    """Return when the robot arrived at each vertex: within ``slack`` of its closest approach.

    A robot that stops at a vertex to turn (the seed's algorithm) arrives when it stops, a
    few centimetres short of it, although its closest approach may come later, in the
    middle of the turn; one that drives through arrives just before its closest approach.

    Parameters
    ----------
    truth : Trajectory
        Ground truth with time.
    grade : Grade
        Its verdict (each vertex's search window and closest approach).
    slack : float
        How close to the closest approach counts as arrived (m).

    Returns
    -------
    numpy.ndarray
        Times (s since the first sample), nondecreasing; inf for a vertex never searched.
    """
    t = np.asarray(truth.t, dtype=float)
    x, y = np.asarray(truth.x), np.asarray(truth.y)
    out = []
    for v in grade.vertices:
        if v.closest_index is None or t.size == 0:
            out.append(math.inf)
            continue
        lo, hi = v.window_start, v.closest_index + 1
        d = np.hypot(x[lo:hi] - v.target[0], y[lo:hi] - v.target[1])
        out.append(float(t[lo + int(np.argmax(d <= v.min_distance + slack))] - t[0]))
    return np.maximum.accumulate(np.array(out)) if out else np.array(out)


def heading_to_vertices(truth: Any, grade: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the heading error toward the next vertex at each ground-truth sample.

    The target is each vertex in turn until the robot arrives at it (:func:`arrivals`), then
    the next; the error is ``wrap(atan2(y_d - y, x_d - x) - theta)`` in [-pi, pi), what a PD
    steering to that vertex sees. A script's own error is inside the script; this is the
    kit's reconstruction from the pose the grader recorded.

    Parameters
    ----------
    truth : Trajectory
        Ground truth with time and heading.
    grade : Grade
        Its verdict (the vertices and their closest approaches).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray, numpy.ndarray)
        Times (s), the error (rad; NaN after the last vertex) and the target's index.
    """
    t = np.asarray(truth.t, dtype=float)
    if t.size == 0 or truth.theta is None:
        return t, np.full(t.shape, np.nan), np.zeros(t.shape, dtype=int)
    targets = np.array([v.target for v in grade.vertices], dtype=float)
    target = np.searchsorted(arrivals(truth, grade), t - t[0], side="right")
    ahead = target < len(targets)
    goal = targets[np.minimum(target, len(targets) - 1)]
    bearing = np.arctan2(goal[:, 1] - np.asarray(truth.y), goal[:, 0] - np.asarray(truth.x))
    err = np.remainder(bearing - np.asarray(truth.theta) + math.pi, 2 * math.pi) - math.pi
    return t, np.where(ahead, err, np.nan), target


# ---------------------------------------------------------------------------------------------
# The Kp/Kd study
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class GainRun:
    """One gain set's run, whoever flew it.

    Attributes
    ----------
    kp, kd : float
        The heading gains.
    trajectory : Trajectory
        Ground truth (30 Hz).
    grade : Grade
        The rubric's verdict.
    mission_time : float
        Simulated time (s).
    timed_out : bool
        Whether the time limit ended it.
    status : str
        How the script ended (``"finished"``, ``"crashed"``, ...), or ``"kit mission"``.
    heading_t, heading_error : numpy.ndarray
        The heading error over time (s, rad).
    turn_start : float or None
        When the turn at vertex 1 began (s).
    target : numpy.ndarray
        The waypoint approached at each ``heading_t``.
    """

    kp: float
    kd: float
    trajectory: Any
    grade: Any
    mission_time: float
    timed_out: bool
    status: str
    heading_t: np.ndarray
    heading_error: np.ndarray
    turn_start: float | None
    target: np.ndarray

    @property
    def label(self) -> str:
        """``"Kp = 2, Kd = 0.5"``."""
        return f"Kp = {self.kp:g}, Kd = {self.kd:g}"

    @classmethod
    def of_script(cls, kp: float, kd: float, result: Any) -> GainRun:
        """Build it from a :class:`~turtlesim2d.runtime.ScriptResult`.

        Parameters
        ----------
        kp, kd : float
            The gains it ran at.
        result : ScriptResult
            The run.

        Returns
        -------
        GainRun
            The run, with the heading error of :func:`heading_to_vertices`.
        """
        t, err, target = heading_to_vertices(result.truth, result.grade)
        first = arrivals(result.truth, result.grade)[:1]
        turn = float(first[0]) if first.size and math.isfinite(first[0]) else None
        return cls(kp, kd, result.truth, result.grade, result.mission_time, result.timed_out,
                   result.status.replace("_", " "), t, err, turn, target)

    @classmethod
    def of_mission(cls, result: Any) -> GainRun:
        """Build it from a :class:`~turtlesim2d.mission.MissionResult` (the kit's mission).

        Parameters
        ----------
        result : MissionResult
            The mission.

        Returns
        -------
        GainRun
            The run, with the heading error the kit's PD saw.
        """
        c = result.commands
        turn = np.flatnonzero(c.waypoint == 1)
        return cls(result.gains.kp, result.gains.kd, result.trajectory, result.grade(),
                   result.mission_time, result.timed_out, "kit mission", c.t, c.heading_error,
                   float(c.t[turn[0]]) if turn.size else None, c.waypoint)


@dataclass(frozen=True)
class GainStudy:
    """The runs of the Kp/Kd discussion, and whose controller flew them.

    Attributes
    ----------
    source : str
        ``"script"`` (the student's own script re-run with ``_kp:=`` ``_kd:=``) or ``"kit"``
        (the kit's mission, :func:`turtlesim2d.mission.run_mission`).
    runs : tuple of GainRun
        One per gain set, in order.
    why : str
        The sentence the report prints: which of the two, and why.
    note : str or None
        What else to know (e.g. the script's commands did not change with the gains).
    """

    source: str
    runs: tuple[GainRun, ...]
    why: str
    note: str | None = None


def _parse_gain_sets(gains: Any) -> list[tuple[float, float]]:
    try:
        pairs = [(float(kp), float(kd)) for kp, kd in gains]
    except (TypeError, ValueError):
        raise InputError(f"gain sets must be pairs (Kp, Kd), e.g. [(2, 0.5), (8, 2)], not "
                         f"{gains!r}") from None
    if not pairs or not all(math.isfinite(v) for p in pairs for v in p):
        raise InputError("give at least one gain set, each of two finite numbers (Kp, Kd)")
    return pairs


def _gain_study(script: Path, params: Any, gains: list[tuple[float, float]], profile: str,
                workers: int | None) -> GainStudy:
    """Run the student's script at each gain set if it reads ~kp and ~kd, else the kit's."""
    name = script.name
    if params.reads_both:
        from concurrent.futures import ThreadPoolExecutor

        from turtlesim2d.runtime import grade_script

        def one(pair: tuple[float, float]) -> Any:
            return grade_script(script, profile=profile, args=params.args(*pair))

        n = min(workers or 2, len(gains))
        with ThreadPoolExecutor(max_workers=n, thread_name_prefix="turtlesim2d-report") as pool:
            results = list(pool.map(one, gains))
        runs = tuple(GainRun.of_script(kp, kd, r) for (kp, kd), r in zip(gains, results,
                                                                           strict=True))
        example = params.args(*gains[0])
        why = (f"`{name}` reads its heading gains as private parameters, "
               f"{params.describe()}, so every run below is **your own script**, unmodified, "
               f"run with `{' '.join(example)}` and so on, and graded as the autograder grades "
               "it.")
        note = None
        if len(results) > 1 and all(np.array_equal(results[0].command_log, r.command_log)
                                    for r in results[1:]):
            note = (f"Its commands were the same at every gain set: `{name}` reads "
                    f"{params.describe()} but its controller does not use the values.")
        return GainStudy("script", runs, why, note)
    from turtlesim2d.report import run_gain_sets

    missions = run_gain_sets(gains, profile=profile)
    reads = ("does not parse" if params.error else f"reads {params.describe()}"
             if params.kp or params.kd else "does not read its gains with `rospy.get_param`")
    why = (f"`{name}` {reads}, so it cannot be run at other gains: the runs below are "
           "**the kit's own mission** (the seed's turn-then-drive algorithm, "
           "`turtlesim2d.mission`) at these gains, not your controller. To show your own, read "
           "the gains after `init_node` with `Kp = rospy.get_param(\"~kp\", 2.0)` and "
           "`Kd = rospy.get_param(\"~kd\", 0.5)`.")
    return GainStudy("kit", tuple(GainRun.of_mission(m) for m in missions), why)


# ---------------------------------------------------------------------------------------------
# Figures from the script's own run
# ---------------------------------------------------------------------------------------------


def figure_script_trajectory(result: Any) -> Figure:
    """Return the script's own ``trajectory.csv`` beside the graded ground truth.

    Parameters
    ----------
    result : ScriptResult
        The graded run.

    Returns
    -------
    matplotlib.figure.Figure
        Left: its ``trajectory.csv`` as the seed's ``visualize.py`` draws it (plus the
        vertices and their 0.1 m circles); right: the ground truth at 30 Hz with the log's
        points on it, and the robot's coast after the script ended if it moved on.
    """
    from turtlesim2d.trajectory import plot_trajectory

    fig = _figure(figsize=(6.4, 3.7))
    left, right = fig.subplots(1, 2)
    own = result.script_trajectory
    has_own = own is not None and len(own) > 0
    plot_trajectory(own if has_own else np.empty((0, 2)), ax=left)
    if not has_own:
        left.text(2.0, 2.0, "no trajectory.csv\n(or an empty one)", ha="center", va="center")
    n = len(own) if has_own else 0
    left.set_title(f"its trajectory.csv ({n} points)", fontsize="medium")
    plot_trajectory(result.truth, ax=right, color="C0")
    if result.coast is not None and len(result.coast) > 1 and result.coast_distance > 0.01:
        right.plot(result.coast.x, result.coast.y, ":", color="C3", lw=2)
    if has_own:
        right.plot(own.x, own.y, "o", ms=3.5, mfc="none", mec="C1", mew=1.0)
    right.set_title(f"ground truth, 30 Hz ({len(result.truth)} samples)", fontsize="medium")
    right.set_ylabel("")
    for ax in (left, right):
        ax.tick_params(labelsize="small")
    return fig


def _hold(t: np.ndarray, values: np.ndarray, t_end: float) -> tuple[np.ndarray, np.ndarray]:
    """Extend a held command to ``t_end`` (the plugin holds the last one)."""
    if t.size and t_end > t[-1]:
        return np.append(t, t_end), np.append(values, values[-1])
    return t, values


def figure_script_timeline(result: Any) -> Figure:
    """Return the heading error, v and omega over time, from the script's own run.

    Parameters
    ----------
    result : ScriptResult
        The graded run.

    Returns
    -------
    matplotlib.figure.Figure
        Three stacked axes sharing time: the heading error toward the next vertex
        (:func:`heading_to_vertices`), then v and omega as it commanded them (its every
        ``/cmd_vel``, held until the next, as the plugin holds them) and as the robot moved
        (the ground truth's body speeds at 30 Hz; under ``burger`` each command is clamped to
        0.22 m/s and 2.84 rad/s first). Dotted lines: when each vertex was reached.
    """
    from turtlesim2d.model import BURGER

    fig = _figure(figsize=(6.4, 6.0))
    ax_e, ax_v, ax_w = fig.subplots(3, 1, sharex=True)
    t, err, _ = heading_to_vertices(result.truth, result.grade)
    ax_e.plot(t, np.degrees(err), lw=1, color="C2")
    ax_e.set_ylabel("heading error (deg)")
    cmd = np.asarray(result.command_log, dtype=float).reshape(-1, 3)
    end = max(result.mission_time, float(t[-1]) if t.size else 0.0)
    clamp = result.profile == "burger"
    truth = result.truth
    for ax, col, unit, limit in ((ax_v, 1, "v (m/s)", BURGER.max_linear),
                                 (ax_w, 2, "ω (rad/s)", BURGER.max_angular)):
        ct, cv = _hold(cmd[:, 0], cmd[:, col], end)
        ax.step(ct, cv, where="post", lw=1.0, color="C1", zorder=3,
                label="commanded (its cmd_vel)")
        what = "what the robot did (30 Hz)" + (f", clamped to ±{limit:g}" if clamp else "")
        did = truth.v if col == 1 else truth.omega
        ax.plot(truth.t, did, lw=2.2, color="C0", alpha=0.45, zorder=2, label=what)
        ax.set_ylabel(unit)
    if not len(cmd):
        ax_v.text(0.5, 0.5, "it sent no cmd_vel", transform=ax_v.transAxes, ha="center")
    for k, v in enumerate(result.grade.vertices, start=1):
        if v.reached and v.time is not None:
            for ax in (ax_e, ax_v, ax_w):
                ax.axvline(v.time, color="0.4", lw=0.8, ls=":")
            ax_e.annotate(str(k), (v.time, 1.0), xycoords=("data", "axes fraction"),
                          xytext=(2, -10), textcoords="offset points", fontsize="small")
    for ax in (ax_e, ax_v, ax_w):
        ax.grid(True)
        ax.tick_params(labelsize="small")
    ax_w.set_xlim(0.0, max(end, 1.0))
    ax_w.set_xlabel("t (s)")
    fig.legend(*ax_v.get_legend_handles_labels(), loc="outside lower center", ncols=2,
               fontsize="small", frameon=False)
    return fig


def _png(fig: Figure, dpi: int = 150) -> bytes:
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    return buf.getvalue()


# ---------------------------------------------------------------------------------------------
# The report
# ---------------------------------------------------------------------------------------------


def _vertex(target: tuple[float, float]) -> str:
    return f"[{target[0]:g}, {target[1]:g}]"


@dataclass
class ScriptReport:
    """Everything the report shows, from one student's script.

    Attributes
    ----------
    script : Path
        The script.
    name : str or None
        The student's name (a placeholder when None).
    result : ScriptResult
        Its graded run at its own gains.
    parameters : GainParameters
        Where it reads ``~kp`` and ``~kd``.
    excerpts : Excerpts
        Its code, found by parsing.
    robustness : Robustness or None
        Its verdict under the 12 Gazebo variants (None when not run).
    closed_loop : ClosedLoopCheck or None
        The closed-loop check (None when not run).
    gains : GainStudy
        The Kp/Kd runs.
    sweep : SweepResult or None
        The script over a grid (None when not asked for or not possible).
    notes : list of str
        What could not be done, and why.
    build_seconds : float
        Wall time of :func:`build_report` (s).
    """

    script: Path
    name: str | None
    result: Any
    parameters: Any
    excerpts: Any
    robustness: Any
    closed_loop: Any
    gains: GainStudy
    sweep: Any = None
    notes: list[str] = field(default_factory=list)
    build_seconds: float = 0.0
    _numbers: dict[tuple[str, str], int] = field(default_factory=dict, init=False, repr=False)

    # -- numbering and display -----------------------------------------------------------------
    def number(self, kind: str, key: str) -> int:
        """Return the number of a figure or table, given the first time it is asked for.

        Parameters
        ----------
        kind : str
            ``"Figure"`` or ``"Table"``.
        key : str
            Which one (the same key always gets the same number).

        Returns
        -------
        int
            1, 2, ... in the order first asked for.
        """
        if (kind, key) not in self._numbers:
            self._numbers[(kind, key)] = 1 + sum(k == kind for k, _ in self._numbers)
        return self._numbers[(kind, key)]

    def _caption(self, kind: str, key: str, text: str) -> str:
        return f"**{kind} {self.number(kind, key)}.** {text}"

    def items(self, part: str) -> list[Any]:
        """Return what a part shows: Markdown strings and matplotlib figures, in order.

        Parameters
        ----------
        part : str
            One of :data:`PARTS`.

        Returns
        -------
        list of str or Figure
            Each figure is followed by its caption.
        """
        if part not in PARTS:
            raise InputError(f"unknown part {part!r}: choose one of {', '.join(PARTS)}")
        return getattr(self, f"_part_{part}")()

    def show(self, part: str) -> None:
        """Display a part in a notebook (Markdown and PNG outputs, as the PDF takes them).

        Parameters
        ----------
        part : str
            One of :data:`PARTS`.
        """
        from IPython.display import Image, Markdown, display

        for item in self.items(part):
            if isinstance(item, str):
                display(Markdown(item))
            else:
                display(Image(data=_png(item), format="png"))

    # -- the parts -----------------------------------------------------------------------------
    def _part_title(self) -> list[Any]:
        r = self.result
        name = self.name or "*[Your name]*"
        lines = [
            "# ROS Assignment 4: Closed Loop Control of Mobile Robots",
            f"**{name}** · RBE 500, Foundations of Robotics",
            f"Script: `{self.script.name}` ({self.excerpts.total_lines} lines), graded "
            f"{r.mode} on the `{r.profile}` profile by turtlesim2d: **{r.grade.verdict}**.",
        ]
        text = "\n\n".join(lines)
        head = self.script.read_bytes()[:2000].decode("utf-8", errors="replace")
        if EXAMPLE_MARKER in "\n".join(head.splitlines()[:5]):
            text += (f"\n\n> **Note.** `{self.script.name}` is the kit's own example solution "
                     f"(its line 2 says so), not yours: put your `closed_loop.py` in its place "
                     "(or set `MY_SCRIPT`) before you hand this report in.")
        return [text]

    def _part_code(self) -> list[Any]:
        return [self.excerpts.markdown()]

    def _part_trajectory(self) -> list[Any]:
        r = self.result
        own = r.script_trajectory
        if own is not None and len(own):
            left = (f"its own `trajectory.csv` as the seed's `visualize.py` draws it "
                    f"({len(own)} points)")
        else:
            left = "its own `trajectory.csv`, which it did not write or left empty"
        text = (f"Left: {left}. Right: the ground truth the grader recorded at 30 Hz "
                f"({len(r.truth)} samples), which is what is graded, with the points of its "
                "log as small rings. Crosses: the vertices in order; dashed circles: the "
                f"0.1 m tolerance. Verdict: {r.verdict}.")
        extra = self._sparse_note()
        out: list[Any] = [figure_script_trajectory(r),
                          self._caption("Figure", "trajectory", text)]
        if extra:
            out.append(f"*Note.* {extra}")
        return out

    def _sparse_note(self) -> str | None:
        """Say which vertices the robot reached that the script's own log does not show."""
        r = self.result
        own = r.script_trajectory
        reached = [v for v in r.grade.vertices if v.reached]
        if own is None or not len(own):
            return ("It wrote no trajectory.csv (or an empty one), so the seed's figure cannot "
                    "be drawn from it." if reached else None)
        pts = np.column_stack([own.x, own.y])
        hidden = []
        for v in reached:
            nearest = float(np.min(np.hypot(*(pts - np.asarray(v.target)).T)))
            if nearest >= TOLERANCE:
                hidden.append(f"{_vertex(v.target)} (the robot came within {_fmt_m(v.min_distance)}"
                              f" m at t = {v.closest_time:.1f} s; the nearest logged point is "
                              f"{nearest:.2f} m away)")
        if not hidden:
            return None
        gap = np.median(np.diff(own.t)) if own.t is not None and len(own) > 1 else None
        every = f" (one every {gap:.1f} s)" if gap else ""
        own_reading = r.readings["own_log"]
        graded = (f"; graded on its trajectory.csv it would get {own_reading['vertices']}/4"
                  if own_reading else "")
        return (f"Its sparse log{every} does not show {'; '.join(hidden)}. The template logs "
                f"one point per 100 odometry messages, 3.3 s apart at 30 Hz; the autograder "
                f"judges the full-rate path{graded}.")

    def _part_verdict(self) -> list[Any]:
        r = self.result
        g = r.grade
        rows = ["| # | vertex | reached | closest approach (m) | at t (s) | points |",
                "|--:|:--|:--|--:|--:|--:|"]
        for k, v in enumerate(g.vertices, start=1):
            at = "–" if v.closest_time is None else f"{v.closest_time:.1f}"
            rows.append(f"| {k} | {_vertex(v.target)} | {'yes' if v.reached else '**no**'} | "
                        f"{_fmt_m(v.min_distance)} | {at} | {v.points:g} |")
        on_time = g.points["on_time"]
        ok = "yes" if on_time > 0 else "**no**"
        rows.append(f"| | on time ({TIME_LIMIT:g} s) and exits by itself | {ok} | | "
                    f"{r.mission_time:.1f} | {on_time:g} |")
        rows.append(f"| | **total** | | | | **{g.score:g} / {g.max_score:g}** |")
        caption = self._caption("Table", "verdict", "The autograder's verdict on the ground "
                                "truth: each vertex in order within 0.1 m, its closest approach "
                                "and when, finishing within 4 minutes and exiting by itself.")
        return ["\n".join(rows) + "\n", caption, self._facts()]

    def _facts(self) -> str:
        """Return the script's fate, the robot at the end, the readings and the notes."""
        from turtlesim2d.runtime.grader import STATUSES

        r = self.result
        fate = STATUSES.get(r.status, r.status)
        code = "" if r.exit_code is None else f", exit status {r.exit_code}"
        items = [f"**Script:** {fate}{code} after {r.mission_time:.1f} s of simulated time "
                 f"(limit {TIME_LIMIT:g} s)."]
        end = (r.coast if r.coast is not None and len(r.coast) else r.truth)
        home = float(math.hypot(end.x[-1], end.y[-1])) if len(end) else math.nan
        if r.stopped:
            items.append(f"**Robot:** stopped, {home:.3f} m from the origin [0, 0].")
        else:
            v, w = r.last_command
            items.append(f"**Robot:** still moving after the script ended (its last command "
                         f"v = {v:g} m/s, ω = {w:g} rad/s, which Gazebo holds): "
                         f"{r.coast_distance:.2f} m further 3 s later.")
        readings = r.readings_line()
        items.append("**The rubric's readings:** " + (readings or "every reading agrees "
                     f"({r.grade.vertices_reached}/4: in order, strict, and on its own log)")
                     + ".")
        if r.problem:
            items.append(f"**Problem:** {r.problem}")
        items += [f"**Note:** {n}" for n in r.notes + self.notes]
        text = "\n".join(f"- {i}" for i in items) + "\n"
        if r.traceback:
            text += "\n```text\n" + r.traceback.strip() + "\n```\n"
        return text

    def _part_timeline(self) -> list[Any]:
        clamp = (" Under the `burger` profile the firmware clamps each command to 0.22 m/s and "
                 "2.84 rad/s: the two lines differ where it did." if self.result.profile ==
                 "burger" else " The Gazebo plugin holds each command and ramps the wheels "
                 "at 1 m/s², and the wheels slip: the robot lags its commands.")
        text = ("From the script's own run: the heading error toward the next vertex "
                "(reconstructed by the kit from the ground truth, "
                r"$\mathrm{wrap}(\operatorname{atan2}(y_d - y, x_d - x) - \varphi)$), then "
                "$v$ and $\\omega$ as it commanded them (every `/cmd_vel` the grader took, held "
                "until the next) and as the robot moved; dotted lines: each vertex reached "
                "(within 0.1 m)."
                + clamp)
        return [figure_script_timeline(self.result), self._caption("Figure", "timeline", text)]

    def _part_robustness(self) -> list[Any]:
        from turtlesim2d.robust import robustness_markdown

        if self.robustness is None:
            return ["*How sure the verdict is was not checked" + (
                f" ({self._why_not_robust})" if self._why_not_robust else "") + ".*"]
        rb = self.robustness
        table = robustness_markdown(rb).split("\n\n**")[0]  # its summary goes in the caption
        caption = self._caption("Table", "robustness", (
            f"How sure: {rb.summary}. `{self.script.name}` at its own gains under "
            f"{rb.n_variants} plausible behaviours of the autograder's Gazebo (seed {rb.seed}; "
            "`docs/model-variants.md`): closest approach to each vertex in m (✗: outside "
            "0.1 m) and mission time."))
        return [table.rstrip() + "\n", caption]

    @property
    def _why_not_robust(self) -> str | None:
        return next((n for n in self.notes if "variants" in n), None)

    def _part_closed_loop(self) -> list[Any]:
        c = self.closed_loop
        if c is None:
            return ["*The closed-loop check was not run.*"]
        return [f"**Closed-loop check** (the kit's: its odometry made to lie, its commands "
                f"watched): **{c.verdict}**. {c.why[:1].upper()}{c.why[1:]}."]

    def _part_gains(self) -> list[Any]:
        study = self.gains
        runs = study.runs
        whose = (f"`{self.script.name}`" if study.source == "script" else "the kit's mission")
        out: list[Any] = [study.why + (f"\n\n*Note.* {study.note}" if study.note else "")]
        entries = [(f"{r.label}: {r.mission_time:.0f} s, {r.grade.score:g} pts", r.trajectory)
                   for r in runs]
        from turtlesim2d.report import figure_heading_errors, figure_paths

        out.append(figure_paths(entries, title=f"{whose} at each gain set".replace("`", ""),
                                figsize=(6.4, 3.5)))
        out.append(self._caption("Figure", "gains", (
            f"Ground truth of {whose} at each $(K_p, K_d)$, {self.result.profile} profile; right: "
            "a zoom on the vertex [4, 4] and its 0.1 m circle.")))
        out.append(self._gain_table())
        out.append(self._caption("Table", "gains", (
            f"{whose.capitalize() if whose[0] != '`' else whose} at each gain set: mission time "
            "(✗: timed out), closest approach to each vertex in m (✗: outside 0.1 m), largest "
            "heading overshoot at a turn, largest distance from the square, score"
            + (", how the script ended" if study.source == "script" else "") + ".")))
        heading = [(r.label, r.heading_t, r.heading_error, r.turn_start,
                    None if r.timed_out else r.mission_time) for r in runs]
        out.append(figure_heading_errors(heading, figsize=(6.4, 4.8)))
        source = ("toward the next vertex, reconstructed from the ground truth"
                  if study.source == "script" else "the kit's PD saw")
        out.append(self._caption("Figure", "gains_heading", (
            f"The heading error ({source}) at each gain set; below, the turn at vertex 1.")))
        return out

    def _gain_table(self) -> str:
        runs = self.gains.runs
        script = self.gains.source == "script"
        head = ["Kp", "Kd", "time (s)", *(_vertex(t).replace(" ", "") for t in SQUARE),
                "overshoot (°)", "deviation (m)", "score"] + (["script"] if script else [])
        lines = ["| " + " | ".join(head) + " |", "|" + "|".join(["---:"] * len(head)) + "|"]
        for r in runs:
            errs = [_fmt_m(v.min_distance) + ("" if v.reached else " ✗") for v in r.grade.vertices]
            cells = [f"{r.kp:g}", f"{r.kd:g}", f"{r.mission_time:.1f}" + (" ✗" if r.timed_out
                                                                          else ""), *errs,
                     f"{math.degrees(_turn_overshoot(r.heading_error, r.target)):.1f}",
                     f"{_path_deviation(r.trajectory, SQUARE):.3f}",
                     f"{r.grade.score:g}/{r.grade.max_score:g}"]
            if script:
                cells.append(r.status)
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"

    def _part_analysis(self) -> list[Any]:
        from turtlesim2d.report import analysis_markdown, figure_stability_region

        gains = [(r.kp, r.kd) for r in self.gains.runs]
        return [analysis_markdown(gains),
                self._caption("Table", "analysis", r"Closed-loop poles, gain margin "
                              r"$1/\lvert L(-1) \rvert$ and phase margin of the ideal 10 Hz "
                              "heading loop at each gain set."),
                figure_stability_region(gains),
                self._caption("Figure", "stability", "Stable $(K_p, K_d)$ of the ideal 10 Hz "
                              "loop (the Jury triangle); colour: the largest pole magnitude; "
                              "dots: the gain sets above.")]

    def _part_sweep(self) -> list[Any]:
        s = self.sweep
        if s is None:
            return []
        summary = s.summary()
        fig = s.plot()
        text = (f"`{self.script.name}` itself over a grid of {summary['missions']} gain sets "
                f"({s.subject()}), {summary['wall_time_s']:.0f} s on "
                f"{s.batch.stats['workers']} worker(s): mission time, the worst vertex's closest "
                f"approach and the score; dashed: the Jury boundary of the ideal loop. "
                f"{summary['passed']} pass, {summary['timed_out']} time out.")
        return [fig, self._caption("Figure", "sweep", text)]


def build_report(
    script: str | Path,
    *,
    name: str | None = None,
    gains: Sequence[tuple[float, float]] = GAIN_SETS,
    profile: str = "gazebo",
    robust: bool = True,
    closed_loop: bool = True,
    sweep: dict[str, Any] | None = None,
    workers: int | None = None,
) -> ScriptReport:
    """Grade a student's script and gather everything its report shows.

    Parameters
    ----------
    script : str or Path
        The student's ``closed_loop.py``.
    name : str, optional
        The student's name for the title (a marked placeholder when omitted).
    gains : sequence of (Kp, Kd)
        The gain sets of the Kp/Kd discussion.
    profile : str
        ``"gazebo"`` (the autograder's world) or ``"burger"``.
    robust : bool
        Grade it under the 12 Gazebo variants too (gazebo profile only; 12 more runs).
    closed_loop : bool
        Run the closed-loop check (2 more runs).
    sweep : dict, optional
        ``{"kp": (start, stop, n), "kd": (start, stop, n)}``: also run the script over that
        grid (:func:`turtlesim2d.sweep.sweep_script`; it must read ``~kp`` and ``~kd``).
    workers : int, optional
        Runs at once for the gain sets and the sweep (default: one per core).

    Returns
    -------
    ScriptReport
        ``rep.show(part)`` displays each part in a notebook.

    Raises
    ------
    InputError
        For a missing script, bad gain sets or an unknown profile.
    """
    from turtlesim2d.closedloop import check_closed_loop
    from turtlesim2d.robust import robust_script
    from turtlesim2d.runtime import grade_script
    from turtlesim2d.source import code_excerpts, gain_parameters

    start = time.perf_counter()
    path = Path(script)
    if not path.is_file() or path.suffix != ".py":
        raise InputError(f"{path}: no such script; give the path of the student's closed_loop.py"
                         " (in a notebook, relative to the notebook's folder)")
    pairs = _parse_gain_sets(gains)
    result = grade_script(path, profile=profile)
    params = gain_parameters(path)
    notes: list[str] = []
    rb = None
    if robust and profile != "gazebo":
        notes.append("the 12 Gazebo variants vary the gazebo profile, not burger")
    elif robust:
        rb = robust_script(path, workers=workers, nominal=result)
    check = check_closed_loop(path, nominal=result, profile=profile) if closed_loop else None
    study = _gain_study(path, params, pairs, profile, workers)
    swept = None
    if sweep:
        if params.reads_both:
            from turtlesim2d.sweep import SCRIPT_KD, SCRIPT_KP, sweep_script

            swept = sweep_script(path, kp=sweep.get("kp", SCRIPT_KP),
                                 kd=sweep.get("kd", SCRIPT_KD), profile=profile,
                                 workers=workers, progress=False)
        else:
            notes.append("the sweep runs the script at other gains, which needs "
                         "`rospy.get_param(\"~kp\")` and `(\"~kd\")`: not run")
    return ScriptReport(script=path.resolve(), name=name, result=result, parameters=params,
                        excerpts=code_excerpts(path), robustness=rb, closed_loop=check,
                        gains=study, sweep=swept, notes=notes,
                        build_seconds=time.perf_counter() - start)


# ---------------------------------------------------------------------------------------------
# The template notebook and the PDF
# ---------------------------------------------------------------------------------------------

_PLACEHOLDER = "> **[Your text]** "

#: The template's cells: (kind, source, tags). Code cells call ``rep.show(part)``.
_CELLS: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("markdown", """\
> **How to use this template.** Put your `closed_loop.py` next to this notebook (the file
> there now is the kit's example) or set `MY_SCRIPT` below to its path, and your name in
> `MY_NAME`. Run the notebook: it grades *your* script and takes every figure, table and code
> excerpt from its run. Write your prose where it says **[Your text]** (replace the
> *italic prompts*). Export with *File → Save and Export Notebook As → Typst_pdf*, or
> `turtlesim2d report closed_loop.py --notebook 05_report.ipynb -o ros4_report.pdf`. Code
> cells print only their output in the PDF (tag `remove-input`); this cell and the next two
> are left out (`remove-cell`). Delete this note.""", ("remove-cell",)),
    ("code", """\
# Your settings (this cell is not printed in the report).
MY_SCRIPT = "closed_loop.py"          # your script, relative to this notebook
MY_NAME = "Your Name"                 # for the title line
GAIN_SETS = [(0.5, 0.0), (2.0, 0.5), (8.0, 2.0), (12.0, 4.0)]   # the (Kp, Kd) you discuss
SWEEP = None   # e.g. {"kp": (1, 9, 5), "kd": (0, 2, 5)}: your script over a grid (~kp, ~kd)
PROFILE = "gazebo"                    # the autograder's world ("burger": the real robot)""",
     ("parameters", "remove-cell")),
    ("code", """\
from turtlesim2d.script_report import build_report

rep = build_report(MY_SCRIPT, name=MY_NAME, gains=GAIN_SETS, sweep=SWEEP, profile=PROFILE)""",
     ("remove-cell",)),
    ("code", 'rep.show("title")', ("remove-input",)),
    ("markdown", "## 1 Approach\n\n" + _PLACEHOLDER + """\
*Describe your approach in your own words: how the robot goes from one vertex to
the next, why the heading is controlled by a PD and the distance by a P controller, how your
script decides that a vertex is reached, and how it stops the robot and exits.*""", ()),
    ("markdown", "## 2 Code explanation\n\n" + _PLACEHOLDER + """\
*Explain your `closed_loop.py`: the controller class, the odometry callback and
how it turns the quaternion into the heading, the 10 Hz control loop, how the heading error is
wrapped into [−π, π), how the trajectory is logged and how the script exits. The excerpts below
are taken from your file, with its line numbers.*""", ()),
    ("code", 'rep.show("code")', ("remove-input",)),
    ("markdown", "## 3 Trajectory and verdict\n\n" + _PLACEHOLDER + """\
*Comment on the trajectory: where it deviates from the square and why, and what
your own `trajectory.csv` shows next to the ground truth.*""", ()),
    ("code", 'rep.show("trajectory")', ("remove-input",)),
    ("code", 'rep.show("verdict")', ("remove-input",)),
    ("code", 'rep.show("timeline")', ("remove-input",)),
    ("markdown", "### How sure is the verdict?\n\n" + _PLACEHOLDER + """\
*Optional. Is your verdict robust under the plausible behaviours of Gazebo below?
If it is fragile, say which vertex is at risk and why (speed, gains), and what you changed.*""",
     ()),
    ("code", 'rep.show("robustness")\nrep.show("closed_loop")', ("remove-input",)),
    ("markdown", "## 4 Results for different $K_p$ and $K_d$\n\n" + _PLACEHOLDER + """\
*Discuss the gain sets: which reach all four vertices, which are slow, which
overshoot, and why. Use the figures and the table.*""", ()),
    ("code", 'rep.show("gains")', ("remove-input",)),
    ("markdown", """\
The ideal 10 Hz heading loop, $\\varphi_{k+1} = \\varphi_k + T\\,\\omega_k$ with the seed's PD
$\\omega_k = K_p e_k + K_d (e_k - e_{k-1})$, has the characteristic polynomial
$z^2 + (T(K_p + K_d) - 1)\\,z - T K_d$; it is stable exactly when $K_p > 0$,
$K_p + 2K_d < 2/T = 20$ and $|K_d| < 10$.

""" + _PLACEHOLDER + """*Relate the table below to what you saw in simulation: why does a
gain set inside the triangle still fail on the Gazebo robot?*""", ()),
    ("code", 'rep.show("analysis")\nrep.show("sweep")', ("remove-input",)),
    ("markdown", "## 5 Conclusion\n\n" + _PLACEHOLDER + """\
*Summarise: the gains you chose and why, the time your script takes, and what
you would change.*""", ()),
)


def template_notebook() -> Any:
    """Return the report template as a notebook (not run), as ``notebooks/05_report.ipynb``.

    Returns
    -------
    nbformat.NotebookNode
        The cells of :data:`_CELLS`: the settings cell tagged ``parameters``, every code cell
        one ``rep.show(part)``, the prose placeholders marked **[Your text]**.
    """
    import nbformat

    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"display_name": "Python 3 (ipykernel)", "language": "python",
                                 "name": "python3"}
    make = {"markdown": nbformat.v4.new_markdown_cell, "code": nbformat.v4.new_code_cell}
    for kind, source, tags in _CELLS:
        cell = make[kind](source)
        if tags:
            cell.metadata["tags"] = list(tags)
        nb.cells.append(cell)
    return nb


def _injected(values: dict[str, Any]) -> Any:
    """Return the cell that sets the given values after the settings cell (as papermill)."""
    import nbformat

    lines = ["# Set by `turtlesim2d report` (this cell is not printed in the report)."]
    lines += [f"{k} = {v!r}" for k, v in values.items()]
    cell = nbformat.v4.new_code_cell("\n".join(lines))
    cell.metadata["tags"] = ["injected-parameters", "remove-cell"]
    return cell


def _with_parameters(nb: Any, values: dict[str, Any]) -> Any:
    cells = [c for c in nb.cells if "injected-parameters" not in c.metadata.get("tags", [])]
    at = next((i for i, c in enumerate(cells) if "parameters" in c.metadata.get("tags", [])),
              None)
    if at is None:
        raise InputError("the notebook has no settings cell tagged 'parameters' (the template's "
                         "second cell): start from notebooks/05_report.ipynb")
    nb.cells = [*cells[: at + 1], _injected(values), *cells[at + 1 :]]
    return nb


def render_report(
    script: str | Path,
    output: str | Path = "ros4_report.pdf",
    *,
    name: str | None = None,
    gains: Sequence[tuple[float, float]] | None = None,
    sweep: dict[str, Any] | None = None,
    profile: str | None = None,
    notebook: str | Path | None = None,
    ipynb: str | Path | None = None,
    timeout: int = 900,
) -> Path:
    """Run the report notebook for one script and export ``ros4_report.pdf``.

    Parameters
    ----------
    script : str or Path
        The student's ``closed_loop.py``.
    output : str or Path
        The PDF to write.
    name : str, optional
        The student's name (else the notebook's ``MY_NAME``).
    gains : sequence of (Kp, Kd), optional
        The gain sets (else the notebook's ``GAIN_SETS``).
    sweep : dict, optional
        ``{"kp": (start, stop, n), "kd": (...)}`` to include the script over a grid.
    profile : str, optional
        ``"gazebo"`` or ``"burger"`` (else the notebook's ``PROFILE``).
    notebook : str or Path, optional
        The student's own copy of the template, with their prose (default: the kit's
        template, with the placeholders). Its settings cell is kept; the values given here
        are set after it.
    ipynb : str or Path, optional
        Also write the executed notebook here (open it in JupyterLab to write the prose).
    timeout : int
        Per-cell time limit (s).

    Returns
    -------
    Path
        The PDF written.

    Raises
    ------
    InputError
        For a missing script or notebook, or a cell that fails (its error, on one line).
    """
    import nbformat

    from turtlesim2d.report import execute_notebook, write_pdf

    path = Path(script)
    if not path.is_file() or path.suffix != ".py":
        raise InputError(f"{path}: no such script; give the path of the student's closed_loop.py")
    values: dict[str, Any] = {"MY_SCRIPT": str(path.resolve())}
    if name is not None:
        values["MY_NAME"] = name
    if gains is not None:
        values["GAIN_SETS"] = _parse_gain_sets(gains)
    if sweep is not None:
        values["SWEEP"] = sweep
    if profile is not None:
        values["PROFILE"] = profile
    if notebook is not None:
        nb_path = Path(notebook)
        if not nb_path.is_file():
            raise InputError(f"{nb_path}: no such notebook; give your copy of "
                             "notebooks/05_report.ipynb")
        nb = nbformat.read(nb_path, as_version=4)
        folder = nb_path.resolve().parent
    else:
        nb, folder = template_notebook(), path.resolve().parent
    nb = _with_parameters(nb, values)
    try:
        execute_notebook(nb, folder, timeout=timeout)
    except InputError as exc:
        raise InputError(str(exc).replace("the notebook", "the report notebook")) from None
    if ipynb is not None:
        nbformat.write(nb, Path(ipynb))
    return write_pdf(nb, folder, "ros4_report", Path(output))


def pdf_pages(path: str | Path) -> int:
    """Return the number of pages of a PDF (its ``/Type /Page`` objects).

    Parameters
    ----------
    path : str or Path
        The PDF.

    Returns
    -------
    int
        Pages.
    """
    return len(re.findall(rb"/Type\s*/Page(?![s\w])", Path(path).read_bytes()))


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m turtlesim2d.script_report template NOTEBOOK``: write the template.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments (``sys.argv[1:]`` by default).

    Returns
    -------
    int
        Exit status.
    """
    import nbformat

    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 2 or args[0] != "template":
        print("usage: python -m turtlesim2d.script_report template NOTEBOOK.ipynb",
              file=sys.stderr)
        return 2
    nbformat.write(template_notebook(), args[1])
    print(args[1])
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

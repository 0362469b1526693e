"""Report figures, the metrics table, the animation, and the notebook-to-PDF export.

Two halves:

* **Figures.** :func:`build_figures` runs the square for a few gain sets and writes everything
  the assignment's ``ros4_report.pdf`` needs into ``figures/``, each figure as PNG and PDF:
  the trajectory in the seed's ``visualize.py`` style, the gain sets on one figure, the heading
  error and the commands over time, a metrics table (Markdown and CSV) and a GIF of the robot
  driving the square (matplotlib's ``PillowWriter``).
* **PDF.** :class:`TypstPDFExporter` is an nbconvert exporter (entry point ``typst_pdf``):
  notebook -> Markdown (nbconvert) -> Typst (pandoc, from the PyPI ``pypandoc_binary``) ->
  PDF (the PyPI ``typst`` compiler). pip alone, no TeX, no browser: maths and Greek letters
  come out right. ``jupyter nbconvert --to typst_pdf NOTEBOOK`` uses it, and JupyterLab lists
  it under *File > Save and Export Notebook As > Typst_pdf*. Cells tagged ``remove-input`` /
  ``hide-input`` keep only their output, ``remove-output`` only their input, and
  ``remove-cell`` vanish.

``python -m turtlesim2d.report`` runs both from the command line (``make report``).
"""

from __future__ import annotations

import argparse
import csv
import math
import re
import shutil
import sys
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from nbconvert.exporters import Exporter, MarkdownExporter
from traitlets import Unicode, default
from traitlets.config import Config

from turtlesim2d.assignment import SQUARE, TOLERANCE
from turtlesim2d.errors import InputError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from matplotlib.figure import Figure

    from turtlesim2d.mission import MissionResult

__all__ = [
    "GAIN_SETS",
    "Metrics",
    "TypstPDFExporter",
    "analysis_markdown",
    "animate",
    "build_figures",
    "execute_notebook",
    "export_pdf",
    "figure_commands",
    "figure_gain_comparison",
    "figure_heading_error",
    "figure_heading_errors",
    "figure_paths",
    "figure_stability_region",
    "figure_trajectory",
    "figures_dir",
    "heading_overshoot",
    "markdown_to_pdf",
    "metrics",
    "metrics_markdown",
    "path_deviation",
    "run_gain_sets",
    "save_figure",
    "write_metrics_csv",
    "write_pdf",
]

#: Gain sets (Kp, Kd) the report compares: sluggish, the kit's default, brisk, and one on the
#: Jury boundary Kp + 2 Kd = 20 of the 10 Hz loop (it fails under the Gazebo profile).
GAIN_SETS: tuple[tuple[float, float], ...] = ((0.5, 0.0), (2.0, 0.5), (8.0, 2.0), (12.0, 4.0))

#: The figure files :func:`build_figures` writes (stems; each as .png and .pdf).
FIGURE_NAMES: tuple[str, ...] = (
    "square_trajectory",
    "gains_trajectories",
    "heading_error",
    "commands",
    "stability_region",
)


def figures_dir() -> Path:
    """Return the kit's ``figures/`` folder as seen from the working directory.

    A notebook's kernel runs in ``notebooks/``, so there it is ``../figures``; anywhere else
    ``./figures``.

    Returns
    -------
    Path
        The folder (not created).
    """
    cwd = Path.cwd()
    if cwd.name == "notebooks" and (cwd.parent / "figures").is_dir():
        return cwd.parent / "figures"
    return cwd / "figures"


# ---------------------------------------------------------------------------------------------
# Missions and metrics
# ---------------------------------------------------------------------------------------------


def run_gain_sets(
    gain_sets: Iterable[tuple[float, float]] = GAIN_SETS,
    *,
    kv: float | None = None,
    profile: str = "gazebo",
    **mission_options: Any,
) -> list[MissionResult]:
    """Run the square once per gain set.

    Parameters
    ----------
    gain_sets : iterable of (Kp, Kd)
        Heading PD gains.
    kv : float, optional
        Distance gain (m/s per m); the mission's default if omitted.
    profile : str
        Robot profile, ``"gazebo"`` or ``"burger"``.
    **mission_options
        Passed to :func:`turtlesim2d.mission.run_mission`.

    Returns
    -------
    list of MissionResult
        One per gain set, in order.
    """
    from turtlesim2d.mission import run_mission

    if kv is not None:
        mission_options["kv"] = kv
    results = []
    for pair in gain_sets:
        try:
            kp, kd = pair
        except (TypeError, ValueError):
            raise InputError(f"a gain set must be a pair (Kp, Kd), got {pair!r}") from None
        results.append(run_mission(kp=kp, kd=kd, profile=profile, **mission_options))
    return results


def _segment_distances(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Distance from each point to a polyline (vectorised over points and segments)."""
    a = polyline[:-1][None, :, :]
    b = polyline[1:][None, :, :]
    p = points[:, None, :]
    ab = b - a
    denom = np.maximum(np.sum(ab * ab, axis=-1), 1e-300)
    s = np.clip(np.sum((p - a) * ab, axis=-1) / denom, 0.0, 1.0)
    closest = a + s[..., None] * ab
    return np.min(np.linalg.norm(p - closest, axis=-1), axis=1)


def path_deviation(result: MissionResult, start: tuple[float, float] = (0.0, 0.0)) -> float:
    """Return the largest distance of the driven path from the ideal polyline (m).

    Parameters
    ----------
    result : MissionResult
        A mission.
    start : (float, float)
        Where the ideal path starts (the origin for the square).

    Returns
    -------
    float
        ``max_k dist(p_k, start -> w1 -> w2 -> ...)``.
    """
    return _path_deviation(result.trajectory, result.waypoints, start)


def _path_deviation(traj: Any, waypoints: Sequence[tuple[float, float]],
                    start: tuple[float, float] = (0.0, 0.0)) -> float:
    pts = np.column_stack([traj.x, traj.y])
    if len(pts) == 0:
        return 0.0
    poly = np.vstack([np.asarray(start, dtype=float), np.asarray(waypoints, dtype=float)])
    return float(np.max(_segment_distances(pts, poly)))


def heading_overshoot(result: MissionResult) -> float:
    """Return the largest heading overshoot over the mission's turns (rad).

    For each waypoint, the heading error the PD saw starts with some sign; the overshoot is how
    far it then went to the other side (0 if it never did). Legs whose initial error is below
    0.01 rad (the first leg of the square starts aligned) are skipped.

    Parameters
    ----------
    result : MissionResult
        A mission.

    Returns
    -------
    float
        The largest overshoot (rad).
    """
    return _turn_overshoot(result.commands.heading_error, result.commands.waypoint)


def _turn_overshoot(err: np.ndarray, waypoint: np.ndarray) -> float:
    """Return the largest overshoot of ``err`` over the turns to each waypoint (rad).

    NaN errors (no target then) are skipped.
    """
    worst = 0.0
    for i in np.unique(waypoint):
        e = err[(waypoint == i) & np.isfinite(err)]
        nonzero = e[np.abs(e) > 0.01]
        if nonzero.size == 0:
            continue
        sign = math.copysign(1.0, nonzero[0])
        worst = max(worst, float(np.max(-sign * e)))
    return worst


@dataclass(frozen=True)
class Metrics:
    """One row of the report's metrics table.

    Attributes
    ----------
    kp, kd, kv : float
        Gains.
    profile : str
        Robot profile.
    mission_time : float
        Simulated mission time (s).
    timed_out : bool
        Whether the 240 s limit ended it.
    vertex_errors : tuple of float
        Closest approach to each vertex in the grader's in-order search (m).
    vertices_reached : int
        Vertices within the 0.1 m tolerance, in order.
    heading_overshoot : float
        Largest heading overshoot at a turn (rad).
    path_deviation : float
        Largest distance from the ideal square (m).
    score : float
        Autograded points.
    max_score : float
        Points available (60).
    """

    kp: float
    kd: float
    kv: float
    profile: str
    mission_time: float
    timed_out: bool
    vertex_errors: tuple[float, ...]
    vertices_reached: int
    heading_overshoot: float
    path_deviation: float
    score: float
    max_score: float

    def as_row(self) -> dict[str, Any]:
        """Return the row as a flat dict (CSV columns)."""
        row: dict[str, Any] = {
            "profile": self.profile,
            "kp": self.kp,
            "kd": self.kd,
            "kv": self.kv,
            "mission_time_s": round(self.mission_time, 3),
            "timed_out": self.timed_out,
        }
        for k, err in enumerate(self.vertex_errors, start=1):
            row[f"vertex{k}_error_m"] = round(err, 4) if math.isfinite(err) else ""
        row["vertices_reached"] = self.vertices_reached
        row["heading_overshoot_deg"] = round(math.degrees(self.heading_overshoot), 2)
        row["path_deviation_m"] = round(self.path_deviation, 4)
        row["score"] = self.score
        row["max_score"] = self.max_score
        return row


def metrics(results: Iterable[MissionResult]) -> list[Metrics]:
    """Return the metrics of each mission (time, vertex errors, overshoot, score).

    Parameters
    ----------
    results : iterable of MissionResult
        Missions, e.g. from :func:`run_gain_sets`.

    Returns
    -------
    list of Metrics
        One per mission.
    """
    rows = []
    for r in results:
        g = r.grade()
        rows.append(
            Metrics(
                kp=r.gains.kp,
                kd=r.gains.kd,
                kv=r.gains.kv,
                profile=r.profile.name,
                mission_time=r.mission_time,
                timed_out=r.timed_out,
                vertex_errors=tuple(v.min_distance for v in g.vertices),
                vertices_reached=g.vertices_reached,
                heading_overshoot=heading_overshoot(r),
                path_deviation=path_deviation(r),
                score=g.score,
                max_score=g.max_score,
            )
        )
    return rows


def _fmt_m(value: float) -> str:
    return f"{value:.3f}" if math.isfinite(value) else "–"


def metrics_markdown(rows: Sequence[Metrics]) -> str:
    """Return the metrics as a Markdown (pipe) table, ready for a report.

    Parameters
    ----------
    rows : sequence of Metrics
        From :func:`metrics`.

    Returns
    -------
    str
        A table: gains, time, each vertex's error, overshoot, deviation, score. A ✗ marks a
        vertex missed (outside the 0.1 m tolerance) or a run that hit the time limit; a profile
        column appears only when the rows mix profiles.
    """
    if not rows:
        raise InputError("no metrics to tabulate: run at least one mission")
    n = max(len(r.vertex_errors) for r in rows)
    with_profile = len({r.profile for r in rows}) > 1
    head = (
        ["Kp", "Kd"]
        + (["profile"] if with_profile else [])
        + ["time (s)"]
        + [f"vertex {k} (m)" for k in range(1, n + 1)]
        + ["overshoot (°)", "deviation (m)", "score"]
    )
    align = ["---:"] * len(head)
    if with_profile:
        align[2] = ":---"
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join(align) + "|"]
    for r in rows:
        time = f"{r.mission_time:.1f}" + (" ✗" if r.timed_out else "")
        errs = []
        for err in r.vertex_errors:
            mark = "" if math.isfinite(err) and err < TOLERANCE else " ✗"
            errs.append(_fmt_m(err) + mark)
        cells = (
            [f"{r.kp:g}", f"{r.kd:g}"]
            + ([r.profile] if with_profile else [])
            + [time]
            + errs
            + [""] * (n - len(errs))
            + [
                f"{math.degrees(r.heading_overshoot):.1f}",
                f"{r.path_deviation:.3f}",
                f"{r.score:g}/{r.max_score:g}",
            ]
        )
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def analysis_markdown(gain_sets: Iterable[tuple[float, float]] = GAIN_SETS) -> str:
    """Return the linear-loop analysis of each gain set as a Markdown table.

    Parameters
    ----------
    gain_sets : iterable of (Kp, Kd)
        Gain sets.

    Returns
    -------
    str
        Per gain set: the closed-loop poles, the largest pole magnitude, stable or not (Jury),
        the true gain margin and the phase margin (:func:`turtlesim2d.analysis.margins`).
    """
    from turtlesim2d import analysis as an

    lines = [
        "| Kp | Kd | poles | max \\|z\\| | stable | gain margin | phase margin (°) |",
        "|---:|---:|:---|---:|:---|---:|---:|",
    ]
    for kp, kd in gain_sets:
        poles = an.closed_loop_poles(kp, kd)
        text = ", ".join(
            f"{z.real:.3f} ± {abs(z.imag):.3f}j" if abs(z.imag) > 1e-12 else f"{z.real:.3f}"
            for z in (poles[:1] if abs(poles[0].imag) > 1e-12 else poles)
        )
        stable = bool(an.is_stable(kp, kd))
        m = an.margins(kp, kd)
        gm = f"{m.gain_margin:.3f}" if math.isfinite(m.gain_margin) else "∞"
        pm = f"{m.phase_margin:.1f}" if stable and math.isfinite(m.phase_margin) else "–"
        lines.append(
            f"| {kp:g} | {kd:g} | {text} | {an.spectral_radius(kp, kd):.3f} | "
            f"{'yes' if stable else 'no'} | {gm} | {pm} |"
        )
    return "\n".join(lines) + "\n"


def figure_stability_region(gain_sets: Iterable[tuple[float, float]] = GAIN_SETS) -> Figure:
    """Return the (Kp, Kd) stability region of the 10 Hz loop with the gain sets marked.

    Parameters
    ----------
    gain_sets : iterable of (Kp, Kd)
        Gain sets to mark.

    Returns
    -------
    matplotlib.figure.Figure
        :func:`turtlesim2d.analysis.plot_stability_region` on a figure of its own.
    """
    from turtlesim2d.analysis import plot_stability_region

    fig = _figure(figsize=(6.5, 4.5))
    plot_stability_region(mark=tuple(gain_sets), ax=fig.add_subplot())
    return fig


def write_metrics_csv(rows: Sequence[Metrics], path: str | Path) -> Path:
    """Write the metrics as CSV, one row per mission.

    Parameters
    ----------
    rows : sequence of Metrics
        From :func:`metrics`.
    path : str or Path
        Output file.

    Returns
    -------
    Path
        The file written.
    """
    if not rows:
        raise InputError("no metrics to write: run at least one mission")
    path = Path(path)
    dicts = [r.as_row() for r in rows]
    fields = list(dict.fromkeys(k for d in dicts for k in d))
    with path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        writer.writerows(dicts)
    return path


# ---------------------------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------------------------


def _figure(**kwargs: Any) -> Figure:
    """Make a figure outside pyplot: nothing is shown or kept alive unless asked for."""
    from matplotlib.figure import Figure

    return Figure(layout="constrained", **kwargs)


def _label(r: MissionResult) -> str:
    return f"Kp = {r.gains.kp:g}, Kd = {r.gains.kd:g}"


def figure_trajectory(result: MissionResult, title: str | None = None) -> Figure:
    """Return the trajectory in the seed's ``visualize.py`` style, with the waypoints.

    Parameters
    ----------
    result : MissionResult
        A mission.
    title : str, optional
        Figure title; the gains and the verdict by default.

    Returns
    -------
    matplotlib.figure.Figure
        One axes, x and y from -1 to 5 m, equal aspect, grid.
    """
    from turtlesim2d.trajectory import plot_trajectory

    fig = _figure(figsize=(6.0, 6.0))
    ax = fig.add_subplot()
    plot_trajectory(result.trajectory, waypoints=result.waypoints, ax=ax)
    if title is None:
        title = f"{_label(result)} ({result.profile.name}): {result.grade().verdict}"
    ax.set_title(title, fontsize="medium")
    return fig


def figure_gain_comparison(results: Sequence[MissionResult]) -> Figure:
    """Return the trajectories of several gain sets on one figure.

    Parameters
    ----------
    results : sequence of MissionResult
        Missions, e.g. from :func:`run_gain_sets`.

    Returns
    -------
    matplotlib.figure.Figure
        The whole square on the left, a zoom on the second vertex [4, 4] on the right.
    """
    if not results:
        raise InputError("no missions to compare: give at least one MissionResult")
    entries = [(f"{_label(r)}: {r.mission_time:.0f} s, {r.grade().score:g} pts", r.trajectory)
               for r in results]
    return figure_paths(entries, title=f"Gain sets, {results[0].profile.name} profile",
                        waypoints=results[0].waypoints)


def figure_paths(
    entries: Sequence[tuple[str, Any]],
    *,
    title: str = "Gain sets",
    waypoints: Sequence[tuple[float, float]] = SQUARE,
    figsize: tuple[float, float] = (11.0, 5.5),
) -> Figure:
    """Return several paths on the square, with a zoom on the vertex [4, 4].

    Parameters
    ----------
    entries : sequence of (str, Trajectory)
        A legend label and a path for each run.
    title : str
        Title of the left panel.
    waypoints : sequence of (float, float)
        The waypoints drawn with their 0.1 m circles.
    figsize : (float, float)
        Figure size (inches); the report's is the page's text width.

    Returns
    -------
    matplotlib.figure.Figure
        The whole square on the left (the seed's -1..5 m view: a run that wanders off leaves
        the frame, and its label says so), the zoom on the right, the legend below both.
    """
    from matplotlib.patches import Circle

    from turtlesim2d.trajectory import plot_trajectory

    if not entries:
        raise InputError("no paths to compare: give at least one (label, trajectory)")
    fig = _figure(figsize=figsize)
    ax, zoom = fig.subplots(1, 2)
    for k, (label, traj) in enumerate(entries):
        if _leaves_view(traj):
            label += " (leaves the view)"
        plot_trajectory(traj, waypoints=waypoints, ax=ax, label=label,
                        show_waypoints=(k == 0), linewidth=1.5)
        zoom.plot(traj.x, traj.y, lw=1.5)
    ax.set_xlim(-1.0, 5.0)
    ax.set_ylim(-1.0, 5.0)
    # below both panels: inside the square it would hide the paths it names
    ax.get_legend().remove()  # plot_trajectory's own, inside the square
    handles, labels = ax.get_legend_handles_labels()
    order = sorted(range(len(labels)), key=lambda i: labels[i] == "waypoints")  # runs first
    fig.legend([handles[i] for i in order], [labels[i] for i in order], fontsize="small",
               loc="outside lower center", ncols=2 if len(entries) > 2 else 3, frameon=False)
    ax.set_title(title, fontsize="medium")
    cx, cy = SQUARE[1]
    zoom.add_patch(Circle((cx, cy), TOLERANCE, fill=False, ls="--", color="k", lw=1))
    zoom.plot([cx], [cy], "kx")
    zoom.set_xlim(cx - 0.5, cx + 0.3)
    zoom.set_ylim(cy - 0.5, cy + 0.3)
    zoom.set_aspect("equal")
    zoom.grid(True)
    zoom.set_xlabel("x (m)")
    zoom.set_ylabel("y (m)")
    zoom.set_title("Vertex 2 [4, 4], 0.1 m circle", fontsize="medium")
    return fig


def _leaves_view(traj: Any, lo: float = -1.0, hi: float = 5.0) -> bool:
    x, y = np.asarray(traj.x), np.asarray(traj.y)
    return bool(x.size) and bool((x.min() < lo) | (x.max() > hi) | (y.min() < lo) | (y.max() > hi))


def figure_heading_error(results: Sequence[MissionResult]) -> Figure:
    """Return the heading error the PD saw over time, one line per gain set.

    Parameters
    ----------
    results : sequence of MissionResult
        Missions.

    Returns
    -------
    matplotlib.figure.Figure
        Top: the whole mission; bottom: the first 6 s of the turn at vertex 1.
    """
    if not results:
        raise InputError("no missions to plot: give at least one MissionResult")
    entries = []
    for r in results:
        c = r.commands
        turn = np.flatnonzero(c.waypoint == 1)
        entries.append((_label(r), c.t, c.heading_error,
                        float(c.t[turn[0]]) if turn.size else None,
                        None if r.timed_out else r.mission_time))
    return figure_heading_errors(entries)


def figure_heading_errors(entries: Sequence[tuple[str, Any, Any, Any, Any]],
                          figsize: tuple[float, float] = (8.0, 5.5)) -> Figure:
    """Return heading errors over time, one line per run, with a zoom on the first turn.

    Parameters
    ----------
    entries : sequence of (str, array, array, float or None, float or None)
        Per run: the label, the times (s), the heading error (rad), when the turn at vertex 1
        began (s; None if it never did) and the mission time if it finished (None if it
        timed out).
    figsize : (float, float)
        Figure size (inches).

    Returns
    -------
    matplotlib.figure.Figure
        Top: the whole mission; bottom: the first 6 s of the turn at vertex 1.
    """
    if not entries:
        raise InputError("no runs to plot: give at least one entry")
    fig = _figure(figsize=figsize)
    ax, zoom = fig.subplots(2, 1)
    for label, t, err, t0, _ in entries:
        t, deg = np.asarray(t), np.degrees(np.asarray(err))
        ax.plot(t, deg, lw=1, label=label)
        if t0 is not None:
            sel = (t >= t0) & (t <= t0 + 6.0)
            zoom.step(t[sel] - t0, deg[sel], where="post", lw=1.2)
    finished = [e[4] for e in entries if e[4] is not None]
    if finished and len(finished) < len(entries):  # do not let a timed-out run set the scale
        ax.set_xlim(0.0, max(finished) * 1.05)
    ax.set_ylabel("heading error (deg)")
    ax.set_xlabel("t (s)")
    ax.grid(True)
    # Below both panels, outside every curve (constrained layout makes room for it).
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", fontsize="small",
               ncols=min(len(entries), 4), frameon=False)
    ax.set_title(r"Heading error $e = \mathrm{wrap}(\varphi_d - \varphi)$ at each 10 Hz tick",
                 fontsize="medium")
    zoom.axhline(0.0, color="0.5", lw=0.8)
    zoom.set_xlabel("t since vertex 1 was reached (s)")
    zoom.set_ylabel("heading error (deg)")
    zoom.grid(True)
    zoom.set_title("The 90° turn at vertex 1", fontsize="medium")
    return fig


def figure_commands(result: MissionResult) -> Figure:
    """Return v and ω as commanded and as the robot moved, with the heading error.

    Parameters
    ----------
    result : MissionResult
        A mission.

    Returns
    -------
    matplotlib.figure.Figure
        Three stacked axes sharing time: v and ω as the controller sent them and as the
        robot moved (its ground truth at 30 Hz: the wheel ramp's lag under ``gazebo``, the
        firmware's clamp under ``burger``), then the heading error.
    """
    fig = _figure(figsize=(8.0, 6.0))
    axes = fig.subplots(3, 1, sharex=True)
    c, traj = result.commands, result.trajectory
    clamp = " (clamped to 0.22 m/s, 2.84 rad/s)" if result.profile.clamp else ""
    for ax, sent, did, unit in ((axes[0], c.v, traj.v, "v (m/s)"),
                                (axes[1], c.omega, traj.omega, "ω (rad/s)")):
        ax.step(c.t, sent, where="post", color="C1", lw=1, zorder=3, label="commanded")
        ax.plot(traj.t, did, color="C0", lw=2, alpha=0.45, label="what the robot did" + clamp)
        ax.set_ylabel(unit)
    axes[0].legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncols=2, fontsize="small",
                   frameon=False)
    axes[2].plot(c.t, np.degrees(c.heading_error), color="C2")
    axes[2].set_ylabel("heading error (deg)")
    axes[2].set_xlabel("t (s)")
    for ax in axes:
        ax.grid(True)
    fig.suptitle(f"Commands, {_label(result)} ({result.profile.name})", fontsize="medium")
    return fig


def save_figure(
    fig: Figure, stem: str, outdir: str | Path = "figures", dpi: int = 150
) -> list[Path]:
    """Save a figure as ``stem.png`` and ``stem.pdf`` (reproducible bytes: no dates).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    stem : str
        File name without extension.
    outdir : str or Path
        Directory, created if needed.
    dpi : int
        PNG resolution.

    Returns
    -------
    list of Path
        The PNG and the PDF.
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    png = outdir / f"{stem}.png"
    pdf = outdir / f"{stem}.pdf"
    fig.savefig(png, dpi=dpi, metadata={"Software": None})
    fig.savefig(pdf, metadata={"CreationDate": None, "Creator": None, "Producer": None})
    return [png, pdf]


def animate(
    result: MissionResult,
    path: str | Path,
    *,
    fps: int = 10,
    speedup: float = 15.0,
    dpi: int = 80,
) -> Path:
    """Write a GIF of the robot driving the mission (matplotlib's ``PillowWriter``).

    Parameters
    ----------
    result : MissionResult
        A mission with a timed trajectory.
    path : str or Path
        Output ``.gif``.
    fps : int
        Frames per second of the GIF.
    speedup : float
        Simulated seconds per second of GIF (15: a 45 s mission plays in 3 s).
    dpi : int
        Resolution (the figure is 5 x 5 inches).

    Returns
    -------
    Path
        The GIF written.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Circle

    from turtlesim2d.trajectory import plot_trajectory

    traj = result.trajectory
    if traj.t is None or traj.theta is None or len(traj) < 2:
        raise InputError("animate needs a trajectory with time and heading (a mission's result)")
    if not (fps > 0 and speedup > 0):
        raise InputError(f"fps and speedup must be positive, got fps={fps!r}, speedup={speedup!r}")
    frame_dt = speedup / fps
    times = np.arange(traj.t[0], traj.t[-1] + frame_dt, frame_dt)
    idx = np.minimum(np.searchsorted(traj.t, times), len(traj) - 1)

    fig = _figure(figsize=(5.0, 5.0))
    ax = fig.add_subplot()
    plot_trajectory(np.empty((0, 2)), waypoints=result.waypoints, ax=ax)
    ax.minorticks_off()  # the seed's minor grid costs most of each frame's drawing time
    ax.grid(which="minor", visible=False)
    (trail,) = ax.plot([], [], lw=2, color="C0")
    body = Circle((0.0, 0.0), 0.105 * 1.5, fc="C1", ec="k", zorder=5)  # Burger radius, x1.5
    ax.add_patch(body)
    (nose,) = ax.plot([], [], color="k", lw=2, zorder=6)
    stamp = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize="small")
    ax.set_title(f"{_label(result)} ({result.profile.name})", fontsize="medium")

    def draw(k: int):
        i = idx[k]
        x, y, th = traj.x[i], traj.y[i], traj.theta[i]
        trail.set_data(traj.x[: i + 1], traj.y[: i + 1])
        body.center = (x, y)
        r = 0.3
        nose.set_data([x, x + r * math.cos(th)], [y, y + r * math.sin(th)])
        stamp.set_text(f"t = {traj.t[i]:5.1f} s")
        return trail, body, nose, stamp

    # Lay the figure out once: constrained layout on every frame would cost more than drawing.
    fig.canvas.draw()
    fig.set_layout_engine("none")
    anim = FuncAnimation(fig, draw, frames=len(times), blit=False)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    anim.save(path, writer=PillowWriter(fps=fps), dpi=dpi)
    return path


def build_figures(
    outdir: str | Path = "figures",
    *,
    gain_sets: Sequence[tuple[float, float]] = GAIN_SETS,
    profile: str = "gazebo",
    default_gains: tuple[float, float] = (2.0, 0.5),
    animation: bool = True,
) -> dict[str, Any]:
    """Run the missions and write every report figure, the metrics and the animation.

    Parameters
    ----------
    outdir : str or Path
        Directory for the files (created if needed).
    gain_sets : sequence of (Kp, Kd)
        Gain sets compared in the multi-gain figures and the table.
    profile : str
        Robot profile.
    default_gains : (Kp, Kd)
        The gain set of the single-trajectory, commands and animation figures.
    animation : bool
        Also write ``square.gif`` (a few seconds).

    Returns
    -------
    dict
        ``"files"``: every path written; ``"figures"``: name -> Figure; ``"results"``: the
        comparison missions; ``"main"``: the default-gain mission; ``"metrics"``: the rows;
        ``"table"``: the Markdown table.
    """
    from turtlesim2d.mission import run_mission

    outdir = Path(outdir)
    main = run_mission(kp=default_gains[0], kd=default_gains[1], profile=profile)
    results = run_gain_sets(gain_sets, profile=profile)
    rows = metrics(results)
    table = metrics_markdown(rows)
    figures = {
        "square_trajectory": figure_trajectory(main),
        "gains_trajectories": figure_gain_comparison(results),
        "heading_error": figure_heading_error(results),
        "commands": figure_commands(main),
        "stability_region": figure_stability_region(gain_sets),
    }
    files: list[Path] = []
    for name, fig in figures.items():
        files += save_figure(fig, name, outdir)
    md = outdir / "metrics.md"
    md.write_text(table, encoding="utf-8")
    files += [md, write_metrics_csv(rows, outdir / "metrics.csv")]
    if animation:
        files.append(animate(main, outdir / "square.gif"))
    return {
        "files": files,
        "figures": figures,
        "results": results,
        "main": main,
        "metrics": rows,
        "table": table,
    }


# ---------------------------------------------------------------------------------------------
# PDF: Markdown -> Typst -> PDF
# ---------------------------------------------------------------------------------------------

#: Typst preamble put after pandoc's template: A4 with 2 cm side margins (code lines of about
#: 90 characters fit), wide images shrink to the text width, narrow ones keep their size;
#: code and output blocks get a light background and a smaller font; table cells are never
#: hyphenated ("over-shoot"); a figure (an image or a table with its caption) never breaks
#: across pages, and its caption is the report's own "**Figure N.** ..." text.
_TYPST_PREAMBLE = r"""
#let fitimage(path) = layout(size => {
  let img = image(path)
  let (width,) = measure(img)
  if width > size.width { image(path, width: 100%) } else { img }
})
#show raw.where(block: true): it => block(fill: luma(245), inset: 6pt, radius: 2pt, width: 100%, it)
#show raw.where(block: true): set text(size: 0.8em)
#show table: set text(size: 0.9em, hyphenate: false)
#show table: set par(justify: false)
#show figure: set block(breakable: false)
#show figure.caption: it => align(left, it.body)
"""

_IMAGE_LINK = re.compile(r"(!\[[^\]]*\]\()([^)\s]+)((?:\s+\"[^\"]*\")?\))")
_TYPST_BOX_IMAGE = re.compile(r'#box\(image\("([^"]+)"\)\)')
_TYPST_FIGURE_IMAGE = re.compile(r'#figure\(image\("([^"]+)"\)')

#: A caption paragraph as the report writes it: "**Table 2.** ..." or "**Figure 1.** ...".
_CAPTION = re.compile(r"^\*\*(Table|Figure) \d+\.\*\*")
_IMAGE_ALONE = re.compile(r"^!\[[^\]]*\]\(([^)\s]+)\)$")


def _attach_captions(markdown: str) -> str:
    """Make each "**Table N.**" / "**Figure N.**" paragraph the caption of what precedes it.

    In the notebook a caption is its own paragraph right after its table or image; pandoc
    makes such a pair a Typst ``figure`` (a table caption as ``Table: ...``, an image's as
    its alt text), which never breaks across pages, so a caption stays with its table. Other
    images lose their alt text ("png"), so that they do not become captioned figures.
    """
    blocks = re.split(r"\n[ \t]*\n", markdown)
    out: list[str] = []
    for block in blocks:
        text = block.strip()
        prev = next((i for i in range(len(out) - 1, -1, -1) if out[i].strip()), None)
        last = out[prev].strip() if prev is not None else ""
        kind = _CAPTION.match(text)
        if kind and kind.group(1) == "Table" and last.startswith("|") and "\n" in last:
            out.append("Table: " + " ".join(text.split("\n")))
            continue
        if kind and kind.group(1) == "Figure" and _IMAGE_ALONE.match(last):
            caption = " ".join(text.split("\n")).replace("]", "\\]").replace("[", "\\[")
            out[prev] = f"![{caption}]({_IMAGE_ALONE.match(last).group(1)})"
            continue
        out.append(block)

    def plain(block: str) -> str:
        m = _IMAGE_ALONE.match(block.strip())
        return f"![]({m.group(1)})" if m and not block.lstrip().startswith("![**") else block

    return "\n\n".join(plain(b) for b in out)


def _local_images(markdown: str, search: Sequence[Path], dest: Path) -> str:
    """Copy every local image a Markdown text links to into ``dest`` and relink it there."""
    counter = 0

    def relink(m: re.Match[str]) -> str:
        nonlocal counter
        target = m.group(2)
        if re.match(r"^[a-z][a-z0-9+.-]*://", target, re.I) or target.startswith("data:"):
            return m.group(0)
        for base in search:
            src = (base / target).resolve() if not Path(target).is_absolute() else Path(target)
            if src.is_file():
                counter += 1
                name = f"img{counter:03d}{src.suffix}"
                if not (dest / name).exists():
                    shutil.copyfile(src, dest / name)
                return f"{m.group(1)}{name}{m.group(3)}"
        return m.group(0)

    return _IMAGE_LINK.sub(relink, markdown)


def markdown_to_pdf(
    markdown: str,
    *,
    images: dict[str, bytes] | None = None,
    search_path: Sequence[str | Path] = (),
    papersize: str = "a4",
    fontsize: str = "11pt",
    title: str | None = None,
) -> bytes:
    """Turn Markdown with ``$...$`` maths into a PDF: pandoc -> Typst -> ``typst.compile``.

    Parameters
    ----------
    markdown : str
        Pandoc Markdown (what nbconvert's Markdown exporter writes).
    images : dict of str to bytes, optional
        Image files the text links to by bare name (nbconvert's extracted outputs).
    search_path : sequence of path
        Directories where other relative image links are looked up (the notebook's folder).
    papersize : str
        Typst paper name, e.g. ``"a4"`` or ``"us-letter"``.
    fontsize : str
        Body font size.
    title : str, optional
        Document title metadata.

    Returns
    -------
    bytes
        The PDF.

    Raises
    ------
    InputError
        If pandoc or Typst reject the input (the message carries their error).
    """
    import pypandoc
    import typst

    with tempfile.TemporaryDirectory(prefix="turtlesim2d-pdf-") as tmp:
        tmpdir = Path(tmp)
        for name, data in (images or {}).items():
            target = tmpdir / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
        markdown = _local_images(markdown, [tmpdir, *map(Path, search_path)], tmpdir)
        markdown = _attach_captions(markdown)
        # --columns: wide pipe tables keep their natural column widths instead of wrapping
        # every header by the dash counts of the separator line.
        meta = tmpdir / "metadata.yaml"  # pandoc's Typst template takes the margin as a map
        meta.write_text("margin:\n  x: 2cm\n  y: 2.2cm\n", encoding="utf-8")
        args = ["--standalone", "--columns=10000", "-V", f"papersize={papersize}",
                "-V", f"fontsize={fontsize}", f"--metadata-file={meta}"]
        if title:
            args += ["-M", f"title={title}"]
        try:
            typ = pypandoc.convert_text(
                markdown, "typst", format="markdown+implicit_figures", extra_args=args
            )
        except RuntimeError as exc:
            raise InputError(f"pandoc could not convert the Markdown to Typst: {exc}") from exc
        typ = _TYPST_BOX_IMAGE.sub(r'#align(center, fitimage("\1"))', typ)
        typ = _TYPST_FIGURE_IMAGE.sub(r'#figure(fitimage("\1")', typ)
        # The preamble goes after the template's own definitions (before the first heading
        # or paragraph of the body): put it right after the "#show: doc => conf(" block.
        marker = typ.find("#show: doc => conf(")
        end = typ.find("\n)\n", marker) if marker >= 0 else -1
        if end >= 0:
            typ = typ[: end + 3] + _TYPST_PREAMBLE + typ[end + 3 :]
        else:
            typ = _TYPST_PREAMBLE + typ
        src = tmpdir / "report.typ"
        src.write_text(typ, encoding="utf-8")
        try:
            return typst.compile(str(src), root=str(tmpdir))
        except typst.TypstError as exc:
            raise InputError(f"Typst could not compile the report: {exc}") from exc


class TypstPDFExporter(Exporter):
    """nbconvert exporter: notebook -> Markdown -> Typst -> PDF, with pip packages only.

    Registered as ``typst_pdf`` (``jupyter nbconvert --to typst_pdf``; JupyterLab's
    *Save and Export Notebook As* menu). Cell tags: ``remove-input`` / ``hide-input`` drop
    the code and keep the output, ``remove-output`` the reverse, ``remove-cell`` both.
    The Markdown step is nbconvert's own :class:`~nbconvert.exporters.MarkdownExporter`,
    configured as below and then by the user's config.
    """

    export_from_notebook = "PDF via Typst"
    output_mimetype = "application/pdf"

    papersize = Unicode("a4", help="Typst paper size, e.g. a4 or us-letter.").tag(config=True)
    fontsize = Unicode("11pt", help="Body font size.").tag(config=True)

    @default("file_extension")
    def _file_extension_default(self) -> str:
        return ".pdf"

    def markdown_config(self) -> Config:
        """Return the Markdown step's config: tag removal on, outputs Typst can show.

        Returns
        -------
        traitlets.config.Config
            The kit's defaults, overridden by this exporter's own config.
        """
        c = Config(
            {
                "TagRemovePreprocessor": {
                    "enabled": True,
                    "remove_cell_tags": {"remove-cell"},
                    "remove_input_tags": {"remove-input", "hide-input"},
                    "remove_all_outputs_tags": {"remove-output"},
                },
                "NbConvertBase": {
                    "display_data_priority": [
                        "text/markdown",
                        "image/png",
                        "image/jpeg",
                        "text/latex",
                        "text/plain",
                    ]
                },
            }
        )
        c.merge(self.config)
        return c

    def from_notebook_node(self, nb: Any, resources: dict | None = None, **kw: Any):
        """Convert a notebook node to PDF bytes.

        Parameters
        ----------
        nb : nbformat.NotebookNode
            The notebook (its outputs are used as they are; nothing is executed).
        resources : dict, optional
            nbconvert resources; ``metadata.path`` is where relative image links are found.
        **kw
            Passed to the Markdown exporter.

        Returns
        -------
        (bytes, dict)
            The PDF and the resources (without the extracted outputs, so that the PDF is a
            single-file export).
        """
        nb_copy, resources = super().from_notebook_node(nb, resources, **kw)
        markdown, resources = MarkdownExporter(config=self.markdown_config()).from_notebook_node(
            nb_copy, resources=resources
        )
        search = []
        path = (resources.get("metadata") or {}).get("path")
        if path:
            search.append(Path(path))
        title = (nb_copy.get("metadata") or {}).get("title")
        pdf = markdown_to_pdf(
            markdown,
            images=resources.get("outputs") or {},
            search_path=search,
            papersize=self.papersize,
            fontsize=self.fontsize,
            title=title,
        )
        resources["output_extension"] = ".pdf"
        resources.pop("outputs", None)
        resources.pop("attachments", None)
        return pdf, resources


def execute_notebook(nb: Any, folder: str | Path, *, timeout: int = 600) -> Any:
    """Run a notebook top to bottom in a fresh kernel, in ``folder``, in place.

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The notebook; its outputs are replaced.
    folder : str or Path
        The kernel's working directory (relative paths in the notebook start there).
    timeout : int
        Per-cell time limit (s).

    Returns
    -------
    nbformat.NotebookNode
        The same notebook, run.

    Raises
    ------
    InputError
        When a cell fails: its exception and message, on one line. The kernel's own
        output (its start-up warnings, what its child processes print as it shuts down)
        is kept out of the caller's terminal.
    """
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError

    client = NotebookClient(nb, timeout=timeout, kernel_name="python3",
                            resources={"metadata": {"path": str(folder)}})
    with tempfile.TemporaryFile() as kernel_log:
        try:
            client.execute(stdout=kernel_log, stderr=kernel_log)
        except CellExecutionError as exc:
            raise InputError(f"the notebook failed: {_cell_error(exc)}") from None
    return nb


def _cell_error(exc: Exception) -> str:
    """Return the last line of a failed cell's traceback (the exception and its message)."""
    text = re.sub(r"\x1b\[[0-9;]*m", "", str(exc))
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    errors = [ln for ln in lines if re.match(r"^[A-Za-z_.]*(Error|Exception)\b", ln)]
    return (errors or lines or ["a cell failed"])[-1]


def export_pdf(
    notebook: str | Path,
    output: str | Path | None = None,
    *,
    execute: bool = False,
    timeout: int = 600,
) -> Path:
    """Export a notebook to PDF through Typst, optionally running it first.

    Parameters
    ----------
    notebook : str or Path
        The ``.ipynb`` file.
    output : str or Path, optional
        The PDF; next to the notebook with a ``.pdf`` suffix by default.
    execute : bool
        Run the notebook top to bottom first (in its own folder; the file is not changed).
    timeout : int
        Per-cell time limit when executing (s).

    Returns
    -------
    Path
        The PDF written.
    """
    import nbformat

    notebook = Path(notebook)
    if not notebook.is_file():
        raise InputError(f"notebook {notebook} not found: give the path of an .ipynb file")
    nb = nbformat.read(notebook, as_version=4)
    if execute:
        execute_notebook(nb, notebook.parent.resolve(), timeout=timeout)
    out = Path(output) if output is not None else notebook.with_suffix(".pdf")
    return write_pdf(nb, notebook.parent.resolve(), notebook.stem, out)


def write_pdf(nb: Any, folder: Path, name: str, out: Path) -> Path:
    """Export an (executed) notebook to ``out`` with :class:`TypstPDFExporter`.

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The notebook.
    folder : pathlib.Path
        Where its relative paths (figures) resolve.
    name : str
        The document's name.
    out : pathlib.Path
        The PDF to write (its folder is made).

    Returns
    -------
    pathlib.Path
        ``out``.
    """
    resources = {"metadata": {"path": str(folder), "name": name}}
    pdf, _ = TypstPDFExporter().from_notebook_node(nb, resources=resources)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_bytes(pdf)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: ``python -m turtlesim2d.report {figures,pdf} ...``.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments (``sys.argv[1:]`` by default).

    Returns
    -------
    int
        Exit status: 0, or 2 for bad input.
    """
    parser = argparse.ArgumentParser(
        prog="python -m turtlesim2d.report", description=(__doc__ or "").split("\n")[0]
    )
    sub = parser.add_subparsers(dest="command", required=True)
    p_fig = sub.add_parser("figures", help="write every report figure into a folder")
    p_fig.add_argument("--out", default="figures", help="output folder (default: figures)")
    p_fig.add_argument("--profile", default="gazebo", choices=["gazebo", "burger"])
    p_fig.add_argument("--no-animation", action="store_true", help="skip the GIF")
    p_pdf = sub.add_parser("pdf", help="export a notebook to PDF through Typst")
    p_pdf.add_argument("notebook")
    p_pdf.add_argument("-o", "--output", default=None, help="PDF path (default: next to it)")
    p_pdf.add_argument("--execute", action="store_true", help="run the notebook first")
    args = parser.parse_args(argv)

    import matplotlib

    matplotlib.use("Agg")
    try:
        if args.command == "figures":
            out = build_figures(args.out, profile=args.profile, animation=not args.no_animation)
            for f in out["files"]:
                print(f)
        else:
            print(export_pdf(args.notebook, args.output, execute=args.execute))
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

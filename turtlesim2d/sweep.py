"""Gain sweeps: the whole (Kp, Kd) plane of square missions, with the Jury boundary on top.

The rubric asks students to "discuss the results of different values of Kp and Kd"; a sweep
answers it for a whole grid at once. :func:`sweep` runs :func:`~turtlesim2d.batch.run_batch`
over a (Kp, Kd) grid and returns maps of mission time, worst vertex error (the autograder's
closest approach, the worst of the four vertices) and score; :meth:`SweepResult.plot` draws
them with the discrete stability boundary of the linear 10 Hz heading loop
(:func:`turtlesim2d.analysis.jury_region`) on top, so that the reader sees where the real,
nonlinear mission (wheel ramp, slip, saturation, the turn-then-drive logic) departs from
the linear analysis.

The command line is ``turtlesim2d sweep --kp START STOP N --kd START STOP N [-o FILE]``.

Examples
--------
>>> from turtlesim2d.sweep import sweep
>>> s = sweep(kp=(1.0, 5.0, 3), kd=(0.0, 1.0, 2), profile="burger")
>>> s.score.shape, bool(s.passed.all())
((2, 3), True)
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from turtlesim2d.analysis import SAMPLE_TIME, is_stable, jury_region
from turtlesim2d.batch import BatchResult, run_batch
from turtlesim2d.errors import InputError
from turtlesim2d.mission import DEFAULT_GAINS

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "DATA_SUFFIXES",
    "FIGURE_SUFFIXES",
    "ScriptRuns",
    "SweepResult",
    "grid_axis",
    "sweep",
    "sweep_script",
]

#: File endings :meth:`SweepResult.save` writes as data, and as a figure.
DATA_SUFFIXES = (".csv", ".json", ".npz")
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")

#: Sweeps with at least this many missions show a progress bar by default.
PROGRESS_FROM = 1000


def grid_axis(name: str, spec: Sequence[float]) -> np.ndarray:
    """Return ``numpy.linspace(start, stop, n)`` for a ``(start, stop, n)`` triple.

    Parameters
    ----------
    name : str
        The gain's name, for messages.
    spec : sequence of (float, float, int)
        Start, stop and number of points (``n >= 1``; ``n = 1`` gives ``[start]``).

    Returns
    -------
    numpy.ndarray
        The grid values.

    Raises
    ------
    InputError
        If ``spec`` is not three finite numbers with a whole ``n`` between 1 and 1000.

    Examples
    --------
    >>> grid_axis("kp", (0.0, 1.0, 3)).tolist()
    [0.0, 0.5, 1.0]
    """
    try:
        start, stop, n = spec
        start, stop, count = float(start), float(stop), float(n)
    except (TypeError, ValueError):
        raise InputError(
            f"--{name} takes three numbers START STOP N (e.g. 0.5 20 100), not {spec!r}"
        ) from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise InputError(f"--{name}: START and STOP must be finite, not {start} and {stop}")
    if not count.is_integer() or not 1 <= count <= 1000:
        raise InputError(f"--{name}: N must be a whole number from 1 to 1000, not {n!r}")
    return np.linspace(start, stop, int(count))


@dataclass(frozen=True, eq=False)
class SweepResult:
    """Maps over a (Kp, Kd) grid: rows follow Kd, columns follow Kp.

    Attributes
    ----------
    kp, kd : numpy.ndarray
        The grid axes (1/s).
    batch : BatchResult or ScriptRuns
        Every mission's outcome, in row-major order of the maps: the kit's missions
        (:func:`sweep`) or runs of a student's script (:func:`sweep_script`).
    wall_time : float
        Wall time of the sweep (s).
    """

    kp: np.ndarray
    kd: np.ndarray
    batch: BatchResult
    wall_time: float

    def _map(self, values: np.ndarray) -> np.ndarray:
        return np.asarray(values).reshape(self.kd.size, self.kp.size)

    @property
    def mission_time(self) -> np.ndarray:
        """Mission time (s); the time limit where the mission timed out."""
        return self._map(self.batch.mission_time)

    @property
    def worst_error(self) -> np.ndarray:
        """The grader's closest approach of the worst vertex (m)."""
        return self._map(self.batch.worst_error)

    @property
    def score(self) -> np.ndarray:
        """Autograded points (of 60)."""
        return self._map(self.batch.score)

    @property
    def vertices_reached(self) -> np.ndarray:
        """Vertices counted by the grader."""
        return self._map(self.batch.vertices_reached)

    @property
    def timed_out(self) -> np.ndarray:
        """True where the mission hit the time limit."""
        return self._map(self.batch.timed_out)

    @property
    def passed(self) -> np.ndarray:
        """True where every vertex counted and the mission ended on time."""
        return self._map(self.batch.passed)

    @property
    def stable(self) -> np.ndarray:
        """True where the linear 10 Hz heading loop is stable (the Jury conditions)."""
        KP, KD = np.meshgrid(self.kp, self.kd)
        return is_stable(KP, KD, SAMPLE_TIME)

    def summary(self) -> dict[str, Any]:
        """Return the sweep in a few numbers (JSON-ready).

        Returns
        -------
        dict
            Missions, how many passed, inside and outside the Jury region, the fastest
            passing gains, and the run's speed.
        """
        passed = self.passed
        stable = self.stable
        out: dict[str, Any] = {
            "missions": int(passed.size),
            "passed": int(passed.sum()),
            "timed_out": int(self.timed_out.sum()),
            "jury_stable": int(stable.sum()),
            "passed_inside_jury": int((passed & stable).sum()),
            "failed_inside_jury": int((~passed & stable).sum()),
            "passed_outside_jury": int((passed & ~stable).sum()),
            "fastest": None,
            "wall_time_s": self.wall_time,
            "missions_per_s": passed.size / self.wall_time if self.wall_time > 0 else None,
        }
        if passed.any():
            t = np.where(passed, self.mission_time, np.inf)
            r, c = np.unravel_index(int(np.argmin(t)), t.shape)
            out["fastest"] = {
                "kp": float(self.kp[c]),
                "kd": float(self.kd[r]),
                "mission_time": float(t[r, c]),
                "worst_error": float(self.worst_error[r, c]),
            }
        return out

    def to_dict(self) -> dict[str, Any]:
        """Return the axes, the maps (inf as None) and the summary, JSON-ready."""

        def grid(a: np.ndarray) -> list:
            a = np.asarray(a, dtype=float)
            return [[float(v) if math.isfinite(v) else None for v in row] for row in a]

        b = self.batch
        return {
            "kp": self.kp.tolist(),
            "kd": self.kd.tolist(),
            "rows": "kd",
            "columns": "kp",
            **self._settings(),
            "tolerance": b.tolerance,
            "maps": {
                "mission_time": grid(self.mission_time),
                "worst_error": grid(self.worst_error),
                "score": grid(self.score),
                "vertices_reached": self.vertices_reached.tolist(),
                "timed_out": self.timed_out.tolist(),
                "passed": self.passed.tolist(),
                "jury_stable": self.stable.tolist(),
            },
            "summary": self.summary(),
        }

    def _settings(self) -> dict[str, Any]:
        """Return what was flown: the profile, and the kit's Kv and speed cap or the script."""
        b = self.batch
        if isinstance(b, ScriptRuns):
            return b.settings()
        return {"profile": b.profile.name, "kv": float(b.kv[0]),
                "max_speed": float(b.max_speed[0])}

    def subject(self) -> str:
        """Return what was flown, in words (the figure's title starts with it)."""
        b = self.batch
        if isinstance(b, ScriptRuns):
            return b.subject()
        return (f"{len(b)} square missions, profile '{b.profile.name}', Kv={b.kv[0]:g}, "
                f"max speed {b.max_speed[0]:g} m/s")

    def save(self, path: str | Path) -> Path:
        """Write the sweep to a file chosen by its ending.

        Parameters
        ----------
        path : str or Path
            ``.csv`` (one row a mission: kp, kd, mission_time, worst_error, score,
            vertices_reached, timed_out, jury_stable), ``.json`` (:meth:`to_dict`), ``.npz``
            (the arrays) or ``.png`` / ``.pdf`` / ``.svg`` (:meth:`plot`).

        Returns
        -------
        Path
            The file written.

        Raises
        ------
        InputError
            For another ending.
        """
        out = Path(path)
        suffix = out.suffix.lower()
        if suffix not in DATA_SUFFIXES + FIGURE_SUFFIXES:
            raise InputError(
                f"{path}: write a sweep to a file ending in "
                f"{', '.join(DATA_SUFFIXES + FIGURE_SUFFIXES)}"
            )
        out.parent.mkdir(parents=True, exist_ok=True)
        if suffix in FIGURE_SUFFIXES:
            import matplotlib.pyplot as plt

            fig = self.plot()
            fig.savefig(out, dpi=130, bbox_inches="tight")
            plt.close(fig)
        elif suffix == ".json":
            out.write_text(json.dumps(self.to_dict(), indent=1, allow_nan=False) + "\n")
        elif suffix == ".npz":
            np.savez_compressed(
                out,
                kp=self.kp,
                kd=self.kd,
                mission_time=self.mission_time,
                worst_error=self.worst_error,
                score=self.score,
                vertices_reached=self.vertices_reached,
                timed_out=self.timed_out,
                jury_stable=self.stable,
            )
        else:
            KP, KD = np.meshgrid(self.kp, self.kd)
            table = np.column_stack(
                [
                    KP.ravel(),
                    KD.ravel(),
                    self.mission_time.ravel(),
                    self.worst_error.ravel(),
                    self.score.ravel(),
                    self.vertices_reached.ravel(),
                    self.timed_out.ravel(),
                    self.stable.ravel(),
                ]
            )
            np.savetxt(
                out,
                table,
                delimiter=",",
                fmt=["%.6g", "%.6g", "%.1f", "%.6f", "%.1f", "%d", "%d", "%d"],
                header="kp,kd,mission_time,worst_error,score,vertices_reached,timed_out,"
                "jury_stable",
                comments="",
            )
        return out

    def plot(self, *, mark: Sequence[tuple[float, float]] | None = None) -> Figure:
        """Draw the three maps with the Jury boundary of the linear loop on top.

        Parameters
        ----------
        mark : sequence of (Kp, Kd), optional
            Gain sets to mark (default: the kit's default gains, or a script's own defaults,
            if inside the grid).

        Returns
        -------
        matplotlib.figure.Figure
            One panel each for mission time, worst vertex error and score.
        """
        import matplotlib.pyplot as plt
        from matplotlib.colors import BoundaryNorm, LogNorm

        fig, axes = plt.subplots(1, 3, figsize=(15, 4.4), sharey=True, layout="constrained")
        b = self.batch
        limit = float(np.max(b.mission_time)) if b.timed_out.any() else None
        err = np.clip(self.worst_error, 1e-3, 10.0)
        panels = [
            ("mission time (s)", self.mission_time, {"cmap": "viridis_r"}),
            (
                "worst vertex error (m)",
                err,
                {"cmap": "magma_r", "norm": LogNorm(vmin=1e-3, vmax=10.0)},
            ),
            (
                "score (of 60)",
                self.score,
                {
                    "cmap": "RdYlGn",
                    "norm": BoundaryNorm([-0.1, 9.9, 22.4, 34.9, 47.4, 59.9, 60.1], 256),
                },
            ),
        ]
        corners = jury_region(SAMPLE_TIME)
        if mark is None:
            own = b.defaults if isinstance(b, ScriptRuns) else None
            mark = [own or (DEFAULT_GAINS.kp, DEFAULT_GAINS.kd)]
        for ax, (title, data, style) in zip(axes, panels, strict=True):
            mesh = ax.pcolormesh(self.kp, self.kd, data, shading="nearest", **style)
            cbar = fig.colorbar(mesh, ax=ax, shrink=0.9)
            if title.startswith("score"):  # the rubric's steps, not the bins' edges
                cbar.set_ticks([0, 12.5, 25, 37.5, 50, 60])
            if title.startswith("worst"):
                cbar.ax.axhline(b.tolerance, color="w", lw=2)
                cbar.ax.axhline(b.tolerance, color="k", lw=0.8)
            if title.startswith("mission") and limit is not None:
                ax.contour(
                    self.kp, self.kd, self.timed_out, levels=[0.5], colors="w", linewidths=0.8
                )
            ax.fill(
                corners[:, 0],
                corners[:, 1],
                fill=False,
                ec="k",
                lw=1.6,
                ls="--",
                label="Jury boundary (linear loop)",
            )
            for kp_m, kd_m in mark:
                if (
                    self.kp.min() <= kp_m <= self.kp.max()
                    and self.kd.min() <= kd_m <= self.kd.max()
                ):
                    ax.plot(kp_m, kd_m, "o", mfc="w", mec="k", ms=6)
            ax.set_xlim(*_limits(self.kp))
            ax.set_ylim(*_limits(self.kd))
            ax.set_xlabel("Kp (1/s)")
            ax.set_title(title)
        axes[0].set_ylabel("Kd (per tick)")
        # below the maps: on a panel it would hide the cells under it
        fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center",
                   fontsize="small", frameon=False)
        s = self.summary()
        fig.suptitle(
            f"{self.subject()}: {s['passed']} pass, "
            f"{s['timed_out']} time out ({limit or 240:g} s)"
        )
        return fig


def _limits(axis: np.ndarray) -> tuple[float, float]:
    """Return an axis' plot limits: its ends, or half a unit around a single value."""
    lo, hi = float(axis.min()), float(axis.max())
    return (lo - 0.5, hi + 0.5) if lo == hi else (lo, hi)


def sweep(
    kp: Sequence[float] | np.ndarray = (0.5, 20.0, 40),
    kd: Sequence[float] | np.ndarray = (-2.0, 8.0, 40),
    *,
    kv: float = DEFAULT_GAINS.kv,
    max_speed: float = DEFAULT_GAINS.max_speed,
    profile: str = "gazebo",
    workers: int | None = None,
    progress: bool | None = None,
    **options: object,
) -> SweepResult:
    """Fly the square for every (Kp, Kd) of a grid and map the outcome.

    Parameters
    ----------
    kp, kd : (start, stop, n) or array_like
        The grid axes: a ``(start, stop, n)`` triple for ``numpy.linspace``, or the values.
    kv : float, optional
        Distance P gain (m/s per m).
    max_speed : float, optional
        Speed cap (m/s).
    profile : str, optional
        ``"gazebo"`` (default) or ``"burger"``.
    workers : int, optional
        Threads (default: one per core).
    progress : bool, optional
        Show a tqdm bar (default: for 1000 missions or more).
    **options
        Passed to :func:`~turtlesim2d.batch.run_batch` (e.g. ``faults``, ``time_limit``, profile
        options such as ``traction_limit``).

    Returns
    -------
    SweepResult
        The maps, the missions and the wall time.

    Raises
    ------
    InputError
        For a bad grid or option.
    """
    import time

    kp_axis = _axis("kp", kp)
    kd_axis = _axis("kd", kd)
    KP, KD = np.meshgrid(kp_axis, kd_axis)
    n = KP.size
    if progress is None:
        progress = n >= PROGRESS_FROM
    start = time.perf_counter()
    result = run_batch(
        KP,
        KD,
        kv=kv,
        max_speed=max_speed,
        profile=profile,
        workers=workers,
        progress=bool(progress),
        **options,
    )
    return SweepResult(kp=kp_axis, kd=kd_axis, batch=result, wall_time=time.perf_counter() - start)


def _axis(name: str, spec: Sequence[float] | np.ndarray) -> np.ndarray:
    arr = np.asarray(spec, dtype=object)
    if arr.ndim == 1 and arr.size == 3 and not isinstance(spec, np.ndarray):
        return grid_axis(name, spec)
    try:
        values = np.asarray(spec, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError(f"{name} must be (start, stop, n) or a list of numbers") from None
    if values.size == 0 or not np.all(np.isfinite(values)):
        raise InputError(f"{name} must hold at least one finite number")
    return values


# ---------------------------------------------------------------------------------------------
# A student's own script over a grid
# ---------------------------------------------------------------------------------------------

#: A script sweep's default grid: 5 x 5 around the seed's usual gains (a few seconds a row).
SCRIPT_KP = (1.0, 9.0, 5)
SCRIPT_KD = (0.0, 2.0, 5)


@dataclass(frozen=True, eq=False)
class ScriptRuns:
    """Runs of a student's script over a gain grid: the fields a sweep's maps read.

    It stands where :class:`~turtlesim2d.batch.BatchResult` stands for the kit's missions, with
    each run's whole :class:`~turtlesim2d.runtime.ScriptResult` kept.

    Attributes
    ----------
    script : Path
        The script.
    parameters : GainParameters
        Where it reads ``~kp`` and ``~kd`` (:func:`turtlesim2d.source.gain_parameters`).
    kp, kd : numpy.ndarray
        The gains of each run, shape (N,).
    results : tuple of ScriptResult
        Each run, graded as ``turtlesim2d grade`` grades it.
    profile : Profile
        The robot profile.
    stats : dict
        Wall time and workers.
    tolerance : float
        The grader's tolerance (m).
    """

    script: Path
    parameters: Any
    kp: np.ndarray
    kd: np.ndarray
    results: tuple[Any, ...]
    profile: Any
    stats: dict[str, Any]
    tolerance: float = 0.1

    def __len__(self) -> int:
        return len(self.results)

    def _each(self, get: Any, dtype: Any = float) -> np.ndarray:
        return np.array([get(r) for r in self.results], dtype=dtype)

    @property
    def mission_time(self) -> np.ndarray:
        """Simulated time of each run (s)."""
        return self._each(lambda r: r.mission_time)

    @property
    def timed_out(self) -> np.ndarray:
        """True where the script was still running at the time limit."""
        return self._each(lambda r: r.timed_out, bool)

    @property
    def exited(self) -> np.ndarray:
        """True where it ended by itself with status 0 in time."""
        return self._each(lambda r: r.exited, bool)

    @property
    def vertex_reached(self) -> np.ndarray:
        """Shape (N, M): the grader's verdict per vertex."""
        return self._each(lambda r: [v.reached for v in r.grade.vertices], bool)

    @property
    def vertex_distance(self) -> np.ndarray:
        """Shape (N, M): the grader's closest approach per vertex (m; inf: never searched)."""
        return self._each(lambda r: [v.min_distance for v in r.grade.vertices])

    @property
    def vertices_reached(self) -> np.ndarray:
        """Vertices the grader counted, per run."""
        return self._each(lambda r: r.grade.vertices_reached, int)

    @property
    def score(self) -> np.ndarray:
        """Autograded points per run (vertices, and on time with a clean exit)."""
        return self._each(lambda r: r.grade.score)

    @property
    def max_score(self) -> float:
        """Points available (60 for the square)."""
        return float(self.results[0].grade.max_score)

    @property
    def worst_error(self) -> np.ndarray:
        """The largest of the closest approaches over the vertices, per run (m)."""
        return self.vertex_distance.max(axis=1)

    @property
    def passed(self) -> np.ndarray:
        """True where the run earned every autograded point."""
        return self.score >= self.max_score

    @property
    def defaults(self) -> tuple[float, float] | None:
        """The script's own default (Kp, Kd), when its source spells them as numbers."""
        return self.parameters.defaults

    def settings(self) -> dict[str, Any]:
        """Return what was run: the script, its parameters and the profile (JSON-ready)."""
        p = self.parameters
        return {"profile": self.profile.name, "script": str(self.script),
                "parameters": {"kp": p.kp.name, "kd": p.kd.name}}

    def subject(self) -> str:
        """Return what was run, in words."""
        p = self.parameters
        return (f"{len(self)} runs of {self.script.name} (its own controller, "
                f"_{p.kp.name[1:]}:=Kp _{p.kd.name[1:]}:=Kd), profile '{self.profile.name}'")


def _probes(n_kp: int, n_kd: int) -> list[int]:
    """Grid cells run first: a corner, its Kp neighbour and its Kd neighbour."""
    cells = [0]
    if n_kp > 1:
        cells.append(1)
    if n_kd > 1:
        cells.append(n_kp)
    return cells


def _check_gains_matter(name: str, params: Any, results: list[Any], kp: np.ndarray,
                        kd: np.ndarray) -> None:
    """Refuse a script whose commands do not change with the gains it reads (one line)."""
    first = results[0]
    if not any(len(r.command_log) for r in results if r is not None):
        why = first.problem or "it sent no cmd_vel"
        raise InputError(f"{name} drove nowhere at Kp={kp[0]:g}, Kd={kd[0]:g} ({why}): "
                         f"grade it first (turtlesim2d grade {name})")
    n_kp = kp.size
    pairs = [("Kp", params.kp, 1, kp[0], kp[1] if n_kp > 1 else None),
             ("Kd", params.kd, n_kp, kd[0], kd[1] if kd.size > 1 else None)]
    for gain, param, cell, a, b in pairs:
        if b is None:
            continue
        if np.array_equal(first.command_log, results[cell].command_log):
            raise InputError(
                f"{name} reads {param.name} (line {param.line}) but its commands did not "
                f"change when {gain} went from {a:g} to {b:g}: its controller does not use the "
                f"value it reads (give the value to the controller, e.g. "
                f"Controller(P=Kp, D=Kd))")


def sweep_script(
    path: str | Path,
    kp: Sequence[float] | np.ndarray = SCRIPT_KP,
    kd: Sequence[float] | np.ndarray = SCRIPT_KD,
    *,
    profile: str = "gazebo",
    workers: int | None = None,
    progress: bool | None = None,
    check: bool = True,
    **grade_options: Any,
) -> SweepResult:
    """Run a student's own script for every (Kp, Kd) of a grid and map the outcome.

    The script must read its heading gains as private parameters
    (``rospy.get_param("~kp", ...)``, ``("~kd", ...)``): each run is
    :func:`turtlesim2d.runtime.grade_script` with ``args=["_kp:=Kp", "_kd:=Kd"]``, in its own
    box, ``workers`` at a time (each on its own CPU). Whether it reads them is decided from its
    source (:func:`turtlesim2d.source.gain_parameters`: at once, naming the line); whether
    they reach its controller by running it: a corner of the grid and its two neighbours run
    first, and the sweep stops there unless the commands change with each gain.

    Parameters
    ----------
    path : str or Path
        The student's ``closed_loop.py``.
    kp, kd : (start, stop, n) or array_like
        The grid axes (default 1..9 and 0..2, five values each).
    profile : str, optional
        ``"gazebo"`` (default) or ``"burger"``.
    workers : int, optional
        Runs at once (default: one per core).
    progress : bool, optional
        Show a tqdm bar on stderr (default: for 10 runs or more).
    check : bool, optional
        Refuse a script whose commands do not change with a gain (default True).
    **grade_options
        Passed to :func:`turtlesim2d.runtime.grade_script` (``time_limit``, ``limits``,
        profile options); not ``args``, ``ros``, ``faults`` or ``outdir``.

    Returns
    -------
    SweepResult
        The maps (``batch`` is a :class:`ScriptRuns`), drawn as the kit's sweep draws them.

    Raises
    ------
    InputError
        If the script does not read ``~kp`` and ``~kd``, its commands do not change with
        them, or an option is bad (one line each, naming what to do).
    """
    import time
    from concurrent.futures import ThreadPoolExecutor

    from turtlesim2d.model import get_profile
    from turtlesim2d.runtime import grade_script
    from turtlesim2d.source import gain_parameters

    script = Path(path)
    if not script.is_file() or script.suffix != ".py":
        raise InputError(f"{script}: no such script; give the path of a closed_loop.py")
    for bad in sorted({"args", "ros", "faults", "outdir"} & set(grade_options)):
        raise InputError(f"sweep_script sets {bad!r} itself (in-process, _kp:=Kp _kd:=Kd)")
    params = gain_parameters(script)
    problem = params.problem()
    if problem:
        raise InputError(problem)
    kp_axis, kd_axis = _axis("kp", kp), _axis("kd", kd)
    KP, KD = (a.ravel() for a in np.meshgrid(kp_axis, kd_axis))
    n = KP.size
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise InputError(f"workers must be a whole number >= 1, not {workers!r}")
    workers = workers or os.cpu_count() or 1
    prof = get_profile(profile)

    def run(i: int) -> Any:
        return grade_script(script, profile=profile, args=params.args(KP[i], KD[i]),
                            **grade_options)

    start = time.perf_counter()
    results: list[Any] = [None] * n
    with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="turtlesim2d-sweep") as pool:
        probes = _probes(kp_axis.size, kd_axis.size)
        for i, r in zip(probes, pool.map(run, probes), strict=True):
            results[i] = r
        if check:
            _check_gains_matter(script.name, params, results, kp_axis, kd_axis)
        rest = [i for i in range(n) if results[i] is None]
        bar = _bar(len(rest), n, progress)
        for i, r in zip(rest, pool.map(run, rest), strict=True):
            results[i] = r
            if bar is not None:
                bar.update(1)
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - start
    runs = ScriptRuns(script=script.resolve(), parameters=params, kp=KP, kd=KD,
                      results=tuple(results), profile=prof,
                      stats={"wall_time_s": wall, "workers": min(workers, n)},
                      tolerance=results[0].grade.tolerance)
    return SweepResult(kp=kp_axis, kd=kd_axis, batch=runs, wall_time=wall)


def _bar(rest: int, total: int, progress: bool | None) -> Any:
    """Return a tqdm bar on stderr for the runs after the probes, or None."""
    if not (progress if progress is not None else total >= 10) or rest == 0:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=total - rest, unit="run", desc="sweep --script")

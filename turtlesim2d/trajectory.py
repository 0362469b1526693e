"""Trajectories: ``trajectory.csv`` in the seed's format, read back, and the seed's plot.

The seed's ``closed_loop.py`` saves its log with
``np.savetxt('trajectory.csv', np.array(self.trajectory), fmt='%f', delimiter=',')``:
one ``x,y`` row per sample, no header, no time. Its odometry callback appends one sample
per 100 odometry messages (the 100th, 200th, ... message), which at Gazebo's 30 Hz is one
point every ~3.3 s: too sparse to judge a 0.1 m tolerance (see :mod:`turtlesim2d.grading`).

:func:`save_csv` writes that format exactly (``columns="xy"``) or a full-rate file with a
header (``columns="full"``: ``t,x,y,theta,v,omega``). :func:`load_csv` reads both, and any
CSV whose optional header names its columns. :func:`plot_trajectory` draws the figure of
the seed's ``visualize.py`` plus the waypoints and their tolerance circles.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from turtlesim2d.assignment import SQUARE, TOLERANCE
from turtlesim2d.errors import InputError

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = [
    "COLUMNS",
    "Trajectory",
    "as_trajectory",
    "load_csv",
    "plot_trajectory",
    "save_csv",
]

#: Column names of a full trajectory file, in the order :func:`save_csv` writes them.
COLUMNS: tuple[str, ...] = ("t", "x", "y", "theta", "v", "omega")

#: Header names :func:`load_csv` accepts (case-insensitive), mapped to :data:`COLUMNS`.
_ALIASES: dict[str, str] = {
    "t": "t",
    "time": "t",
    "x": "x",
    "y": "y",
    "theta": "theta",
    "yaw": "theta",
    "phi": "theta",
    "v": "v",
    "omega": "omega",
    "w": "omega",
}

#: Number format of the ``"full"`` files: more digits than the seed's ``%f``.
_FULL_FMT = "%.9f"


def _column(name: str, value: ArrayLike | None, n: int | None) -> np.ndarray | None:
    """Return a read-only float copy of one trajectory column, validated."""
    if value is None:
        return None
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"trajectory column {name!r} is not numeric ({exc}); pass an array of floats"
        ) from exc
    if arr.ndim != 1:
        raise InputError(
            f"trajectory column {name!r} has shape {arr.shape}; it must be 1-D, one value a sample"
        )
    if n is not None and arr.shape[0] != n:
        raise InputError(
            f"trajectory column {name!r} has {arr.shape[0]} values but x has {n}; "
            "every column must have one value a sample"
        )
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise InputError(
            f"trajectory column {name!r} holds a non-finite value ({arr[bad[0]]}) at sample "
            f"{bad[0]} (0-based); remove or repair that sample"
        )
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A robot's path in the odometry frame, one sample per row.

    Parameters
    ----------
    x, y : numpy.ndarray
        Position (m), shape ``(N,)``; ``N`` may be 0.
    t : numpy.ndarray or None
        Time (s, simulation time), non-decreasing; None when the source had no time
        column (the seed's ``x,y`` file).
    theta : numpy.ndarray or None
        Yaw (rad, REP 103: counter-clockwise from x).
    v : numpy.ndarray or None
        Linear velocity (m/s).
    omega : numpy.ndarray or None
        Angular velocity (rad/s).

    Raises
    ------
    InputError
        If a column is not 1-D, the lengths differ, a value is NaN or infinite, or the time
        decreases.

    Notes
    -----
    The arrays are stored as read-only float copies. Equality is identity (``eq=False``):
    compare the arrays themselves to compare two trajectories.
    """

    x: np.ndarray
    y: np.ndarray
    t: np.ndarray | None = None
    theta: np.ndarray | None = None
    v: np.ndarray | None = None
    omega: np.ndarray | None = None

    def __post_init__(self) -> None:
        x = _column("x", self.x, None)
        assert x is not None  # x is required; the assert narrows the type
        n = x.shape[0]
        object.__setattr__(self, "x", x)
        for name in ("y", "t", "theta", "v", "omega"):
            object.__setattr__(self, name, _column(name, getattr(self, name), n))
        if self.t is not None and n > 1:
            back = np.flatnonzero(np.diff(self.t) < 0)
            if back.size:
                k = int(back[0]) + 1
                raise InputError(
                    f"trajectory time decreases at sample {k} (0-based): t={self.t[k]} s "
                    f"after t={self.t[k - 1]} s; samples must be in time order"
                )

    def __len__(self) -> int:
        return int(self.x.shape[0])

    @property
    def xy(self) -> np.ndarray:
        """Positions as an ``(N, 2)`` array of ``[x, y]`` rows (m)."""
        return np.column_stack((self.x, self.y))

    @property
    def duration(self) -> float | None:
        """Time from the first to the last sample (s); None without a time column or samples."""
        if self.t is None or len(self) == 0:
            return None
        return float(self.t[-1] - self.t[0])

    @property
    def columns(self) -> tuple[str, ...]:
        """Names of the columns this trajectory holds, in :data:`COLUMNS` order."""
        return tuple(name for name in COLUMNS if getattr(self, name) is not None)

    def sparse(self, every: int = 100) -> Trajectory:
        """Return what the seed's template would have logged from this full-rate trajectory.

        The seed's odometry callback counts messages and appends the pose when the counter
        reaches ``every`` (100), then resets it: it logs the 100th, 200th, ... message, i.e.
        the 0-based samples ``every - 1``, ``2 * every - 1``, ...

        Parameters
        ----------
        every : int
            Log one sample per ``every`` odometry messages (the seed: 100).

        Returns
        -------
        Trajectory
            The logged samples, with every column this trajectory has. Fewer than
            ``every`` samples give an empty trajectory (the seed then writes an empty file).

        Raises
        ------
        InputError
            If ``every`` is not a positive integer.
        """
        if isinstance(every, bool) or not isinstance(every, int | np.integer) or every < 1:
            raise InputError(f"sparse(every={every!r}): every must be a positive integer")
        sl = slice(int(every) - 1, None, int(every))
        return Trajectory(
            **{name: getattr(self, name)[sl] for name in COLUMNS if getattr(self, name) is not None}
        )


def as_trajectory(data: Trajectory | ArrayLike) -> Trajectory:
    """Return ``data`` as a :class:`Trajectory`.

    Parameters
    ----------
    data : Trajectory or array_like
        A trajectory, or an array of shape ``(N, 2)`` (``x, y`` rows, the seed's log) or
        ``(N, 3)`` (``t, x, y`` rows), the same column rule as a header-less CSV.

    Returns
    -------
    Trajectory
        ``data`` itself when it is already a trajectory.

    Raises
    ------
    InputError
        If the array does not have 2 or 3 columns or holds a non-finite value.
    """
    if isinstance(data, Trajectory):
        return data
    try:
        arr = np.asarray(data, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"cannot read a trajectory from {type(data).__name__} ({exc}); pass a Trajectory or "
            "an (N, 2) array of x, y rows"
        ) from exc
    if arr.ndim == 2 and arr.shape[0] == 0:
        return Trajectory(x=np.zeros(0), y=np.zeros(0))
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise InputError(
            f"a trajectory array must have shape (N, 2) for x, y or (N, 3) for t, x, y; "
            f"got shape {arr.shape}"
        )
    if arr.shape[1] == 2:
        return Trajectory(x=arr[:, 0], y=arr[:, 1])
    return Trajectory(t=arr[:, 0], x=arr[:, 1], y=arr[:, 2])


def save_csv(
    path: str | Path,
    trajectory: Trajectory | ArrayLike,
    *,
    columns: Literal["xy", "full"] = "xy",
) -> Path:
    """Write a trajectory to a CSV file.

    Parameters
    ----------
    path : str or pathlib.Path
        File to write (overwritten).
    trajectory : Trajectory or array_like
        The samples (see :func:`as_trajectory`).
    columns : {"xy", "full"}
        ``"xy"``: exactly what the seed writes, ``np.savetxt(path, xy, fmt='%f',
        delimiter=',')``: no header, ``x,y`` with 6 decimals (an empty trajectory gives an
        empty file, as in the seed). ``"full"``: a header line ``t,x,y,theta,v,omega``
        (columns the trajectory lacks are left out) and 9 decimals.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    InputError
        If ``columns`` is neither ``"xy"`` nor ``"full"``, or the file cannot be written.
    """
    traj = as_trajectory(trajectory)
    out = Path(path)
    try:
        if columns == "xy":
            np.savetxt(out, traj.xy, fmt="%f", delimiter=",")
        elif columns == "full":
            names = traj.columns
            data = np.column_stack([getattr(traj, name) for name in names])
            np.savetxt(
                out, data, fmt=_FULL_FMT, delimiter=",", header=",".join(names), comments=""
            )
        else:
            raise InputError(f"save_csv(columns={columns!r}): use 'xy' (the seed's) or 'full'")
    except OSError as exc:
        raise InputError(f"{out}: cannot write the trajectory ({exc.strerror or exc})") from exc
    return out


def _header_names(fields: list[str]) -> list[str] | None:
    """Return the canonical column names if ``fields`` is a header of known names, else None."""
    names = [f.strip().lower() for f in fields]
    if names and all(name in _ALIASES for name in names):
        return [_ALIASES[name] for name in names]
    return None


def _is_number(text: str) -> bool:
    """Return True if ``text`` parses as a float (NaN and inf included)."""
    try:
        float(text)
    except ValueError:
        return False
    return True


_FORMAT_HINT = (
    "a trajectory file holds one sample a line, x,y as the seed's np.savetxt writes them, "
    "optionally t,x,y or a header line naming the columns (t, x, y, theta, v, omega)"
)


def load_csv(path: str | Path) -> Trajectory:
    """Read a trajectory CSV: the seed's ``x,y`` file, or one with a header or a time column.

    Parameters
    ----------
    path : str or pathlib.Path
        The file. Accepted layouts:

        * the seed's: ``x,y`` rows, no header (sparse or full-rate);
        * three columns without header: ``t,x,y``;
        * a first line naming the columns, in any order, among ``t, x, y, theta, v, omega``
          (case-insensitive; ``time``, ``yaw``/``phi`` and ``w`` are accepted as aliases);
          ``x`` and ``y`` are required. A header behind ``#`` (``np.savetxt``'s default
          ``header=``) counts too.

        Blank lines and other lines starting with ``#`` are skipped, as ``np.loadtxt`` does.

    Returns
    -------
    Trajectory
        The samples; ``t`` (and ``theta``, ``v``, ``omega``) only when the file has them.

    Raises
    ------
    InputError
        If the file is missing or unreadable, is empty, or a line is malformed: a value that
        is not a number, an empty value, NaN or infinity, the wrong number of values, an
        unknown header name, or a time earlier than the line before. The message names the
        file and the 1-based line.
    """
    p = Path(path)
    try:
        with p.open(newline="", encoding="utf-8-sig") as fh:
            rows = [(i, row) for i, row in enumerate(csv.reader(fh), start=1)]
    except FileNotFoundError as exc:
        raise InputError(
            f"{p}: no such file; check the path (the seed's closed_loop.py writes trajectory.csv "
            "in the directory it was started from)"
        ) from exc
    except IsADirectoryError as exc:
        raise InputError(f"{p}: is a directory, not a trajectory CSV file") from exc
    except UnicodeDecodeError as exc:
        raise InputError(
            f"{p}: line {_line_of_byte(p, exc.start)}: not UTF-8 text; {_FORMAT_HINT}"
        ) from exc
    except csv.Error as exc:
        raise InputError(f"{p}: not a readable CSV file ({exc}); {_FORMAT_HINT}") from exc
    except OSError as exc:
        raise InputError(f"{p}: cannot read ({exc.strerror or exc})") from exc

    names: list[str] | None = None
    header_line = 0
    data: list[list[float]] = []
    width = 0
    for lineno, row in rows:
        if not row or all(not f.strip() for f in row):
            continue
        first = row[0].lstrip()
        if first.startswith("#"):
            if names is None and not data:
                candidate = _header_names([first[1:], *row[1:]])
                if candidate is not None:
                    names, header_line = candidate, lineno
            continue
        if names is None and not data and not all(_is_number(f) for f in row if f.strip()):
            names = _header_names(row)
            if names is None:
                unknown = [f.strip() for f in row if f.strip().lower() not in _ALIASES]
                bad = next(f for f in row if not _is_number(f))
                if any(_is_number(f) for f in row):
                    raise InputError(
                        f"{p}: line {lineno}: {bad.strip()!r} is not a number; {_FORMAT_HINT}"
                    )
                raise InputError(
                    f"{p}: line {lineno}: neither numbers nor a header: unknown column "
                    f"name(s) {', '.join(map(repr, unknown))}; a header names the columns "
                    f"among {', '.join(COLUMNS)}"
                )
            header_line = lineno
            continue
        if names is not None and not width:
            dup = sorted({n for n in names if names.count(n) > 1})
            if dup:
                raise InputError(
                    f"{p}: line {header_line}: column {dup[0]!r} appears twice in the header"
                )
            if "x" not in names or "y" not in names:
                raise InputError(
                    f"{p}: line {header_line}: the header must name an x and a y column; "
                    f"it names {', '.join(names)}"
                )
            width = len(names)
        if not width:
            width = len(row)
            if width not in (2, 3):
                raise InputError(
                    f"{p}: line {lineno}: {width} values; without a header line a trajectory "
                    "file has 2 columns (x,y, the seed's) or 3 (t,x,y); add a header such as "
                    "'t,x,y,theta' to name more columns"
                )
            names = ["x", "y"] if width == 2 else ["t", "x", "y"]
        if len(row) != width:
            raise InputError(
                f"{p}: line {lineno}: {len(row)} values, expected {width} "
                f"({','.join(names)}) like the first sample line"
            )
        values: list[float] = []
        for col, (name, field) in enumerate(zip(names, row, strict=True), start=1):
            text = field.strip()
            if not text:
                raise InputError(f"{p}: line {lineno}: column {col} ({name}) is empty")
            try:
                value = float(text)
            except ValueError as exc:
                raise InputError(
                    f"{p}: line {lineno}: column {col} ({name}): {text!r} is not a number; "
                    f"{_FORMAT_HINT}"
                ) from exc
            if not math.isfinite(value):
                raise InputError(
                    f"{p}: line {lineno}: column {col} ({name}) is {text!r}, not a finite "
                    "number; remove or repair that sample"
                )
            values.append(value)
        if data and "t" in names:
            k = names.index("t")
            if values[k] < data[-1][k]:
                raise InputError(
                    f"{p}: line {lineno}: time {values[k]:g} s is earlier than the previous "
                    f"sample's {data[-1][k]:g} s; samples must be in time order"
                )
        data.append(values)

    if not data:
        where = f"line {header_line + 1}" if header_line else "line 1"
        what = "no sample after the header" if header_line else "the file is empty: no samples"
        raise InputError(
            f"{p}: {where}: {what}; the seed's closed_loop.py writes an empty trajectory.csv when "
            "fewer than 100 odometry messages arrived (the script ended within ~3 s, or odom "
            "was never published)"
        )
    assert names is not None  # set by the header or the first sample line
    arr = np.array(data, dtype=float)
    return Trajectory(**{name: arr[:, k] for k, name in enumerate(names)})


def _line_of_byte(path: Path, offset: int) -> int:
    """Return the 1-based line holding byte ``offset`` of ``path`` (for decode errors)."""
    try:
        return path.read_bytes()[:offset].count(b"\n") + 1
    except OSError:
        return 1


def plot_trajectory(
    trajectory: Trajectory | ArrayLike,
    *,
    waypoints: ArrayLike = SQUARE,
    tolerance: float = TOLERANCE,
    ax: Axes | None = None,
    label: str | None = None,
    show_waypoints: bool = True,
    **line_kwargs: Any,
) -> Axes:
    """Draw a trajectory the way the seed's ``visualize.py`` does, plus the waypoints.

    The seed's look: equal aspect, x and y from -1 to 5 m (widened when the waypoints or the
    path reach beyond), minor ticks, a grid on major and minor ticks, axis labels
    ``x (m)`` and ``y (m)``, a line 2 points wide. Added: each waypoint as a numbered
    marker with a dashed circle of radius ``tolerance``.

    Parameters
    ----------
    trajectory : Trajectory or array_like
        The path (see :func:`as_trajectory`).
    waypoints : array_like
        ``(M, 2)`` waypoints, in order (default: the assignment's square).
    tolerance : float
        Radius of the circles (m).
    ax : matplotlib.axes.Axes or None
        Axes to draw on; None makes a new figure with ``pyplot.subplots`` (shown by Jupyter;
        close it with ``plt.close(ax.figure)`` in scripts). Nothing calls ``plt.show()``.
    label : str or None
        Legend label of the path; when given, a legend is drawn.
    show_waypoints : bool
        Draw the waypoints and circles (turn off when overlaying several paths on one axes).
    **line_kwargs
        Passed to ``Axes.plot`` for the path (e.g. ``color``, ``linewidth``).

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.

    Raises
    ------
    InputError
        If the trajectory or the waypoints cannot be read, or the tolerance is not positive.
    """
    from matplotlib.patches import Circle

    traj = as_trajectory(trajectory)
    wp = _waypoint_array(waypoints)
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise InputError(f"tolerance must be a positive number of metres, got {tolerance!r}")
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(1)
    ax.set_aspect("equal")
    kwargs = {"linewidth": 2, **line_kwargs}
    ax.plot(traj.x, traj.y, label=label, **kwargs)
    if show_waypoints and len(wp):
        ax.plot(wp[:, 0], wp[:, 1], "x", color="black", markersize=7, label="waypoints")
        for k, (wx, wy) in enumerate(wp, start=1):
            ax.add_patch(
                Circle((wx, wy), tolerance, fill=False, linestyle="--", color="black", lw=1)
            )
            ax.annotate(str(k), (wx, wy), textcoords="offset points", xytext=(6, 6))
    lo, hi = -1.0, 5.0
    pts = [a for a in (traj.xy, wp if show_waypoints else None) if a is not None and len(a)]
    if pts:
        allp = np.vstack(pts)
        lo = min(lo, float(allp.min()) - 0.5)
        hi = max(hi, float(allp.max()) + 0.5)
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.minorticks_on()
    ax.grid(which="both")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if label is not None:
        ax.legend()
    return ax


def _waypoint_array(waypoints: ArrayLike) -> np.ndarray:
    """Return waypoints as a finite ``(M, 2)`` float array, or raise InputError."""
    try:
        wp = np.asarray(waypoints, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"waypoints must be numbers, [[x, y], ...]: {exc}") from exc
    if wp.ndim != 2 or wp.shape[1] != 2 or wp.shape[0] == 0:
        raise InputError(
            f"waypoints must have shape (M, 2), [[x, y], ...] with M >= 1; got shape {wp.shape}"
        )
    if not np.isfinite(wp).all():
        raise InputError("waypoints must be finite numbers")
    return wp

"""The square with gain sliders: an ipywidgets app that re-runs the mission on every change.

In a notebook cell::

    from turtlesim2d.widgets import SquareApp

    app = SquareApp(kp=2.0, kd=0.5)
    app          # the sliders, the figure and the grade

Sliders for Kp, Kd and the distance gain kv, and a profile menu, all with
``continuous_update=False``: letting go of a slider re-runs the square (about 10 ms) and
redraws one persistent matplotlib figure into an ``ipywidgets.Image`` (a PNG, about 0.1 s:
fixed axes, one draw a redraw), so the app stays live without a plotting backend of its own.
The trajectory's view is the seed's -1..5 m, widened to the whole run when the robot leaves it
(the title says so); the command plot shows omega as commanded and as the robot turned (under
``burger`` the firmware clamps it to 2.84 rad/s). The status line shows the verdict, the Jury
margin of the 10 Hz loop and how long the redraw took.
"""

from __future__ import annotations

import html
import io
import math
import time
from typing import Any, ClassVar

import numpy as np

from turtlesim2d.assignment import SQUARE
from turtlesim2d.errors import InputError

__all__ = ["SquareApp"]


class SquareApp:
    """Sliders for the square mission, its trajectory, heading error, commands and grade.

    Parameters
    ----------
    kp, kd : float
        Initial heading PD gains.
    kv : float
        Initial distance gain (m/s per m).
    profile : str
        Initial robot profile, ``"gazebo"`` or ``"burger"``.
    dpi : int
        Resolution of the redrawn figure.

    Attributes
    ----------
    widget : ipywidgets.VBox
        The app (displayed when the object is the last expression of a cell).
    kp, kd, kv : ipywidgets.FloatSlider
        The sliders.
    profile : ipywidgets.Dropdown
        The profile menu.
    image : ipywidgets.Image
        The figure, as PNG.
    status : ipywidgets.HTML
        The verdict line.
    result : MissionResult
        The last mission run.
    redraw_seconds : float
        Wall time of the last update: mission, drawing and PNG encoding (s).
    """

    def __init__(
        self,
        kp: float = 2.0,
        kd: float = 0.5,
        kv: float = 1.0,
        profile: str = "gazebo",
        *,
        dpi: int = 80,
    ) -> None:
        import ipywidgets as w

        from turtlesim2d.model import PROFILES

        if profile not in PROFILES:
            raise InputError(f"unknown profile {profile!r}: choose one of {', '.join(PROFILES)}")
        style = {"description_width": "9em"}
        common = {"continuous_update": False, "style": style, "readout_format": ".2f"}
        common["layout"] = w.Layout(width="420px")
        self.kp = w.FloatSlider(value=kp, min=0.0, max=20.0, step=0.1,
                                description="Kp (heading)", **common)
        self.kd = w.FloatSlider(value=kd, min=-2.0, max=10.0, step=0.1,
                                description="Kd (per tick)", **common)
        self.kv = w.FloatSlider(value=kv, min=0.1, max=3.0, step=0.05,
                                description="kv (distance)", **common)
        self.profile = w.Dropdown(options=list(PROFILES), value=profile, description="profile",
                                  style=style, layout=w.Layout(width="260px"))
        self.image = w.Image(format="png", layout=w.Layout(width="100%", max_width="960px"))
        self.status = w.HTML()
        self.table = w.HTML()
        controls = w.HBox([w.VBox([self.kp, self.kd, self.kv]), self.profile])
        self.widget = w.VBox([controls, self.status, self.image, self.table])
        self._dpi = dpi
        self._build_figure()
        self.result = None
        self.redraw_seconds = math.nan
        for control in (self.kp, self.kd, self.kv, self.profile):
            control.observe(self._on_change, names="value")
        self.update()

    # -- figure ------------------------------------------------------------------------------
    #: Axes rectangles (figure fractions), fixed: no layout engine (constrained layout draws
    #: twice per save), with margins that keep room for the last tick label of every axis.
    _RECTS: ClassVar[dict[str, tuple[float, float, float, float]]] = {
        "path": (0.055, 0.11, 0.36, 0.80),
        "error": (0.50, 0.60, 0.475, 0.33),
        "command": (0.50, 0.11, 0.475, 0.33),
    }

    def _build_figure(self) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        from turtlesim2d.trajectory import plot_trajectory

        fig = Figure(figsize=(11.0, 4.8), dpi=self._dpi)
        self._canvas = FigureCanvasAgg(fig)
        ax = fig.add_axes(self._RECTS["path"])
        ax_e = fig.add_axes(self._RECTS["error"])
        ax_w = fig.add_axes(self._RECTS["command"], sharex=ax_e)
        plot_trajectory(np.empty((0, 2)), waypoints=SQUARE, ax=ax)
        (self._path,) = ax.plot([], [], lw=2, color="C0")
        self._title = ax.set_title("", fontsize="medium")
        (self._err,) = ax_e.plot([], [], lw=1, color="C2")
        ax_e.set_ylabel("heading error (deg)")
        ax_e.tick_params(labelbottom=False)
        ax_e.grid(True)
        (self._omega,) = ax_w.step([], [], where="post", lw=1, color="C1",
                                   label="ω commanded (rad/s)")
        (self._omega_did,) = ax_w.plot([], [], lw=2, color="C3", alpha=0.5,
                                       label="ω the robot did")
        (self._v,) = ax_w.step([], [], where="post", lw=1, color="C0", label="v commanded (m/s)")
        ax_w.set_xlabel("t (s)")
        ax_w.set_ylabel("command")
        ax_w.grid(True)
        # Above the command axes, outside the curves.
        self._legend = ax_w.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncols=3,
                                   fontsize="small", frameon=False, borderaxespad=0.2)
        self._fig, self._ax, self._ax_e, self._ax_w = fig, ax, ax_e, ax_w
        self._background: Any = None  # the path axes' grid and labels, drawn (see _render)

    def _fit_view(self, x: np.ndarray, y: np.ndarray) -> str:
        """Fit the square view to the run; return a note when the run left the -1..5 m view."""
        lo, hi = -1.0, 5.0
        if x.size:
            lo = min(lo, float(min(x.min(), y.min())) - 0.5)
            hi = max(hi, float(max(x.max(), y.max())) + 0.5)
        self._ax.set_xlim(lo, hi)
        self._ax.set_ylim(lo, hi)
        if (lo, hi) == (-1.0, 5.0):
            return ""
        far = max(((abs(v - 2.0), f"{name} = {v:.1f} m") for name, arr in (("x", x), ("y", y))
                   for v in (float(arr.min()), float(arr.max()))), key=lambda p: p[0])
        return f"\nit left the square: view widened to {far[1]}"

    #: The seed's view, whose drawing is cached (a run that leaves it is drawn whole).
    _VIEW = (-1.0, 5.0)

    def _left_region(self, renderer: Any) -> Any:
        """Return the figure's left part: the path axes, its ticks, labels and title."""
        from matplotlib.transforms import Bbox

        right = min(a.get_tightbbox(renderer).x0 for a in (self._ax_e, self._ax_w))
        return Bbox.from_extents(0.0, 0.0, right - 1.0, self._fig.bbox.height)

    def _on_top(self) -> list[Any]:
        """Return the path axes' artists drawn over the grid, in the order a full draw has."""
        return [self._path, *self._ax.spines.values(), *self._ax.texts, self._title]

    def _render(self) -> None:
        """Draw the figure; the path axes' grid and labels come from a cache in the seed's view.

        The seed's minor grid and the tick labels of the path axes cost half of a full draw,
        and change only with the view. In the -1..5 m view a full draw without the path, the
        spines, the vertex numbers and the title is cached once; each redraw restores it,
        draws those on it in a full draw's order and draws the two time axes afresh: the same
        pixels as a full draw (:meth:`full_draw`), in half the time.
        """
        canvas = self._canvas
        if self._ax.get_xlim() != self._VIEW:
            canvas.draw()
            return
        if self._background is None:
            hidden = self._on_top()[:-1]  # the title stays, empty: a draw places it
            text = self._title.get_text()
            self._title.set_text("")
            for artist in hidden:
                artist.set_visible(False)
            canvas.draw()
            for artist in hidden:
                artist.set_visible(True)
            self._title.set_text(text)
            self._background = canvas.copy_from_bbox(self._left_region(canvas.get_renderer()))
        renderer = canvas.get_renderer()
        renderer.clear()
        self._fig.patch.draw(renderer)
        canvas.restore_region(self._background)
        for artist in self._on_top():
            self._ax.draw_artist(artist)
        self._ax_e.draw(renderer)
        self._ax_w.draw(renderer)

    def _draw(self) -> bytes:
        from PIL import Image

        r = self.result
        traj, cmd = r.trajectory, r.commands
        self._path.set_data(traj.x, traj.y)
        note = self._fit_view(np.asarray(traj.x), np.asarray(traj.y))
        self._title.set_text(f"Kp = {r.gains.kp:g}, Kd = {r.gains.kd:g}, kv = {r.gains.kv:g}"
                             f" ({r.profile.name}){note}")
        self._err.set_data(cmd.t, np.degrees(cmd.heading_error))
        self._omega.set_data(cmd.t, cmd.omega)
        self._v.set_data(cmd.t, cmd.v)
        self._omega_did.set_data(traj.t, traj.omega)
        label = "ω the robot did" + (" (clamped to ±2.84)" if r.profile.clamp else "")
        self._omega_did.set_label(label)
        self._legend.texts[1].set_text(label)
        end = max(float(cmd.t[-1]) if len(cmd.t) else 0.0, float(traj.t[-1]), 1.0)
        for ax in (self._ax_e, self._ax_w):
            ax.relim()
            ax.autoscale_view(scalex=False)
        self._ax_w.set_xlim(0.0, end)  # no margin: the last tick is at most the run's end
        self._render()
        size = self._canvas.get_width_height()
        buf = io.BytesIO()
        Image.frombuffer("RGBA", size, self._canvas.buffer_rgba(), "raw", "RGBA", 0, 1).save(
            buf, format="png", compress_level=1)
        return buf.getvalue()

    def full_draw(self) -> bytes:
        """Return the present figure drawn whole (``savefig``), without the cache.

        Returns
        -------
        bytes
            A PNG; the same pixels as :attr:`image` shows (the tests compare them).
        """
        buf = io.BytesIO()
        self._fig.savefig(buf, format="png", dpi=self._dpi)
        return buf.getvalue()

    # -- updates -----------------------------------------------------------------------------
    def _on_change(self, change: dict[str, Any]) -> None:
        self.update()

    def update(self) -> None:
        """Re-run the mission with the present slider values and redraw everything."""
        from turtlesim2d.analysis import is_stable
        from turtlesim2d.mission import run_mission

        start = time.perf_counter()
        kp, kd, kv = self.kp.value, self.kd.value, self.kv.value
        self.result = run_mission(kp=kp, kd=kd, kv=kv, profile=self.profile.value)
        grade = self.result.grade()
        self.image.value = self._draw()
        self.redraw_seconds = time.perf_counter() - start
        jury = "inside" if bool(is_stable(kp, kd)) else "OUTSIDE"
        colour = "green" if grade.score == grade.max_score else "#b00"
        self.status.value = (
            f"<b style='color:{colour}'>{html.escape(grade.verdict)}</b>"
            f" &nbsp; mission {self.result.mission_time:.1f} s"
            f" &nbsp; Kp + 2 Kd = {kp + 2 * kd:.2f}: {jury} the Jury region of the ideal 10 Hz loop"
            f" &nbsp; <span class='redraw'>redraw {self.redraw_seconds:.2f} s</span>"
        )
        self.table.value = f"<pre>{html.escape(grade.table())}</pre>"

    def set(self, **values: float | str) -> None:
        """Set sliders programmatically (one redraw per change), e.g. ``app.set(kp=4)``.

        Parameters
        ----------
        **values
            ``kp``, ``kd``, ``kv`` and/or ``profile``.
        """
        for name, value in values.items():
            if name not in ("kp", "kd", "kv", "profile"):
                raise InputError(f"unknown control {name!r}: use kp, kd, kv or profile")
            getattr(self, name).value = value

    def _ipython_display_(self) -> None:
        from IPython.display import display

        display(self.widget)

    def __repr__(self) -> str:
        return (f"SquareApp(kp={self.kp.value:g}, kd={self.kd.value:g}, kv={self.kv.value:g}, "
                f"profile={self.profile.value!r})")

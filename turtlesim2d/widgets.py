"""The square with gain sliders: an ipywidgets app that re-runs the mission on every change.

In a notebook cell::

    from turtlesim2d.widgets import SquareApp

    app = SquareApp(kp=2.0, kd=0.5)
    app          # the sliders, the figure and the grade

Sliders for Kp, Kd and the distance gain kv, and a profile menu, all with
``continuous_update=False``: letting go of a slider re-runs the square (about 10 ms) and
redraws one persistent matplotlib figure into an ``ipywidgets.Image`` (a PNG, about 0.2 s),
so the app stays live without a plotting backend of its own. The status line shows the
verdict, the Jury margin of the 10 Hz loop and how long the redraw took.
"""

from __future__ import annotations

import html
import io
import math
import time
from typing import Any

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
    def _build_figure(self) -> None:
        from matplotlib.figure import Figure

        from turtlesim2d.trajectory import plot_trajectory

        fig = Figure(figsize=(11.0, 4.8), layout="constrained")
        grid = fig.add_gridspec(2, 2, width_ratios=(1.0, 1.25))
        ax = fig.add_subplot(grid[:, 0])
        ax_e = fig.add_subplot(grid[0, 1])
        ax_w = fig.add_subplot(grid[1, 1], sharex=ax_e)
        plot_trajectory(np.empty((0, 2)), waypoints=SQUARE, ax=ax)
        (self._path,) = ax.plot([], [], lw=2, color="C0")
        self._title = ax.set_title("", fontsize="medium")
        (self._err,) = ax_e.plot([], [], lw=1, color="C2")
        ax_e.set_ylabel("heading error (deg)")
        ax_e.grid(True)
        (self._omega,) = ax_w.plot([], [], lw=1, color="C1", label="ω (rad/s)")
        (self._v,) = ax_w.plot([], [], lw=1, color="C0", label="v (m/s)")
        ax_w.set_xlabel("t (s)")
        ax_w.set_ylabel("command")
        ax_w.grid(True)
        ax_w.legend(loc="upper right", fontsize="small")
        self._fig, self._ax, self._ax_e, self._ax_w = fig, ax, ax_e, ax_w

    def _draw(self) -> bytes:
        r = self.result
        traj, cmd = r.trajectory, r.commands
        self._path.set_data(traj.x, traj.y)
        self._ax.set_xlim(-1.0, 5.0)
        self._ax.set_ylim(-1.0, 5.0)
        self._title.set_text(f"Kp = {r.gains.kp:g}, Kd = {r.gains.kd:g}, kv = {r.gains.kv:g}"
                             f" ({r.profile.name})")
        self._err.set_data(cmd.t, np.degrees(cmd.heading_error))
        self._omega.set_data(cmd.t, cmd.omega)
        self._v.set_data(cmd.t, cmd.v)
        for ax in (self._ax_e, self._ax_w):
            ax.relim()
            ax.autoscale_view()
        buf = io.BytesIO()
        self._fig.savefig(buf, format="png", dpi=self._dpi)
        if self._fig.get_layout_engine() is not None:
            # Constrained layout draws the figure twice per save; lay it out once (with the
            # first data) and keep that layout: every later redraw is one draw.
            self._fig.set_layout_engine("none")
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

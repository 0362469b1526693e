"""The slider app of notebook 03, driven without a browser."""

from __future__ import annotations

import io
import math

import pytest
from PIL import Image

from turtlesim2d.errors import InputError
from turtlesim2d.widgets import SquareApp


@pytest.fixture(scope="module")
def app():
    return SquareApp(kp=2.0, kd=0.5, kv=1.0)


def test_sliders_do_not_update_while_dragging(app):
    for slider in (app.kp, app.kd, app.kv):
        assert slider.continuous_update is False


def test_initial_draw_shows_the_grade_and_a_figure(app):
    assert app.result.grade().score == pytest.approx(60.0)
    assert "4/4 vertices" in app.status.value
    with Image.open(io.BytesIO(app.image.value)) as im:
        assert im.format == "PNG" and im.width > 600
    assert "reached" in app.table.value  # the grader's table
    assert math.isfinite(app.redraw_seconds) and app.redraw_seconds > 0


def test_moving_a_slider_reruns_the_mission_and_redraws(app):
    before_image, before_result = app.image.value, app.result
    app.kp.value = 12.0
    app.kd.value = 4.0  # on the Jury edge: lost under the Gazebo profile
    assert app.result is not before_result
    assert app.result.gains.kp == 12.0 and app.result.gains.kd == 4.0
    assert app.image.value != before_image
    assert "timed out" in app.status.value
    assert "OUTSIDE the Jury region" in app.status.value
    app.set(profile="burger")  # the firmware's clamp saves the same gains
    assert app.result.profile.name == "burger"
    assert app.result.grade().score == pytest.approx(60.0)
    app.set(kp=2.0, kd=0.5, profile="gazebo")
    assert "inside the Jury region" in app.status.value


def test_bad_control_or_profile_is_an_input_error(app):
    with pytest.raises(InputError):
        app.set(gain=3)
    with pytest.raises(InputError):
        SquareApp(profile="webots")


def pixels(png):
    import numpy as np

    with Image.open(io.BytesIO(png)) as im:
        return np.asarray(im.convert("RGBA"))


def test_the_view_fits_a_run_that_leaves_the_square_and_says_so():
    app = SquareApp(kp=12.0, kd=4.0)  # lost after vertex 1: it ends near y = -30 m
    lo, hi = app._ax.get_xlim()
    assert app._ax.get_ylim() == (lo, hi)
    y = app.result.trajectory.y
    assert lo <= min(y.min(), app.result.trajectory.x.min()) and hi >= 5.0
    assert "it left the square: view widened to y = " in app._title.get_text()
    app.set(kp=2.0, kd=0.5)
    assert app._ax.get_xlim() == (-1.0, 5.0) and "left" not in app._title.get_text()


def test_time_axes_end_at_the_runs_end_so_no_tick_label_is_cut():
    app = SquareApp(kp=12.0, kd=4.0)  # a 240 s run: the "250" tick used to be cut off
    end = app.result.mission_time
    assert app._ax_w.get_xlim() == (0.0, end)
    renderer = app._canvas.get_renderer()
    right = app._fig.bbox.x1
    drawn = [label for tick, label in zip(app._ax_w.get_xticks(), app._ax_w.get_xticklabels(),
                                          strict=True) if 0.0 <= tick <= end]
    assert drawn[-1].get_text() == "200"
    for label in drawn:
        assert label.get_window_extent(renderer).x1 <= right


def test_omega_as_commanded_and_as_the_robot_turned():
    app = SquareApp(kp=12.0, kd=4.0, profile="burger")  # commands up to 25 rad/s
    commanded = app._omega.get_ydata()
    did = app._omega_did.get_ydata()
    assert abs(commanded).max() > 20 and abs(did).max() <= 2.84 + 1e-9
    labels = [t.get_text() for t in app._legend.texts]
    assert labels == ["ω commanded (rad/s)", "ω the robot did (clamped to ±2.84)",
                      "v commanded (m/s)"]
    # the legend sits above the command axes, clear of the curves
    renderer = app._canvas.get_renderer()
    assert app._legend.get_window_extent(renderer).y0 >= app._ax_w.bbox.y1 - 1
    app.set(profile="gazebo")
    assert app._legend.texts[1].get_text() == "ω the robot did"


def test_a_redraw_shows_exactly_what_a_full_draw_shows():
    import numpy as np

    app = SquareApp()
    for change in ({"kp": 3.0}, {"kp": 12.0, "kd": 4.0}, {"profile": "burger"},
                   {"profile": "gazebo", "kp": 2.0, "kd": 0.5, "kv": 0.2}):
        app.set(**change)
        assert np.array_equal(pixels(app.image.value), pixels(app.full_draw())), change


def test_a_redraw_is_quick():
    app = SquareApp()
    times = []
    for kp in (2.5, 3.0, 3.5, 2.0, 2.5):
        app.kp.value = kp
        times.append(app.redraw_seconds)
    assert sorted(times)[2] < 0.15  # about 0.07 s here (0.2 s before the cache)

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

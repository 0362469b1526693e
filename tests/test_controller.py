"""The seed's Controller, completed, and its heading variant."""

import math

import pytest

from turtlesim2d.controller import Controller, HeadingController
from turtlesim2d.errors import InputError


def test_update_is_the_seeds_equation_by_hand():
    kp, kd = 3.0, 0.7
    pd = Controller(P=kp, D=kd, set_point=2.0)
    measurements = [0.0, 0.5, 1.2, 2.4, 1.9]
    previous = 0.0
    for y in measurements:
        e = 2.0 - y
        assert pd.update(y) == pytest.approx(kp * e + kd * (e - previous))
        previous = e
    assert pd.previous_error == pytest.approx(2.0 - 1.9)


def test_set_point_resets_the_previous_error_and_set_pd_changes_gains():
    pd = Controller(1.0, 1.0, 0.0)
    pd.update(1.0)
    assert pd.previous_error == -1.0
    pd.setPoint(5.0)
    assert pd.previous_error == 0 and pd.set_point == 5.0
    pd.setPD(2.0, 0.0)
    assert (pd.Kp, pd.Kd) == (2.0, 0.0)
    assert pd.update(4.0) == 2.0


def test_seed_api_defaults():
    pd = Controller()
    assert (pd.Kp, pd.Kd, pd.set_point, pd.previous_error) == (0.0, 0.0, 0, 0)
    assert pd.update(3.0) == 0.0


def test_heading_controller_wraps_across_pi():
    pd = HeadingController(P=2.0, D=0.0, set_point=-3.1)
    # plain difference would be -6.2 rad: the wrap makes it +0.083 rad (turn left)
    assert pd.update(3.1) == pytest.approx(2.0 * (2 * math.pi - 6.2))
    naive = Controller(P=2.0, D=0.0, set_point=-3.1)
    assert naive.update(3.1) == pytest.approx(-12.4)


def test_heading_derivative_uses_wrapped_errors():
    pd = HeadingController(P=0.0, D=1.0, set_point=math.pi - 0.05)
    pd.update(-math.pi + 0.05)  # error -0.1 (wrapped)
    out = pd.update(math.pi - 0.1)  # error +0.05
    assert out == pytest.approx(0.05 - (-0.1))


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), "fast", None])
def test_bad_gains_are_input_errors(bad):
    with pytest.raises(InputError, match="gain P"):
        Controller(P=bad)
    with pytest.raises(InputError, match="gain D"):
        Controller(1.0, 0.0).setPD(1.0, bad)

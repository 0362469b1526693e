"""wrap_angle: exact at +-pi, at multiples of 2 pi, and refusing NaN."""

import math

import numpy as np
import pytest

from turtlesim2d.angles import angle_difference, wrap_angle


@pytest.mark.parametrize("a", [math.pi, -math.pi, 3 * math.pi, -3 * math.pi, 101 * math.pi])
def test_odd_multiples_of_pi_map_to_minus_pi(a):
    assert wrap_angle(a) == pytest.approx(-math.pi, abs=1e-12)
    assert wrap_angle(a) < math.pi


def test_pi_itself_is_exactly_minus_pi():
    assert wrap_angle(math.pi) == -math.pi
    assert wrap_angle(-math.pi) == -math.pi


@pytest.mark.parametrize("k", [-7, -1, 0, 1, 2, 50])
def test_multiples_of_two_pi_map_to_zero(k):
    assert abs(wrap_angle(2 * k * math.pi)) < 1e-12


def test_just_inside_and_outside_pi():
    eps = 1e-9
    assert wrap_angle(math.pi - eps) == pytest.approx(math.pi - eps)
    assert wrap_angle(math.pi + eps) == pytest.approx(-math.pi + eps)
    assert wrap_angle(-math.pi + eps) == pytest.approx(-math.pi + eps)


def test_never_returns_plus_pi_and_preserves_the_direction():
    rng = np.random.default_rng(0)
    for a in rng.uniform(-50, 50, 2000):
        w = wrap_angle(float(a))
        assert -math.pi <= w < math.pi
        assert math.cos(w) == pytest.approx(math.cos(a), abs=1e-12)
        assert math.sin(w) == pytest.approx(math.sin(a), abs=1e-12)


def test_array_path_agrees_with_scalar_path():
    rng = np.random.default_rng(1)
    a = np.concatenate([rng.uniform(-20, 20, 500), [math.pi, -math.pi, 0.0, 2 * math.pi]])
    got = wrap_angle(a)
    assert isinstance(got, np.ndarray)
    want = np.array([wrap_angle(float(x)) for x in a])
    np.testing.assert_allclose(got, want, atol=1e-12)
    assert np.all(got < math.pi)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_is_refused(bad):
    with pytest.raises(ValueError, match="non-finite"):
        wrap_angle(bad)
    with pytest.raises(ValueError, match="non-finite"):
        wrap_angle(np.array([0.0, bad]))


def test_angle_difference_takes_the_short_way_across_pi():
    # heading just below +pi, target just above -pi: turn left by a little
    assert angle_difference(-3.1, 3.1) == pytest.approx(2 * math.pi - 6.2)
    assert angle_difference(3.1, -3.1) == pytest.approx(-(2 * math.pi - 6.2))

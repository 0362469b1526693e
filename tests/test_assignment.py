"""turtlesim2d.assignment, and the defaults built on it, hold the seed's numbers.

The expected values come from tests/seed_numbers.py, typed from the seed's 4.6, 4.8 and
4.9; a wrong constant in the package fails here by name, and in every test that grades.
"""

import inspect
import math

import pytest

import turtlesim2d
from turtlesim2d import assignment
from turtlesim2d.batch import run_batch
from turtlesim2d.grading import grade
from turtlesim2d.mission import run_mission
from turtlesim2d.trajectory import Trajectory, plot_trajectory

from seed_numbers import (
    CONTROL_RATE,
    POINTS_AUTOGRADED,
    POINTS_ON_TIME,
    POINTS_PER_VERTEX,
    SQUARE,
    TIME_LIMIT,
    TOLERANCE,
)


def test_the_seed_numbers_add_up():
    assert len(SQUARE) * POINTS_PER_VERTEX == 50.0  # the rubric's 50 %
    assert len(SQUARE) * POINTS_PER_VERTEX + POINTS_ON_TIME == POINTS_AUTOGRADED == 60.0
    assert TIME_LIMIT == 4 * 60


@pytest.mark.parametrize(
    ("name", "seed"),
    [
        ("SQUARE", SQUARE),
        ("TOLERANCE", TOLERANCE),
        ("TIME_LIMIT", TIME_LIMIT),
        ("CONTROL_RATE", CONTROL_RATE),
        ("POINTS_PER_VERTEX", POINTS_PER_VERTEX),
        ("POINTS_ON_TIME", POINTS_ON_TIME),
        ("POINTS_AUTOGRADED", POINTS_AUTOGRADED),
    ],
)
def test_the_package_constant_is_the_seeds(name, seed):
    assert getattr(assignment, name) == seed
    if hasattr(turtlesim2d, name):  # the re-exports at the top level
        assert getattr(turtlesim2d, name) == seed


@pytest.mark.parametrize(
    ("func", "expected"),
    [
        (grade, {"waypoints": SQUARE, "tolerance": TOLERANCE, "time_limit": TIME_LIMIT}),
        (run_mission, {"waypoints": SQUARE, "dt": 1 / CONTROL_RATE, "time_limit": TIME_LIMIT}),
        (
            run_batch,
            {
                "waypoints": SQUARE,
                "dt": 1 / CONTROL_RATE,
                "time_limit": TIME_LIMIT,
                "tolerance": TOLERANCE,
            },
        ),
        (plot_trajectory, {"waypoints": SQUARE, "tolerance": TOLERANCE}),
    ],
)
def test_defaults_are_the_seeds(func, expected):
    params = inspect.signature(func).parameters
    for name, value in expected.items():
        default = params[name].default
        if name == "waypoints":
            default = tuple(map(tuple, default))
        assert default == value, name


def test_the_seeds_own_example_counts_for_4_4():
    # seed 4.9: "passing point [3.96, 3.94] is approximately equivalent to passing point [4, 4]"
    assert math.dist((3.96, 3.94), SQUARE[1]) < TOLERANCE
    xy = [(0.0, 0.0), (2.0, 0.0), (4.0, 0.0), (4.0, 2.0), (3.96, 3.94), (2.0, 4.0), (0.0, 4.0)]
    xy += [(0.0, 2.0), (0.0, 0.0)]
    x, y = zip(*xy, strict=True)
    g = grade(Trajectory(x=x, y=y, t=[10.0 * k for k in range(len(xy))]))
    assert [v.reached for v in g.vertices] == [True] * 4
    assert g.vertices[1].min_distance == pytest.approx(math.dist((3.96, 3.94), (4.0, 4.0)))
    assert g.score == g.max_score == POINTS_AUTOGRADED

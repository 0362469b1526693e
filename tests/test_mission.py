"""The square mission under both profiles, and its handling of bad gains and input."""

import math

import numpy as np
import pytest

from turtlesim2d.errors import InputError
from turtlesim2d.mission import DEFAULT_GAINS, Navigator, run_mission

from seed_numbers import CONTROL_RATE, POINTS_AUTOGRADED, POINTS_ON_TIME, TIME_LIMIT, TOLERANCE


@pytest.fixture(scope="module", params=["gazebo", "burger"])
def square(request):
    return run_mission(profile=request.param)


def test_default_gains_pass_the_square(square):
    grade = square.grade()
    assert grade.vertices_reached == 4
    assert grade.score == POINTS_AUTOGRADED
    for vertex in grade.vertices:
        assert vertex.min_distance < TOLERANCE / 2  # well inside the seed's tolerance
    assert square.stopped and not square.timed_out
    assert square.mission_time < 100.0  # the seed's "about two minutes" is 120 s


def test_waypoints_are_reached_in_order_and_the_robot_ends_at_the_origin(square):
    times = [v.time for v in square.visits]
    assert all(t is not None for t in times)
    assert times == sorted(times)
    traj = square.trajectory
    assert math.hypot(traj.x[-1], traj.y[-1]) < square.gains.stop_tolerance + 0.01
    # full rate: odometry at 30 Hz
    assert len(traj) == pytest.approx(30 * square.mission_time, rel=0.01)


def test_commands_log_follows_the_seed_algorithm(square):
    c = square.commands
    assert np.allclose(np.diff(c.t), 1 / CONTROL_RATE)
    # it turns in place (v = 0) at the start of each leg after the first...
    for leg in (1, 2, 3):
        first = np.flatnonzero(c.waypoint == leg)[:5]
        assert np.all(c.v[first] == 0.0) and np.all(np.abs(c.omega[first]) > 0.1)
    # ...and drives forward at no more than the cap
    assert c.v.max() <= DEFAULT_GAINS.max_speed + 1e-12
    assert c.v.min() >= 0.0


def test_any_waypoint_list_is_accepted():
    result = run_mission([(1.0, 1.0), (-1.0, 0.5)])
    assert [v.reached for v in result.visits] == [True, True]
    assert result.grade().vertices_reached == 2


def test_unstable_gains_end_at_the_time_limit_without_nan():
    # Kp + 2 Kd > 20 is outside the Jury region of the 10 Hz heading loop.
    result = run_mission(kp=25.0, kd=0.0)
    traj = result.trajectory
    assert result.timed_out and result.mission_time == pytest.approx(TIME_LIMIT)
    assert np.all(np.isfinite(traj.x)) and np.all(np.isfinite(traj.y))
    grade = result.grade()
    assert grade.timed_out and grade.score <= POINTS_AUTOGRADED - POINTS_ON_TIME


def test_without_the_wrap_the_robot_spins_at_the_pi_jump():
    # The third leg heads along -x, where the odometry yaw jumps between +pi and -pi.
    def rotation_on_third_leg(result):
        c = result.commands
        return np.abs(c.omega[c.waypoint == 2]).sum() * 0.1  # commanded rotation (rad)

    naive = run_mission(wrap_heading=False)
    fixed = run_mission()
    assert rotation_on_third_leg(fixed) < math.pi  # one quarter turn plus steering
    assert rotation_on_third_leg(naive) > 4 * math.pi  # whole turns in place
    assert naive.mission_time > fixed.mission_time + 3.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"kp": float("nan")}, "kp must be finite"),
        ({"kd": float("inf")}, "kd must be finite"),
        ({"kv": "fast"}, "kv must be a number"),
        ({"dt": 0.0}, "dt must be a positive"),
        ({"dt": -0.1}, "dt must be a positive"),
        ({"profile": "gazeb"}, "unknown profile"),
        ({"waypoints": []}, "waypoint list is empty"),
        ({"waypoints": [(1.0, 2.0, 3.0)]}, "waypoint 1"),
        ({"waypoints": [(1.0, "a")]}, "must be numbers"),
        ({"waypoints": [(1.0, float("nan"))]}, "must be finite"),
    ],
)
def test_bad_input_is_named(kwargs, message):
    with pytest.raises(InputError, match=message):
        run_mission(**kwargs)


def test_navigator_stops_after_the_last_waypoint():
    nav = Navigator([(0.02, 0.0)])
    nav.phase = "drive"
    assert nav.step(0.0, 0.0, 0.0) == (0.0, 0.0)
    assert nav.phase == "done"
    assert nav.step(5.0, 5.0, 1.0) == (0.0, 0.0)

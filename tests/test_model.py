"""The Burger model: integrator, geometry, and each profile's rules."""

import math

import numpy as np
import pytest

from turtlesim2d.errors import InputError
from turtlesim2d.model import (
    BURGER,
    NS_PER_S,
    Burger,
    Geometry,
    arc_step,
    body_twist,
    get_profile,
    wheel_speeds,
)


def closed_form(x, y, theta, v, omega, t):
    """The unicycle's textbook solution for a constant twist."""
    if omega == 0.0:
        return x + v * t * math.cos(theta), y + v * t * math.sin(theta), theta
    r = v / omega
    return (
        x + r * (math.sin(theta + omega * t) - math.sin(theta)),
        y - r * (math.cos(theta + omega * t) - math.cos(theta)),
        theta + omega * t,
    )


@pytest.mark.parametrize("theta", [0.0, 1.0, -2.5, math.pi])
@pytest.mark.parametrize(
    ("v", "omega"), [(0.5, 0.0), (0.22, 2.84), (1.0, -1.3), (0.0, 2.0), (0.3, 1e-3), (-0.2, 0.7)]
)
@pytest.mark.parametrize("dt", [0.1, 1.0, 7.3])
def test_arc_step_matches_closed_form(theta, v, omega, dt):
    got = arc_step(0.4, -1.2, theta, v, omega, dt)
    want = closed_form(0.4, -1.2, theta, v, omega, dt)
    assert got == pytest.approx(want, abs=1e-12)


@pytest.mark.parametrize("omega", [1e-7, -3e-9, 1e-12])
def test_arc_step_tiny_omega_is_accurate(omega):
    # The closed form divides by omega; evaluate it in extended form by its series instead.
    v, dt, theta = 0.5, 2.0, 0.3
    x, y, th = arc_step(0.0, 0.0, theta, v, omega, dt)
    # Straight line plus the first-order bend v * omega * dt^2 / 2 to the left.
    bend = 0.5 * v * omega * dt * dt
    assert x == pytest.approx(v * dt * math.cos(theta) - bend * math.sin(theta), abs=1e-13)
    assert y == pytest.approx(v * dt * math.sin(theta) + bend * math.cos(theta), abs=1e-13)
    assert th == pytest.approx(theta + omega * dt, abs=1e-18)


def test_arc_step_composes_like_one_long_step():
    pose = (0.0, 0.0, 0.2)
    for _ in range(100):
        pose = arc_step(*pose, 0.3, 0.9, 0.05)
    assert pose == pytest.approx(arc_step(0.0, 0.0, 0.2, 0.3, 0.9, 5.0), abs=1e-12)


def test_wheel_speeds_use_the_burger_geometry():
    left, right = wheel_speeds(0.22, 2.84)
    assert left == pytest.approx(0.22 - 2.84 * 0.080)
    assert right == pytest.approx(0.22 + 2.84 * 0.080)
    assert BURGER.wheel_radius == 0.033 and BURGER.wheel_separation == 0.160


@pytest.mark.parametrize(("v", "omega"), [(0.0, 0.0), (0.22, -2.84), (-0.1, 0.5), (1.0, 10.0)])
@pytest.mark.parametrize("separation", [0.160, 0.287, 0.5])
def test_wheel_conversion_round_trip(v, omega, separation):
    left, right = wheel_speeds(v, omega, separation)
    assert body_twist(left, right, separation) == pytest.approx((v, omega), rel=1e-14, abs=1e-15)
    # and the joint speed in rad/s is the rim speed over the radius
    assert (right - left) / separation == pytest.approx(omega)


def ideal_robot(**kw):
    return Burger("gazebo", wheel_rule="none", traction_limit=None, **kw)


def test_robot_on_non_default_geometry_follows_the_closed_form():
    geometry = Geometry(wheel_radius=0.05, wheel_separation=0.4)
    robot = Burger(
        "gazebo", geometry=geometry, wheel_rule="none", traction_limit=None, pose=(1.0, 2.0, 0.5)
    )
    robot.command(0.3, 0.6)
    robot.advance_to(NS_PER_S // 10)  # the command takes effect at the first update
    start_t = robot._history.t[1]  # first update applied it
    start = (robot._history.x[1], robot._history.y[1], 0.5)
    robot.advance_to(20 * NS_PER_S)
    want = closed_form(*start, 0.3, 0.6, robot.time - start_t)
    assert robot.pose == pytest.approx(want, abs=1e-9)
    left, right = robot.ground_speeds
    assert (left, right) == pytest.approx((0.3 - 0.6 * 0.2, 0.3 + 0.6 * 0.2))


def test_plugin_update_schedule_at_1khz_physics():
    robot = Burger("gazebo")
    stamps = [o.stamp_ns for o in robot.advance_to(NS_PER_S)]
    # First physics step (1 ms grid) more than one period after the last nominal update.
    assert stamps[:4] == [34_000_000, 67_000_000, 100_000_000, 134_000_000]
    assert len(stamps) == 30
    assert np.diff(stamps).max() <= 34_000_000 and np.diff(stamps).min() >= 33_000_000


def test_gazebo_holds_the_last_command_forever_without_clamp():
    robot = Burger("gazebo")
    robot.command(1.0, 0.0)
    robot.advance_to(100 * NS_PER_S)
    assert robot.odometry.v == pytest.approx(1.0)  # no 0.22 m/s clamp, no timeout
    assert robot.pose[0] == pytest.approx(100.0 - 0.55, abs=0.05)  # minus the ramp's lag


def test_gazebo_odometry_is_the_true_pose_and_reset_does_nothing():
    robot = Burger("gazebo")
    robot.command(0.4, 0.3)
    robot.advance_to(5 * NS_PER_S)
    robot.reset()
    robot.advance_to(5 * NS_PER_S + 40_000_000)
    x, y, th = robot.pose
    odom = robot.odometry
    assert (odom.x, odom.y) == pytest.approx((x, y), abs=0.02)
    assert odom.theta == pytest.approx(math.remainder(th, 2 * math.pi), abs=0.01)
    assert math.hypot(odom.x, odom.y) > 1.0


def test_gazebo_ramp_is_one_metre_per_second_squared():
    robot = Burger("gazebo", traction_limit=None)
    robot.command(0.5, 0.0)
    speeds = []
    for msg in robot.advance_to(NS_PER_S):
        speeds.append((msg.stamp, robot.joint_speeds))
    # After about 0.3 s of ramp the joint speed is about 0.3 m/s (not 0.5 at once).
    robot2 = Burger("gazebo", traction_limit=None)
    robot2.command(0.5, 0.0)
    robot2.advance_to(300_000_000)
    left, right = robot2.joint_speeds
    assert left == right
    assert 0.26 < left < 0.31  # ramp of 1 m/s^2 at updates of ~34 ms, starting at 34 ms
    robot2.advance_to(NS_PER_S)
    assert robot2.joint_speeds == (0.5, 0.5)


def test_plugin_stale_accumulator_makes_the_wheel_jump():
    """The snap rule leaves the accumulators behind; the next ramp starts from them."""

    def run(rule):
        robot = Burger("gazebo", wheel_rule=rule, traction_limit=None)
        robot.command(0.5, 0.0)
        robot.advance_to(2 * NS_PER_S)  # ramp to 0.5: accumulators hold 0.5
        for k in range(100):  # creep down by 5 mm/s an update: each one snaps
            robot.command(0.5 - 0.005 * (k + 1), 0.0)
            robot.advance_to(robot.next_update_ns)
        assert robot.joint_speeds == pytest.approx((0.0, 0.0), abs=1e-12)
        robot.command(0.3, 0.0)
        robot.advance_to(robot.next_update_ns)
        return robot.joint_speeds[0]

    step = 0.034  # 1 m/s^2 times the 34 ms since the last nominal update (at most)
    plugin = run("plugin")
    simplified = run("simplified")
    assert 0.5 + 0.033 <= plugin <= 0.5 + step  # jumped past the 0.3 target
    assert 0.033 <= simplified <= step  # ramped from rest


def test_traction_limit_bounds_the_ground_acceleration():
    robot = Burger("gazebo", traction_limit=0.9)
    robot.command(0.0, 0.0)
    robot.command(1.0, 0.0)
    previous = 0.0
    for msg in robot.advance_to(NS_PER_S):
        assert msg.v - previous <= 0.9 * 0.0341 + 1e-12
        previous = msg.v
    joint = robot.joint_speeds[0]
    assert previous < joint  # the wheels spin faster than the robot moves


def test_burger_clamps_each_of_v_and_omega():
    robot = Burger("burger")
    robot.command(1.0, 5.0)
    robot.advance_to(100_000_000)
    assert robot.odometry.v == pytest.approx(0.22)
    assert robot.odometry.omega == pytest.approx(2.84)
    robot.command(-1.0, -5.0)
    robot.advance_to(200_000_000)
    assert (robot.odometry.v, robot.odometry.omega) == pytest.approx((-0.22, -2.84))


def test_burger_stops_half_a_second_after_the_last_command():
    robot = Burger("burger")
    robot.command(0.2, 0.0)
    robot.advance_to(450_000_000)
    assert robot.odometry.v == pytest.approx(0.2)
    robot.advance_to(700_000_000)
    assert robot.odometry.v == 0.0
    # A command every 0.1 s keeps it going.
    robot = Burger("burger")
    for k in range(30):
        robot.command(0.2, 0.0)
        robot.advance_to((k + 1) * 100_000_000)
    assert robot.odometry.v == pytest.approx(0.2)


def test_burger_reset_zeroes_the_odometry():
    robot = Burger("burger")
    for k in range(20):
        robot.command(0.2, 1.0)
        robot.advance_to((k + 1) * 100_000_000)
    robot.reset()
    robot.advance_to(robot.time_ns + 1)  # odometry is published at the next update
    robot.advance_to(robot.next_update_ns - 1)
    before = robot.pose
    for _ in range(10):
        robot.command(0.2, 0.0)
        robot.advance_to(robot.time_ns + 100_000_000)
    odom = robot.odometry
    after = robot.pose
    travelled = math.hypot(after[0] - before[0], after[1] - before[1])
    assert odom.x == pytest.approx(travelled, abs=0.01)  # measured from the reset pose
    assert abs(odom.y) < 0.01 and abs(odom.theta) < 0.05


def test_unknown_profile_and_options_are_input_errors():
    with pytest.raises(InputError, match="unknown profile 'gazeb'"):
        get_profile("gazeb")
    with pytest.raises(InputError, match="unknown profile option"):
        get_profile("gazebo", traction=1.0)
    with pytest.raises(InputError, match="wheel_rule"):
        get_profile("gazebo", wheel_rule="magic")
    with pytest.raises(InputError, match="cmd_vel must be finite"):
        Burger().command(float("nan"), 0.0)

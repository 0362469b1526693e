"""Faults: each disturbance does what it says, is reproducible, and is off by default."""

import math

import numpy as np
import pytest

from turtlesim2d.errors import InputError
from turtlesim2d.faults import Faults, FaultyBurger, SlipEpisode
from turtlesim2d.mission import run_mission
from turtlesim2d.model import NS_PER_S, Burger

TICK = NS_PER_S // 10


def ideal(**kw):
    """A robot whose ground speed is its command at once (no ramp, no traction limit)."""
    return FaultyBurger("gazebo", wheel_rule="none", traction_limit=None, **kw)


@pytest.mark.parametrize("profile", ["gazebo", "burger"])
def test_no_faults_is_exactly_the_burger(profile):
    a = run_mission(profile=profile)
    b = run_mission(robot=FaultyBurger(profile))
    assert [v.time for v in a.visits] == [v.time for v in b.visits]
    np.testing.assert_array_equal(a.trajectory.x, b.trajectory.x)
    np.testing.assert_array_equal(a.trajectory.y, b.trajectory.y)
    assert a.mission_time == b.mission_time


def test_noise_is_reproducible_and_has_the_given_spread():
    faults = Faults(odom_noise=(0.02, 0.01, 0.005), seed=7)

    def errors(f):
        robot = FaultyBurger("gazebo", faults=f)
        robot.command(0.3, 0.2)
        seen = robot.advance_to(60 * NS_PER_S)
        h = robot.history()
        # each delivered message is the true pose of its update plus noise
        ex = np.array([m.x for m in seen]) - h["x"][1:]
        ey = np.array([m.y for m in seen]) - h["y"][1:]
        et = np.array([m.theta for m in seen]) - h["theta"][1:]
        et = (et + math.pi) % (2 * math.pi) - math.pi
        return ex, ey, et

    ex, ey, et = errors(faults)
    assert len(ex) == 1800
    assert np.std(ex) == pytest.approx(0.02, rel=0.1)
    assert np.std(ey) == pytest.approx(0.01, rel=0.1)
    assert np.std(et) == pytest.approx(0.005, rel=0.1)
    assert abs(np.mean(ex)) < 4 * 0.02 / math.sqrt(1800)
    again = errors(faults)
    np.testing.assert_array_equal(ex, again[0])
    other = errors(faults.with_seed(8))
    assert not np.allclose(ex, other[0])


def test_ground_truth_is_not_noisy():
    faults = Faults(odom_noise=(0.05, 0.05, 0.05), drop_probability=0.3, seed=1)
    noisy = run_mission(robot=FaultyBurger("gazebo", faults=faults))
    # the truth moves smoothly: no 5 cm jumps between 30 Hz samples
    steps = np.hypot(np.diff(noisy.trajectory.x), np.diff(noisy.trajectory.y))
    assert steps.max() < 0.6 / 30 + 1e-9


def test_dropped_messages_keep_the_last_one():
    faults = Faults(drop_probability=0.4, seed=3)
    robot = FaultyBurger("gazebo", faults=faults)
    robot.command(0.2, 0.0)
    got = []
    for k in range(1, 3001):
        robot.advance_to(k * NS_PER_S // 30 + 1_000_000)
        got.append(robot.odometry.stamp_ns)
    updates = len(robot.history()["t"]) - 1
    delivered = len(set(got))
    assert delivered / updates == pytest.approx(0.6, abs=0.03)
    assert got == sorted(got)  # never an older message than the last one kept


def test_spawn_message_is_never_dropped():
    robot = FaultyBurger("gazebo", faults=Faults(drop_probability=0.999, seed=0))
    assert robot.odometry.stamp_ns == 0


def test_per_wheel_scale_bends_a_straight_drive_as_the_kinematics_say():
    robot = ideal(faults=Faults(wheel_scale=(1.0, 0.9)))
    robot.command(0.2, 0.0)
    robot.advance_to(10 * NS_PER_S)
    left, right = robot.ground_speeds
    assert (left, right) == pytest.approx((0.2, 0.18))
    # turning clockwise at (0.18 - 0.2) / 0.16 rad/s since the first update
    t = 10.0 - 0.034
    assert robot.pose[2] == pytest.approx(-0.02 / 0.16 * t, abs=1e-9)


def test_slip_episode_costs_exactly_its_lost_distance():
    base = ideal()
    slip = ideal(faults=Faults(slip=SlipEpisode(start=2.0, duration=3.0, scale=0.25)))
    for robot in (base, slip):
        robot.command(0.2, 0.0)
        robot.advance_to(10 * NS_PER_S)
    lost = base.pose[0] - slip.pose[0]
    assert lost == pytest.approx(0.2 * 3.0 * 0.75, abs=1e-9)
    assert slip.ground_speeds == pytest.approx((0.2, 0.2))  # over after 5 s


def test_slip_under_the_traction_limit_still_ramps():
    robot = FaultyBurger("gazebo", faults=Faults(slip=SlipEpisode(0.0, 100.0, scale=0.0)))
    robot.command(0.3, 0.0)
    robot.advance_to(5 * NS_PER_S)
    assert robot.pose[0] == 0.0 and robot.ground_speeds == (0.0, 0.0)  # spinning on ice
    assert robot.joint_speeds == pytest.approx((0.3, 0.3))


def first_moving_update(robot):
    """The update that applied the first command (odometry shows it from the next one)."""
    h = robot.history()
    return h["t"][np.flatnonzero(h["v"] > 0)[0] - 1]


@pytest.mark.parametrize("latency", [0.0, 0.05, 0.1, 0.25])
def test_command_latency_in_seconds(latency):
    robot = ideal(faults=Faults(command_latency=latency))
    robot.command(0.2, 0.0)
    robot.advance_to(NS_PER_S)
    # the first update strictly after the arrival (updates at 34, 67, 100, 134, ... ms)
    stamps = np.array([0.034, 0.067, 0.1, 0.134, 0.167, 0.2, 0.234, 0.267, 0.3])
    want = stamps[stamps > latency + 1e-12][0]
    assert first_moving_update(robot) == pytest.approx(want)


@pytest.mark.parametrize("ticks", [0, 1, 3])
def test_command_latency_in_ticks(ticks):
    robot = ideal(faults=Faults(command_latency_ticks=ticks))
    robot.command(0.2, 0.0)
    robot.advance_to(NS_PER_S)
    stamps = [0.034, 0.067, 0.1, 0.134]
    assert first_moving_update(robot) == pytest.approx(stamps[ticks])


def test_odometry_latency_in_seconds():
    robot = FaultyBurger("gazebo", faults=Faults(odometry_latency=0.1))
    robot.command(0.3, 0.0)
    for k in range(1, 51):
        robot.advance_to(k * TICK)
        stamps = np.rint(robot.history()["t"] * NS_PER_S)
        # the newest message that is at least 0.1 s old (the spawn message is there at once)
        old = stamps[stamps + 0.1 * NS_PER_S <= k * TICK]
        assert robot.odometry.stamp_ns == (old.max() if old.size else 0)
        assert robot.true_odometry.stamp_ns == stamps[-1]


def test_odometry_latency_in_ticks():
    robot = FaultyBurger("gazebo", faults=Faults(odometry_latency_ticks=3))
    robot.command(0.3, 0.0)
    for k in range(1, 51):
        robot.advance_to(k * TICK)
        stamps = np.rint(robot.history()["t"] * NS_PER_S)
        assert robot.odometry.stamp_ns == (stamps[-4] if len(stamps) > 4 else 0)


def test_closed_loop_passes_under_moderate_faults():
    faults = Faults(
        odom_noise=(0.01, 0.01, 0.005),
        wheel_scale=(1.0, 0.95),
        slip=SlipEpisode(5.0, 2.0, (0.5, 1.0)),
        command_latency=0.05,
        odometry_latency_ticks=1,
        drop_probability=0.1,
        seed=11,
    )
    result = run_mission(robot=FaultyBurger("gazebo", faults=faults))
    assert result.grade().vertices_reached == 4
    assert result.stopped


def test_is_nominal_and_describe():
    assert Faults().is_nominal and Faults().describe() == "no faults"
    f = Faults(wheel_scale=0.9, slip=SlipEpisode(1, 2, (0.5, 1)), drop_probability=0.1)
    assert not f.is_nominal and f.wheel_scale == (0.9, 0.9)
    assert "slip" in f.describe() and "10 % odometry dropped" in f.describe()
    assert f.to_dict()["slip"]["scale"] == [0.5, 1.0]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"odom_noise": (0.1, 0.1)}, "three standard deviations"),
        ({"odom_noise": (0.1, -0.1, 0.0)}, r"odom_noise\[1\] must be >= 0"),
        ({"wheel_scale": (1.0, float("nan"))}, "must be finite"),
        ({"wheel_scale": (1.0, 1.0, 1.0)}, "pair"),
        ({"command_latency": -0.1}, "command_latency must be >= 0"),
        ({"odometry_latency_ticks": 1.5}, "whole number"),
        ({"odometry_latency": 0.1, "odometry_latency_ticks": 2}, "not both"),
        ({"drop_probability": 1.0}, "drop_probability must be < 1"),
        ({"seed": -1}, "seed must be >= 0"),
        ({"seed": 1.5}, "whole number"),
        ({"slip": (1, 2, 3)}, "SlipEpisode"),
    ],
)
def test_bad_faults_are_named(kwargs, message):
    with pytest.raises(InputError, match=message):
        Faults(**kwargs)


def test_bad_slip_episode_and_robot_input():
    with pytest.raises(InputError, match="slip duration must be >= 0"):
        SlipEpisode(1.0, -2.0)
    with pytest.raises(InputError, match="faults must be"):
        FaultyBurger("gazebo", faults={"seed": 1})
    with pytest.raises(InputError, match="must be finite"):
        FaultyBurger("gazebo").command(float("nan"), 0.0)


def test_is_a_burger():
    assert isinstance(FaultyBurger(), Burger)


# -- the open-loop script against the closed loop (turtlesim2d.disturbances) -------------------


@pytest.fixture(scope="module")
def script():
    from turtlesim2d.disturbances import tune_open_loop

    return tune_open_loop()


def test_tuned_open_loop_passes_the_nominal_square_only(script):
    from turtlesim2d.disturbances import run_open_loop

    nominal = run_open_loop(script)
    assert nominal.passed and max(nominal.distances) < 0.05
    slipping = run_open_loop(script, faults=Faults(wheel_scale=(1.0, 0.98)))
    assert not slipping.passed and max(slipping.distances) > 0.5
    # it never reads odometry: noise and drops change nothing
    noisy = run_open_loop(script, faults=Faults(odom_noise=(0.1, 0.1, 0.1), drop_probability=0.5))
    np.testing.assert_array_equal(noisy.trajectory.x, nominal.trajectory.x)


def test_closed_loop_passes_every_fault_case_the_open_loop_fails_some(script):
    from turtlesim2d.disturbances import FAULT_CASES, compare_under_faults, format_comparison

    outcomes = compare_under_faults(script=script)
    closed = [o for o in outcomes if o.loop == "closed"]
    open_ = [o for o in outcomes if o.loop == "open"]
    assert [o.case for o in closed] == list(FAULT_CASES)
    assert all(o.passed for o in closed)
    failed = {o.case for o in open_ if not o.passed}
    assert {"right wheel slips 2 %", "both wheels slip 5 %"} <= failed
    assert "odometry noise 5 cm" not in failed
    table = format_comparison(outcomes)
    assert "right wheel slips 2 %" in table and "*" in table
    assert outcomes[0].to_dict()["loop"] == "closed"


def test_pass_map_shapes_and_the_open_loop_column(script):
    from turtlesim2d.disturbances import pass_map

    m = pass_map(slip=(1.0, 0.98), noise=(0.0, 0.02), seeds=2, script=script)
    assert np.array(m["closed_pass_rate"]).shape == (2, 2)
    assert m["closed_pass_rate"][0][0] == 1.0
    assert m["open_passed"] == [True, False]


def test_open_loop_script_checks_its_steps():
    from turtlesim2d.disturbances import OpenLoopScript

    s = OpenLoopScript(((3, 0.2, 0.0), (2, 0.0, 0.5)))
    assert s.ticks == 5 and s.commands()[3] == (0.0, 0.5)
    assert "turn" in s.describe()
    with pytest.raises(InputError, match="ticks >= 0"):
        OpenLoopScript(((1.5, 0.2, 0.0),))
    with pytest.raises(InputError, match="finite"):
        OpenLoopScript(((1, float("nan"), 0.0),))

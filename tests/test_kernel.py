"""The compiled mission (turtlesim2d.kernel) is the Python reference, value for value."""

import math
import zlib

import numpy as np
import pytest

from turtlesim2d import kernel
from turtlesim2d.angles import wrap_angle
from turtlesim2d.errors import InputError
from turtlesim2d.mission import run_mission

TRAJECTORY = ("t", "x", "y", "theta", "v", "omega")
COMMANDS = ("t", "v", "omega", "heading_error", "waypoint")


def assert_identical(a, b):
    for name in TRAJECTORY:
        np.testing.assert_array_equal(getattr(a.trajectory, name), getattr(b.trajectory, name))
    for name in COMMANDS:
        np.testing.assert_array_equal(getattr(a.commands, name), getattr(b.commands, name))
    assert a.visits == b.visits
    assert (a.mission_time, a.timed_out, a.stopped) == (b.mission_time, b.timed_out, b.stopped)
    assert a.profile == b.profile and a.gains == b.gains


def both(**kwargs):
    return run_mission(engine="compiled", **kwargs), run_mission(engine="python", **kwargs)


@pytest.mark.parametrize(
    "options",
    [
        {"profile": "gazebo"},
        {"profile": "burger"},
        {"profile": "gazebo", "wheel_rule": "simplified"},
        {"profile": "gazebo", "traction_limit": None},
        {"profile": "gazebo", "command_latency": 2},
        {"profile": "burger", "command_latency": 1, "command_timeout": 0.25},
        {"profile": "gazebo", "traction_limit": 0.5, "wheel_acceleration": 2.0},
        {"profile": "burger", "wheel_rule": "plugin", "clamp": False, "update_rate": 50.0},
    ],
    ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()),
)
def test_compiled_mission_is_the_python_mission(options):
    rng = np.random.default_rng(zlib.crc32(repr(sorted(options.items())).encode()))
    for kp, kd, kv, vmax in zip(
        rng.uniform(0.5, 16.0, 4),
        rng.uniform(-2.0, 5.0, 4),
        rng.uniform(0.3, 2.0, 4),
        rng.uniform(0.15, 1.0, 4),
        strict=True,
    ):
        assert_identical(*both(kp=kp, kd=kd, kv=kv, max_speed=vmax, **options))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"wrap_heading": False},
        {"dt": 0.07},
        {"dt": 0.7, "kp": 1.0, "kd": 0.0},  # the last tick lands after the limit
        {"time_limit": 33.3},
        {"waypoints": [(1.0, 1.0), (-1.0, 0.5)]},
        {"waypoints": [(2.0, 0.0), (2.0, 0.0), (0.0, 0.0)]},
        {"kp": 25.0, "kd": 0.0},  # unstable: chaotic, runs to the limit
        {"kp": 12.0, "kd": -1.5, "profile": "burger"},
    ],
)
def test_compiled_mission_agrees_on_unusual_settings(kwargs):
    assert_identical(*both(**kwargs))


def test_auto_engine_is_compiled_and_a_robot_runs_in_python():
    from turtlesim2d.model import Burger

    assert_identical(run_mission(), run_mission(engine="compiled"))
    assert_identical(run_mission(robot=Burger()), run_mission(engine="python"))
    with pytest.raises(InputError, match="engine must be"):
        run_mission(engine="fast")
    with pytest.raises(InputError, match="leave robot out"):
        run_mission(engine="compiled", robot=Burger())


def test_py_hypot_is_cpythons_hypot():
    rng = np.random.default_rng(3)
    tiny, big = 2.0**-1022, 2.0**1022
    edges = [tiny, math.nextafter(tiny, 0.0), math.nextafter(tiny, 1.0), big]
    edges += [math.nextafter(big, 0.0), math.nextafter(big, math.inf), 2.0**1023, 1.7e308]
    legs = np.concatenate(
        [
            rng.uniform(-5.0, 5.0, (20000, 2)),
            rng.normal(0.0, 1e-3, (5000, 2)),
            np.exp(rng.uniform(-700.0, 700.0, (5000, 2))) * rng.choice([-1.0, 1.0], (5000, 2)),
            [[0.0, 0.0], [-0.0, 3.0], [5e-324, 5e-324], [1e-310, 3e-310], [1e308, 1e308]],
            [[math.inf, math.nan], [math.nan, 1.0], [-math.inf, 2.0]],
            # the ends of the exponent read off the bits (normal numbers below 2**1022)
            # and just past them
            [[v, w] for v in edges for w in (0.0, v, 0.5 * v, 1.0)],
        ]
    )
    for x, y in legs:
        expected = math.hypot(x, y)
        got = kernel.py_hypot(x, y)
        assert got == expected or (math.isnan(got) and math.isnan(expected)), (x, y)


def test_fast_wrap_is_wrap_angle():
    rng = np.random.default_rng(4)
    pi = math.pi
    special = [0.0, -0.0, pi, -pi, 2 * pi, -2 * pi, 3 * pi, -3 * pi, 9.0, -9.0]
    special += [math.nextafter(v, d) for v in (pi, -pi, 9.0, -9.0) for d in (0.0, 20.0)]
    angles = np.concatenate([special, rng.uniform(-12.0, 12.0, 20000), rng.normal(0, 300, 2000)])
    for a in angles:
        assert kernel._wrap(a) == wrap_angle(float(a)), a


def test_sincos_is_sin_and_cos():
    # _arc takes cos and sin of the heading from one sincos call
    rng = np.random.default_rng(6)
    for h in np.concatenate([rng.uniform(-10, 10, 5000), rng.normal(0, 1e3, 1000)]):
        x, y, _, _ = kernel._arc(0.0, 0.0, h, 1.0, 0.0, 1.0, kernel._MEMO0)
        assert (x, y) == (math.cos(h), math.sin(h))


def test_arc_short_cuts_are_arc_step():
    # the memo carried from arc to arc (repeated half-angles and headings) and the turn in
    # place (v == 0) give arc_step's bits
    from turtlesim2d.model import arc_step

    rng = np.random.default_rng(7)
    memo = kernel._MEMO0
    pose = ref = (0.0, 0.0, 0.0)
    speeds = [0.0, 0.0, 0.22, -0.1, 1e-9]
    rates = [0.0, 1.5, -2.84, 1e-6, 0.3]
    for _ in range(6000):
        v = speeds[rng.integers(len(speeds))] if rng.random() < 0.8 else rng.normal(0, 0.2)
        w = rates[rng.integers(len(rates))] if rng.random() < 0.8 else rng.normal(0, 2.0)
        dt = [0.001, 0.033, 0.034][rng.integers(3)]
        *pose, memo = kernel._arc(*pose, v, w, dt, memo)
        ref = arc_step(*ref, v, w, dt)
        assert tuple(pose) == ref


def test_schedule_is_the_robots_update_clock():
    from turtlesim2d.model import Burger

    fcfg, icfg = kernel.configure(
        Burger().profile,
        Burger().geometry,
        dt=0.1,
        time_limit=3.0,
        align_tolerance=0.02,
        stop_tolerance=0.03,
        stopped_speed=1e-3,
    )
    ev_ns, ev_t, ev_dt, ev_update, _ = kernel.schedule(fcfg, icfg)
    robot = Burger()
    stamps = [m.stamp_ns for m in robot.advance_to(3_000_000_000)]
    assert ev_ns[ev_update].tolist() == stamps
    ticks = set(range(100_000_000, 3_000_000_001, 100_000_000))
    assert ticks <= set(ev_ns.tolist())
    np.testing.assert_array_equal(ev_t, ev_ns / 1e9)
    assert ev_dt.sum() == pytest.approx(3.0)

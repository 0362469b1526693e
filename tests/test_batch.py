"""The vectorised batch agrees with run_mission (and its grade) mission by mission."""

import json
import math

import numpy as np
import pytest

import turtlesim2d.batch as batch_module
from turtlesim2d.batch import run_batch
from turtlesim2d.errors import InputError
from turtlesim2d.faults import Faults, FaultyBurger, SlipEpisode
from turtlesim2d.mission import run_mission

from seed_numbers import POINTS_AUTOGRADED, TOLERANCE

#: Gain sets known to time out without being chaotic (they settle into a stuck turn).
STUCK = [(8.5, 0.0), (10.0, -1.0), (12.0, 2.0)]


def single(kp, kd, kv=1.0, max_speed=0.5, waypoints=None, robot=None, profile="gazebo"):
    kwargs = {} if waypoints is None else {"waypoints": waypoints}
    if robot is None:  # the reference: Navigator and Burger in Python
        kwargs["engine"] = "python"
    result = run_mission(
        kp=kp, kd=kd, kv=kv, max_speed=max_speed, profile=profile, robot=robot, **kwargs
    )
    return result, result.grade()


def assert_same(batch, i, result, grade):
    """Row ``i`` of the batch is the single mission, value for value."""
    times = [np.nan if v.time is None else v.time for v in result.visits]
    np.testing.assert_array_equal(batch.visit_time[i], times)
    np.testing.assert_array_equal(batch.visit_distance[i], [v.distance for v in result.visits])
    assert batch.mission_time[i] == result.mission_time
    assert batch.timed_out[i] == result.timed_out
    assert batch.stopped[i] == result.stopped
    assert list(batch.vertex_reached[i]) == [v.reached for v in grade.vertices]
    np.testing.assert_array_equal(
        batch.vertex_time[i], [np.nan if v.time is None else v.time for v in grade.vertices]
    )
    np.testing.assert_array_equal(
        batch.vertex_distance[i], [v.min_distance for v in grade.vertices]
    )
    assert batch.vertices_reached[i] == grade.vertices_reached
    assert batch.score[i] == grade.score


@pytest.mark.parametrize("profile", ["gazebo", "burger"])
def test_batch_agrees_with_run_mission_on_random_gains(profile):
    rng = np.random.default_rng(2024 if profile == "gazebo" else 7)
    n = 10
    kp = rng.uniform(0.5, 8.0 if profile == "gazebo" else 19.0, n)
    kd = rng.uniform(-2.0, 4.0, n)
    kv = rng.uniform(0.3, 2.0, n)
    vmax = rng.uniform(0.15, 1.0, n)
    if profile == "gazebo":  # and missions that time out
        kp = np.concatenate([kp, [g[0] for g in STUCK]])
        kd = np.concatenate([kd, [g[1] for g in STUCK]])
        kv = np.concatenate([kv, np.ones(len(STUCK))])
        vmax = np.concatenate([vmax, np.full(len(STUCK), 0.5)])
    batch = run_batch(kp, kd, kv=kv, max_speed=vmax, profile=profile)
    assert len(batch) == kp.size
    for i in range(kp.size):
        assert_same(batch, i, *single(kp[i], kd[i], kv[i], vmax[i], profile=profile))
    # the set is not trivial: missions end at many different times, some time out
    assert len(set(batch.mission_time.tolist())) > 5
    if profile == "gazebo":
        assert batch.timed_out[-len(STUCK) :].all()
        assert (batch.vertices_reached[-len(STUCK) :] < 4).all()


@pytest.mark.parametrize(
    "faults",
    [
        Faults(odom_noise=(0.02, 0.02, 0.01)),
        Faults(drop_probability=0.3),
        Faults(wheel_scale=(1.0, 0.93), slip=SlipEpisode(5.0, 3.0, (0.4, 1.0))),
        Faults(odom_noise=(0.01, 0.01, 0.005), drop_probability=0.2, wheel_scale=0.95),
    ],
    ids=["noise", "drops", "slip", "all"],
)
@pytest.mark.parametrize("profile", ["gazebo", "burger"])
def test_batch_agrees_with_faulty_burger_seed_by_seed(faults, profile):
    seeds = np.array([0, 1, 5])
    batch = run_batch(3.0, 0.5, profile=profile, faults=faults, seeds=seeds)
    for i, seed in enumerate(seeds):
        robot = FaultyBurger(profile, faults=faults.with_seed(int(seed)))
        assert_same(batch, i, *single(3.0, 0.5, robot=robot))


@pytest.mark.parametrize(
    "waypoints",
    [
        [(1.0, 1.0), (-1.0, 0.5)],
        [(0.05, 0.0), (1.0, 0.0), (1.0, 0.08)],  # start rule, overlapping tolerances
        [(2.0, 0.0), (2.0, 0.0), (0.0, 0.0)],  # a repeated waypoint
        [(0.5, 0.0)],
    ],
)
def test_grading_rules_on_unusual_waypoints(waypoints):
    kp = np.array([2.0, 5.0, 12.0])
    kd = np.array([0.5, 1.0, 2.0])
    batch = run_batch(kp, kd, waypoints=waypoints)
    for i in range(3):
        assert_same(batch, i, *single(kp[i], kd[i], waypoints=waypoints))


def test_threads_and_groups_do_not_change_the_results(monkeypatch):
    kp, kd = np.meshgrid([1.0, 3.0, 6.0, 11.0], [-1.0, 0.5, 3.0])
    limit = 70.0  # some missions end, some are cut
    reference = run_batch(kp, kd, time_limit=limit, workers=1)
    monkeypatch.setattr(batch_module, "GROUP", 5)
    threaded = run_batch(kp, kd, time_limit=limit, workers=2)
    assert reference.timed_out.any() and not reference.timed_out.all()
    for name in (
        "mission_time",
        "visit_time",
        "visit_distance",
        "vertex_time",
        "vertex_reached",
        "vertex_distance",
    ):
        np.testing.assert_array_equal(getattr(threaded, name), getattr(reference, name))


def test_chaotic_gains_agree_too():
    # unstable loops: tiny differences would grow, so only an exact transcription agrees
    rng = np.random.default_rng(5)
    kp = rng.uniform(9.0, 20.0, 6)
    kd = rng.uniform(-2.0, 0.0, 6)
    batch = run_batch(kp, kd)
    assert batch.timed_out.all()
    for i in range(kp.size):
        assert_same(batch, i, *single(kp[i], kd[i]))


def test_broadcasting_and_result_helpers():
    batch = run_batch([[2.0], [25.0]], [0.0, 1.0], profile="burger")
    assert len(batch) == 4
    np.testing.assert_array_equal(batch.kp, [2.0, 2.0, 25.0, 25.0])
    np.testing.assert_array_equal(batch.kd, [0.0, 1.0, 0.0, 1.0])
    assert batch.passed.all() and (batch.score == POINTS_AUTOGRADED).all()
    assert (batch.worst_error < TOLERANCE).all()
    row = batch.row(2)
    json.dumps(row, allow_nan=False)
    assert row["kp"] == 25.0 and row["vertices_reached"] == 4 and len(row["visits"]) == 4
    assert batch.stats["mission_ticks"] > 0


def test_progress_counts_every_mission(monkeypatch):
    monkeypatch.setattr(batch_module, "GROUP", 2)
    seen = []
    run_batch([2.0, 3.0, 4.0, 5.0, 6.0], 0.5, progress=seen.append, time_limit=30.0, workers=1)
    assert sum(seen) == 5 and len(seen) >= 2


def test_finished_missions_stop_costing_ticks():
    fast = run_batch([2.0], 0.5)
    both = run_batch([2.0, 12.0], [0.5, 2.0])  # the second runs the full 240 s
    ticks_fast = round(fast.mission_time[0] * 10)
    assert fast.stats["mission_ticks"] == ticks_fast
    assert both.stats["mission_ticks"] == ticks_fast + 2400


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"kp": [1.0, math.nan], "kd": 0.0}, "kp must be finite"),
        ({"kp": [1.0, 2.0], "kd": [0.0, 1.0, 2.0]}, "must broadcast"),
        ({"kp": 1.0, "kd": 0.0, "max_speed": 0.0}, "max_speed must be positive"),
        ({"kp": 1.0, "kd": 0.0, "workers": 0}, "workers must be"),
        ({"kp": 1.0, "kd": 0.0, "seeds": [-1]}, "seeds must be"),
        ({"kp": 1.0, "kd": 0.0, "faults": Faults(command_latency=0.1)}, "latency"),
        ({"kp": 1.0, "kd": 0.0, "faults": {"seed": 1}}, "faults must be"),
        ({"kp": 1.0, "kd": 0.0, "profile": "gazeb"}, "unknown profile"),
        ({"kp": 1.0, "kd": 0.0, "waypoints": []}, "waypoint list is empty"),
        ({"kp": 1.0, "kd": 0.0, "dt": 0.0}, "dt must be"),
        ({"kp": 1.0, "kd": 0.0, "tolerance": -1.0}, "tolerance must be"),
    ],
)
def test_bad_input_is_named(kwargs, message):
    with pytest.raises(InputError, match=message):
        run_batch(**kwargs)


def test_one_faults_per_mission():
    faults = [
        Faults(odom_noise=(0.03, 0.03, 0.01), seed=4),
        Faults(wheel_scale=(1.0, 0.9)),
        Faults(drop_probability=0.4, seed=2),
        Faults(),
    ]
    batch = run_batch(2.5, 0.5, faults=faults * 2, kv=np.repeat([1.0, 0.7], 4))
    assert batch.faults == tuple(faults * 2)
    for i, f in enumerate(faults * 2):
        kv = 1.0 if i < 4 else 0.7
        assert_same(batch, i, *single(2.5, 0.5, kv=kv, robot=FaultyBurger("gazebo", faults=f)))
    with pytest.raises(InputError, match="same slip episode"):
        run_batch(2.0, 0.5, faults=[Faults(slip=SlipEpisode(1.0, 1.0)), Faults()])
    with pytest.raises(InputError, match="must broadcast"):
        run_batch([1.0, 2.0, 3.0], 0.5, faults=[Faults(), Faults()])

"""Robustness grading: the verdict under an ensemble of plausible Gazebo behaviours."""

import json
import math
from pathlib import Path

import matplotlib
import numpy as np
import pytest

from turtlesim2d.errors import InputError
from turtlesim2d.faults import FaultyBurger
from turtlesim2d.grading import grade
from turtlesim2d.mission import Gains, Navigator, run_mission
from turtlesim2d.model import NS_PER_S, Burger
from turtlesim2d.robust import (
    ODOM_NOISE,
    Robustness,
    Variant,
    ensemble,
    plot_robustness,
    robust_mission,
    robust_run,
    robust_script,
    robustness_markdown,
    robustness_table,
)
from turtlesim2d.trajectory import Trajectory

from seed_numbers import SQUARE, TOLERANCE

matplotlib.use("Agg")

#: Drives at 1 m/s with a high heading gain: passes the nominal model, not all of them.
MARGINAL = {"kp": 8.0, "kd": 2.0, "kv": 1.0, "max_speed": 1.0}


@pytest.fixture(scope="module")
def robust():
    return robust_mission()


@pytest.fixture(scope="module")
def fragile():
    return robust_mission(**MARGINAL)


# -- the ensemble ------------------------------------------------------------------------


def test_the_default_ensemble_has_the_nominal_profile_first_and_twelve_distinct_variants():
    variants = ensemble()
    assert len(variants) == 12
    assert variants[0].is_nominal and variants[0].profile().traction_limit == 0.9
    assert len({v.name for v in variants}) == 12
    rules = {v.wheel_rule for v in variants}
    latencies = {v.command_latency for v in variants}
    tractions = {v.traction_limit for v in variants}
    assert rules == {"plugin", "simplified"}
    assert latencies == {0, 1}
    assert tractions == {0.9, None, 0.78}
    noisy = [v for v in variants if v.has_noise]
    assert len(noisy) == 3 and all(v.odom_noise == ODOM_NOISE for v in noisy)
    assert len({v.noise_seed for v in noisy}) == 3


def test_noise_seeds_follow_the_seed():
    assert [v.noise_seed for v in ensemble(5)] == [v.noise_seed for v in ensemble(5)]
    assert [v.noise_seed for v in ensemble(5)][-3:] != [v.noise_seed for v in ensemble(6)][-3:]
    assert len(ensemble(noise_draws=0)) == 9


def test_a_variant_builds_the_robot_it_describes():
    plain = Variant(wheel_rule="simplified", command_latency=1, traction_limit=None).robot()
    assert type(plain) is Burger
    assert plain.profile.wheel_rule == "simplified"
    assert plain.profile.command_latency == 1
    assert plain.profile.traction_limit is None
    noisy = ensemble(3)[-1].robot()
    assert isinstance(noisy, FaultyBurger)
    assert noisy.faults.odom_noise == ODOM_NOISE
    # the controller sees noise, the truth stays exact
    noisy.command(0.2, 0.0)
    noisy.advance_to(2 * NS_PER_S)
    x, y, _ = noisy.pose
    assert abs(noisy.odometry.x - x) > 0 or abs(noisy.odometry.y - y) > 0
    assert abs(noisy.odometry.x - x) < 0.05


def test_descriptions_say_how_a_variant_differs_from_the_nominal():
    assert Variant().describe() == "the model is the nominal one"
    assert Variant(traction_limit=None).describe() == "the wheels do not slip"
    assert "slip more" in Variant(traction_limit=0.78).describe()
    assert "1 plugin update later" in Variant(command_latency=1).describe()
    assert "stale accumulator" in Variant(wheel_rule="simplified").describe()
    assert "noisy" in ensemble()[-1].describe()


@pytest.mark.parametrize(
    "kwargs",
    [
        {"wheel_rule": "ideal"},
        {"command_latency": 7},
        {"traction_limit": -1.0},
        {"odom_noise": (0.01, 0.01)},
        {"odom_noise": (0.01, 0.01, -0.1), "noise_seed": 1},
        {"odom_noise": (0.01, 0.01, 0.01)},  # noise without a seed
    ],
)
def test_bad_variants_are_refused(kwargs):
    with pytest.raises(InputError):
        Variant(**kwargs)


@pytest.mark.parametrize("seed", [-1, 1.5, True, "0"])
def test_bad_seeds_are_refused(seed):
    with pytest.raises(InputError):
        ensemble(seed)
    with pytest.raises(InputError):
        robust_mission(seed=seed)


# -- verdicts ------------------------------------------------------------------------------


def test_the_kits_default_gains_are_robust_under_every_variant(robust):
    assert robust.robust
    assert robust.summary == "4/4 under 12 of 12 variants"
    assert robust.verdict == "4/4"
    for spread in robust.vertices:
        assert spread.passed == 12
        assert spread.worst_distance < 0.06  # with margin, not by luck
    assert robust.margin > 0.04
    assert robust.reasons == ()
    for r in robust.results:
        assert r.grade.vertices_reached == 4 and r.grade.on_time


def test_a_fast_high_gain_controller_is_flagged_fragile_with_the_vertex_and_variant(fragile):
    assert fragile.grade.vertices_reached == 4  # the nominal model passes it...
    assert not fragile.robust  # ...but not every plausible Gazebo does
    k = len(fragile.agreeing)
    assert 0 < k < 12
    assert fragile.summary.startswith(f"fragile: 4/4 under {k} of 12; [")
    # the first vertex that some variant misses is named, with the distance and the variant
    first_bad = next(s for s in fragile.vertices if s.passed < 12)
    name = f"[{first_bad.target[0]:g},{first_bad.target[1]:g}]"
    assert name in fragile.summary
    assert first_bad.worst_distance > TOLERANCE
    assert f"{first_bad.worst_distance:.2f} m" in fragile.summary
    assert first_bad.worst_variant.describe() in fragile.summary
    assert not first_bad.worst_variant.is_nominal
    # the worst variant really misses that vertex by that much
    k_index = fragile.vertices.index(first_bad)
    worst = next(r for r in fragile.results if r.variant == first_bad.worst_variant)
    assert not worst.grade.vertices[k_index].reached
    assert worst.grade.vertices[k_index].min_distance == first_bad.worst_distance
    assert all(
        r.grade.vertices[k_index].min_distance <= first_bad.worst_distance for r in fragile.results
    )


def test_counts_per_vertex_match_the_individual_grades(fragile):
    for k, spread in enumerate(fragile.vertices):
        assert spread.passed == sum(r.grade.vertices[k].reached for r in fragile.results)
        assert spread.n_variants == 12
    assert len(fragile.agreeing) + len(fragile.disagreeing) == 12
    assert fragile.nominal in fragile.agreeing


def test_the_ensemble_is_deterministic_for_a_seed():
    a = robust_mission(**MARGINAL, seed=11).to_dict()
    b = robust_mission(**MARGINAL, seed=11).to_dict()
    assert json.dumps(a) == json.dumps(b)
    c = robust_mission(**MARGINAL, seed=12).to_dict()
    seeds_a = [v["noise_seed"] for v in a["variants"]]
    seeds_c = [v["noise_seed"] for v in c["variants"]]
    assert seeds_a[:9] == seeds_c[:9] and seeds_a[9:] != seeds_c[9:]


def test_worker_processes_give_the_same_answer_in_the_same_order():
    variants = ensemble(2)[::3]  # four variants, two of them noisy-free model variants
    serial = robust_mission(**MARGINAL, variants=variants, workers=1)
    parallel = robust_mission(**MARGINAL, variants=variants, workers=2)
    assert json.dumps(serial.to_dict()) == json.dumps(parallel.to_dict())
    for s, p in zip(serial.results, parallel.results, strict=True):
        assert np.array_equal(s.trajectory.x, p.trajectory.x)


def test_a_stop_rule_on_the_true_distance_is_not_fragile_in_any_model_variant():
    # A navigator that stops only once within 0.09 m (approaching head-on): coasting after
    # the stop brings it closer, so no kinematic variant can push a vertex past 0.1 m.
    def run(robot):
        nav = Navigator(SQUARE, Gains(stop_tolerance=0.09))
        tick = 0
        while tick < 2400 and not (nav.phase == "done" and abs(robot.odometry.v) < 1e-3):
            o = robot.odometry
            robot.command(*nav.step(o.x, o.y, o.theta))
            tick += 1
            robot.advance_to(tick * NS_PER_S // 10)
        return grade(Trajectory(**robot.history()), mission_time=tick / 10)

    r = robust_run(run, noise_draws=0, subject="stop within 0.09 m")
    assert r.robust and r.summary == "4/4 under 9 of 9 variants"
    assert all(0.06 < s.worst_distance < 0.09 for s in r.vertices)
    assert r.margin < 0.04  # robust, but with a thin margin, and the table shows it
    assert r.subject == "stop within 0.09 m"


def test_a_hand_made_ensemble_takes_its_first_variant_as_nominal():
    variants = [Variant(traction_limit=None), Variant()]
    r = robust_mission(variants=variants)
    assert r.nominal.variant == variants[0]
    assert r.seed == 0 and r.n_variants == 2
    with pytest.raises(InputError):
        robust_mission(variants=[])
    with pytest.raises(InputError):
        robust_mission(variants=[{"wheel_rule": "plugin"}])


def test_run_must_return_a_mission_result_or_a_grade():
    with pytest.raises(InputError, match="MissionResult or a Grade"):
        robust_run(lambda robot: 42, variants=[Variant()])
    with pytest.raises(InputError):
        robust_run("not callable")


def test_run_accepts_a_mission_result():
    r = robust_run(lambda robot: run_mission(robot=robot), variants=ensemble()[:2])
    assert r.summary == "4/4 under 2 of 2 variants"
    assert r.nominal.trajectory is not None


@pytest.mark.parametrize("workers", [0, -1, 1.5])
def test_bad_worker_counts_are_refused(workers):
    with pytest.raises(InputError):
        robust_mission(variants=[Variant()], workers=workers)


# -- output --------------------------------------------------------------------------------


def test_json_has_the_robustness_object(fragile):
    d = fragile.to_dict()
    text = json.dumps(d, allow_nan=False)
    assert json.loads(text) == d
    assert d["n_variants"] == 12 and d["robust"] is False
    assert d["summary"] == fragile.summary
    assert len(d["variants"]) == 12 and d["variants"][0]["name"] == "plugin, slip 0.9"
    names = {v["name"] for v in d["variants"]}
    for vertex in d["vertices"]:
        assert set(vertex) >= {"target", "passed", "worst_distance", "worst_variant"}
        assert vertex["worst_variant"] in names
    assert [v["passed"] for v in d["vertices"]] == [s.passed for s in fragile.vertices]
    assert sum(v["agrees"] for v in d["variants"]) == d["agreeing"]
    assert "wall_time" not in d  # not deterministic


def test_the_variant_table_shows_every_variant_and_marks_misses(fragile):
    text = fragile.table()
    lines = text.splitlines()
    assert lines[0].startswith("variant") and "[4,4]" in lines[0]
    for r in fragile.results:
        assert any(line.startswith(r.variant.name + " ") for line in lines)
    assert "*" in text and "NO" in text
    assert lines[-1] == fragile.summary
    assert str(fragile) == text


def test_the_comparison_table_puts_controllers_side_by_side(robust, fragile):
    text = robustness_table({"default gains": robust, "Kp=8, Kd=2, 1 m/s": fragile})
    rows = {line.split("  ")[0]: line for line in text.splitlines()}
    assert rows["default gains"].rstrip().endswith("yes")
    assert rows["Kp=8, Kd=2, 1 m/s"].rstrip().endswith("NO")
    assert f"default gains: {robust.summary}" in text
    with pytest.raises(InputError):
        robustness_table({})
    with pytest.raises(InputError):
        robustness_table({"x": 1})


def test_the_plot_draws_one_path_per_variant(fragile):
    import matplotlib.pyplot as plt

    ax = plot_robustness(fragile)
    try:
        paths = [line for line in ax.lines if len(line.get_xdata()) > 10]
        assert len(paths) == 12
        red = [line for line in paths if line.get_color() == "C3"]
        assert len(red) == len(fragile.disagreeing)
        assert ax.get_title().startswith("fragile")
    finally:
        plt.close(ax.figure)
    bare = robust_mission(variants=[Variant()], keep_trajectories=False)
    with pytest.raises(InputError, match="keep_trajectories"):
        plot_robustness(bare)


def test_an_empty_result_is_refused():
    with pytest.raises(InputError):
        Robustness(results=())


def test_margin_is_tolerance_minus_the_worst_distance(robust):
    worst = max(s.worst_distance for s in robust.vertices)
    assert math.isclose(robust.margin, TOLERANCE - worst)


# -- student scripts -------------------------------------------------------------------------

SCRIPTS = Path(__file__).parent / "scripts"


@pytest.fixture(scope="module")
def fragile_script():
    return robust_script(SCRIPTS / "robust_fast_late_brake.py")


def test_a_script_that_drives_fast_and_brakes_late_is_flagged_fragile(fragile_script):
    r = fragile_script
    assert r.grade.vertices_reached == 4 and not r.robust
    assert r.summary.startswith(f"fragile: 4/4 under {len(r.agreeing)} of 12; [4,4] is missed")
    spread = r.vertices[1]
    assert spread.passed < 12 and spread.worst_distance > TOLERANCE
    assert spread.worst_variant.describe() in r.summary
    assert f"{spread.worst_distance:.2f} m" in r.summary
    missing = [x for x in r.results if not x.grade.vertices[1].reached]
    assert spread.worst_variant in [x.variant for x in missing]
    d = r.to_dict()
    assert d["vertices"][1]["worst_variant"] == spread.worst_variant.name
    assert d["subject"].endswith("robust_fast_late_brake.py")


def test_a_two_minute_script_with_margin_is_robust():
    r = robust_script(SCRIPTS / "robust_slow_margin.py")
    assert r.summary == "4/4 under 12 of 12 variants"
    assert 100 < r.grade.mission_time < 150  # the seed's "about two minutes"
    assert all(s.worst_distance < 0.06 for s in r.vertices)


def test_the_script_ensemble_is_deterministic_for_a_seed():
    noisy = ensemble(4)[-2:]
    a = robust_script(SCRIPTS / "robust_fast_late_brake.py", variants=noisy)
    b = robust_script(SCRIPTS / "robust_fast_late_brake.py", variants=noisy, workers=1)
    assert json.dumps(a.to_dict()) == json.dumps(b.to_dict())
    # and the noise reaches the script: its runs differ from the noiseless nominal one
    nominal = robust_script(SCRIPTS / "robust_fast_late_brake.py", variants=[Variant()])
    distances = [v["min_distances"] for v in a.to_dict()["variants"]]
    assert nominal.to_dict()["variants"][0]["min_distances"] not in distances


def test_robust_script_refuses_what_it_sets_itself(tmp_path):
    with pytest.raises(InputError, match="no such script"):
        robust_script(tmp_path / "missing.py")
    for option in ("profile", "traction_limit", "faults", "ros"):
        with pytest.raises(InputError, match=option):
            robust_script(SCRIPTS / "robust_slow_margin.py", **{option: None})


def test_the_markdown_table_has_one_row_per_variant_and_marks_misses(robust, fragile):
    text = robustness_markdown(fragile)
    rows = [
        line
        for line in text.splitlines()
        if line.startswith("| plugin") or line.startswith("| simplified")
    ]
    assert len(rows) == 12
    assert sum("**no**" in row for row in rows) == len(fragile.disagreeing)
    assert "✗" in text and text.endswith(f"**{fragile.summary}**")
    both = robustness_markdown({"kit": robust, "fast": fragile})
    assert "| kit | 4/4 | 12/12 |" in both and "| fast | 4/4 |" in both
    with pytest.raises(InputError):
        robustness_markdown({})


# -- the command line ------------------------------------------------------------------------


def run_cli(capsys, *argv):
    from turtlesim2d.cli import main

    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_mission_robust_prints_the_table_and_the_summary(capsys):
    code, out, _ = run_cli(
        capsys, "mission", "--robust", "--kp", "8", "--kd", "2", "--max-speed", "1"
    )
    assert code == 0
    lines = out.splitlines()
    assert lines[-1].startswith("fragile: 4/4 under 9 of 12; [4,4] is missed by up to")
    assert any(line.startswith("plugin, slip 0.78 ") for line in lines)


def test_cli_mission_robust_json_carries_the_robustness_object(capsys):
    code, out, _ = run_cli(capsys, "mission", "--robust", "--json", "--seed", "3")
    assert code == 0
    data = json.loads(out)
    rob = data["robustness"]
    assert rob["summary"] == "4/4 under 12 of 12 variants" and rob["seed"] == 3
    assert [v["passed"] for v in rob["vertices"]] == [12, 12, 12, 12]
    assert rob["variants"][-1]["noise_seed"] == ensemble(3)[-1].noise_seed
    assert data["vertices_reached"] == 4  # the nominal grade's fields stay where they were


def test_cli_grade_script_robust_json(capsys):
    script = SCRIPTS / "robust_fast_late_brake.py"
    code, out, _ = run_cli(capsys, "grade", str(script), "--robust", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["status"] == "finished" and data["vertices_reached"] == 4
    assert data["robustness"]["robust"] is False
    assert data["robustness"]["vertices"][1]["worst_variant"] == "plugin, no slip"
    assert data["robustness"]["summary"].startswith("fragile: 4/4 under 10 of 12; [4,4]")


@pytest.mark.parametrize(
    "argv",
    [
        ["grade", str(SCRIPTS.parent / "data" / "seed_sparse.csv"), "--robust"],
        ["grade", str(SCRIPTS), "--robust", "--ros"],  # a folder --robust runs in-process
        ["grade", str(SCRIPTS / "robust_slow_margin.py"), "--robust", "--ros"],
        ["grade", str(SCRIPTS / "robust_slow_margin.py"), "--robust", "--profile", "burger"],
        ["mission", "--robust", "--profile", "burger"],
    ],
)
def test_cli_robust_refuses_what_it_cannot_do(capsys, argv):
    code, out, err = run_cli(capsys, *argv)
    assert code == 2 and out == ""
    assert "--robust" in err and "Traceback" not in err and len(err.splitlines()) == 1


def test_cli_seed_must_be_a_whole_number(capsys):
    for bad in ("-1", "1.5", "x"):
        with pytest.raises(SystemExit) as exc:
            run_cli(capsys, "mission", "--robust", "--seed", bad)
        assert exc.value.code == 2

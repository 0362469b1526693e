"""Gain sweeps: the maps match single missions, the files and the command line."""

import csv
import json
from pathlib import Path

import matplotlib
import numpy as np
import pytest

from turtlesim2d.analysis import is_stable
from turtlesim2d.cli import main
from turtlesim2d.errors import InputError
from turtlesim2d.mission import run_mission
from turtlesim2d.runtime import grade_script
from turtlesim2d.sweep import ScriptRuns, grid_axis, sweep, sweep_script

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def small():
    # Kp 12 times out under the gazebo wheel ramp although the linear loop is stable there
    return sweep(kp=(2.0, 12.0, 3), kd=(0.0, 1.0, 2), time_limit=120.0, workers=1)


def test_maps_are_laid_out_kd_by_kp_and_match_single_missions(small):
    assert small.score.shape == (2, 3)
    for r, kd in enumerate(small.kd):
        for c, kp in enumerate(small.kp):
            result = run_mission(kp=kp, kd=kd, time_limit=120.0)
            grade = result.grade()
            assert small.mission_time[r, c] == result.mission_time
            assert small.score[r, c] == grade.score
            assert small.vertices_reached[r, c] == grade.vertices_reached
            worst = max(v.min_distance for v in grade.vertices)
            assert small.worst_error[r, c] == pytest.approx(worst, abs=1e-9)
    assert small.passed[:, :2].all()
    assert small.timed_out[:, 2].all() and small.stable[:, 2].all()


def test_summary_counts_and_fastest(small):
    s = small.summary()
    assert s["missions"] == 6 and s["passed"] == 4 and s["timed_out"] == 2
    assert s["failed_inside_jury"] == 2 and s["passed_outside_jury"] == 0
    t = np.where(small.passed, small.mission_time, np.inf)
    assert s["fastest"]["mission_time"] == t.min()
    assert s["jury_stable"] == int(is_stable(*np.meshgrid(small.kp, small.kd)).sum())


def test_files(small, tmp_path):
    for name in ("s.png", "s.svg", "s.json", "s.csv", "s.npz"):
        assert small.save(tmp_path / "sub" / name).stat().st_size > 0
    data = json.loads((tmp_path / "sub" / "s.json").read_text())
    assert data["maps"]["score"] == small.score.tolist()
    assert data["rows"] == "kd" and len(data["maps"]["mission_time"]) == 2
    with open(tmp_path / "sub" / "s.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 6 and float(rows[2]["kp"]) == 12.0
    assert int(rows[2]["timed_out"]) == 1
    npz = np.load(tmp_path / "sub" / "s.npz")
    np.testing.assert_array_equal(npz["score"], small.score)
    with pytest.raises(InputError, match="ending in"):
        small.save(tmp_path / "s.txt")


def test_grid_axis_and_bad_grids():
    assert grid_axis("kp", (1, 3, 3)).tolist() == [1.0, 2.0, 3.0]
    assert grid_axis("kd", (5, 9, 1)).tolist() == [5.0]
    with pytest.raises(InputError, match="whole number"):
        grid_axis("kp", (0, 1, 2.5))
    with pytest.raises(InputError, match="whole number"):
        grid_axis("kp", (0, 1, 0))
    with pytest.raises(InputError, match="three numbers"):
        grid_axis("kp", (0, 1))
    with pytest.raises(InputError, match="finite"):
        sweep(kp=np.array([1.0, np.nan]), kd=(0, 1, 2))


def test_cli_sweep_text_json_and_files(tmp_path, capsys):
    fig = tmp_path / "sweep.png"
    data = tmp_path / "sweep.json"
    argv = ["sweep", "--kp", "2", "4", "2", "--kd", "0", "1", "2", "--profile", "burger"]
    assert main([*argv, "-o", str(fig), "-o", str(data)]) == 0
    out = capsys.readouterr().out
    assert "4 pass" in out and f"wrote {fig}" in out
    assert fig.stat().st_size > 0 and json.loads(data.read_text())["profile"] == "burger"
    assert main([*argv, "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["summary"]["passed"] == 4 and printed["files"] == []


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--kp", "1", "2", "0.5"], "N must be a whole number"),
        (["-o", "out.txt"], "must end in"),
    ],
)
def test_cli_sweep_bad_input_exits_2(argv, message, capsys):
    assert main(["sweep", "--kd", "0", "1", "1", "--kp", "1", "2", "1", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_cli_sweep_checks_its_output_folder_before_the_grid(tmp_path, capsys, monkeypatch):
    # a folder that cannot be made (a file stands in its place) fails at once, before any
    # mission is flown, naming the option and the folder
    import turtlesim2d.sweep as sweep_module

    (tmp_path / "taken").write_text("a file, not a folder")
    flown = []
    monkeypatch.setattr(sweep_module, "run_batch", lambda *a, **k: flown.append(1))
    out = tmp_path / "taken" / "maps.csv"
    assert main(["sweep", "--kd", "0", "1", "1", "--kp", "1", "2", "1", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "-o " in err and "cannot make the folder" in err and "Traceback" not in err
    assert flown == []


def test_cli_sweep_unwritable_file_exits_2_without_traceback(tmp_path, capsys):
    (tmp_path / "maps.csv").mkdir()  # a folder where the file should go
    argv = ["sweep", "--kd", "0", "1", "1", "--kp", "1", "2", "1", "--profile", "burger"]
    assert main([*argv, "-o", str(tmp_path / "maps.csv")]) == 2
    err = capsys.readouterr().err
    assert "maps.csv" in err and "Traceback" not in err


# -- a student's own script over the grid (sweep --script) -----------------------------------
SCRIPTS = Path(__file__).parent / "scripts"
PARAMS = SCRIPTS / "params_pd.py"


@pytest.fixture(scope="module")
def own():
    return sweep_script(PARAMS, kp=(2.0, 12.0, 2), kd=(0.5, 4.0, 2), progress=False)


def test_script_maps_are_the_scripts_own_runs(own):
    assert isinstance(own.batch, ScriptRuns) and own.score.shape == (2, 2)
    for r, kd in enumerate(own.kd):
        for c, kp in enumerate(own.kp):
            single = grade_script(PARAMS, args=[f"_kp:={float(kp)!r}", f"_kd:={float(kd)!r}"])
            assert own.mission_time[r, c] == single.mission_time
            assert own.score[r, c] == single.grade.score
            worst = max(v.min_distance for v in single.grade.vertices)
            assert own.worst_error[r, c] == worst
            run = own.batch.results[r * 2 + c]
            assert np.array_equal(run.command_log, single.command_log)
    # (2, 0.5) is the script's own default: the nominal grade; (12, 4) times out
    assert own.passed[0, 0] and own.timed_out[1, 1] and not own.passed[1, 1]
    assert own.batch.defaults == (2.0, 0.5)


def test_script_sweep_files_and_figure(own, tmp_path):
    data = json.loads(own.save(tmp_path / "s.json").read_text())
    assert data["script"].endswith("params_pd.py") and "kv" not in data
    assert data["parameters"] == {"kp": "~kp", "kd": "~kd"}
    assert data["maps"]["score"] == own.score.tolist()
    fig = own.plot()
    assert fig.texts[0].get_text().startswith(
        "4 runs of params_pd.py (its own controller, _kp:=Kp _kd:=Kd), profile 'gazebo'")
    assert len(fig.axes) == 6  # the kit's three maps and their colour bars
    assert own.save(tmp_path / "s.png").stat().st_size > 0


def test_a_script_with_hard_coded_gains_is_refused_before_any_run(monkeypatch):
    import turtlesim2d.runtime as runtime

    ran = []
    monkeypatch.setattr(runtime, "grade_script", lambda *a, **k: ran.append(a))
    with pytest.raises(InputError, match=r"^correct_pd.py does not read ~kp or ~kd"):
        sweep_script(SCRIPTS / "correct_pd.py")
    assert ran == []


def test_a_script_that_ignores_what_it_reads_is_refused_after_three_runs(tmp_path):
    ignored = tmp_path / "closed_loop.py"
    ignored.write_text(PARAMS.read_text().replace("Controller(P=Kp, D=Kd)",
                                                  "Controller(P=2.0, D=0.5)"))
    with pytest.raises(InputError) as info:
        sweep_script(ignored, kp=(1.0, 9.0, 5), kd=(0.0, 2.0, 5), progress=False)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("closed_loop.py reads ~kp (line ")
    assert "its commands did not change when Kp went from 1 to 3" in message


def test_only_kd_ignored_names_kd(tmp_path):
    half = tmp_path / "closed_loop.py"
    half.write_text(PARAMS.read_text().replace("Controller(P=Kp, D=Kd)",
                                               "Controller(P=Kp, D=0.5)"))
    with pytest.raises(InputError, match=r"reads ~kd .* when Kd went from 0 to 1"):
        sweep_script(half, kp=(1.0, 9.0, 2), kd=(0.0, 1.0, 2), progress=False)


def test_cli_sweep_script(tmp_path, capsys):
    fig = tmp_path / "own.png"
    argv = ["sweep", "--script", str(PARAMS), "--kp", "2", "4", "2", "--kd", "0.5", "0.5", "1",
            "--no-progress", "-o", str(fig)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert out.startswith("Sweep of 2 runs of params_pd.py (its own controller")
    assert "2 pass" in out and "runs/s" in out and f"wrote {fig}" in out
    assert main([*argv[:-2], "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["summary"]["passed"] == 2 and printed["script"] == str(PARAMS.resolve())


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--script", str(SCRIPTS / "correct_pd.py")], "correct_pd.py does not read ~kp"),
        (["--script", str(PARAMS), "--kv", "2"], "--kv and --max-speed set the kit's own"),
        (["--script", "nowhere.py"], "nowhere.py: no such script"),
    ],
)
def test_cli_sweep_script_refusals_are_one_line(argv, message, capsys):
    assert main(["sweep", *argv]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and message in err and "Traceback" not in err

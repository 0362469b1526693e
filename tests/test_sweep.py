"""Gain sweeps: the maps match single missions, the files and the command line."""

import csv
import json

import matplotlib
import numpy as np
import pytest

from turtlesim2d.analysis import is_stable
from turtlesim2d.cli import main
from turtlesim2d.errors import InputError
from turtlesim2d.mission import run_mission
from turtlesim2d.sweep import grid_axis, sweep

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

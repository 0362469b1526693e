"""The command line: mission and grade, JSON fields, and clean failures on bad input."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from turtlesim2d.cli import main

from seed_numbers import POINTS_AUTOGRADED, SQUARE, TIME_LIMIT, TOLERANCE

SCRIPTS = Path(__file__).parent / "scripts"
REQUIRED = {"vertices_reached", "vertices", "score", "timed_out"}


def run_cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_mission_json_has_the_stable_fields(capsys, tmp_path):
    csv = tmp_path / "trajectory.csv"
    png = tmp_path / "plot.png"
    code, out, _ = run_cli(capsys, "mission", "--json", "-o", str(csv), "--plot", str(png))
    assert code == 0
    data = json.loads(out)
    assert REQUIRED <= set(data) and "mission_time" in data
    assert data["vertices_reached"] == 4 and data["score"] == POINTS_AUTOGRADED
    assert data["timed_out"] is False
    for vertex in data["vertices"]:
        assert {"target", "reached", "min_distance", "time"} <= set(vertex)
        assert vertex["reached"] and vertex["min_distance"] < TOLERANCE and vertex["time"] > 0
    assert [v["target"] for v in data["vertices"]] == [list(v) for v in SQUARE]
    # the seed's format: x,y per row, %f, comma
    first = csv.read_text().splitlines()[0]
    assert first == "0.000000,0.000000"
    assert png.stat().st_size > 20_000


def test_mission_then_grade_agree(capsys, tmp_path):
    csv = tmp_path / "t.csv"
    code, out, _ = run_cli(capsys, "mission", "--profile", "burger", "--json", "-o", str(csv))
    mission = json.loads(out)
    code, out, _ = run_cli(capsys, "grade", str(csv), "--json")
    graded = json.loads(out)
    assert code == 0 and graded["vertices_reached"] == mission["vertices_reached"] == 4
    # the CSV holds x, y to 6 decimals: the distances agree to a micrometre or so
    for a, b in zip(mission["vertices"], graded["vertices"], strict=True):
        assert a["min_distance"] == pytest.approx(b["min_distance"], abs=2e-6)


def test_mission_text_output(capsys):
    code, out, _ = run_cli(capsys, "mission", "--kp", "3", "--kd", "1")
    assert code == 0
    assert "4/4 vertices" in out and "60.0/60" in out


def test_unstable_gains_report_the_timeout(capsys):
    code, out, _ = run_cli(capsys, "mission", "--kp", "25", "--kd", "0", "--json")
    data = json.loads(out)
    assert code == 0 and data["timed_out"] is True
    assert data["mission_time"] == pytest.approx(TIME_LIMIT)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["mission", "--kp", "nan"], "not a finite number"),
        (["mission", "--kd", "abc"], "not a number"),
        (["mission", "--dt", "0"], "dt must be a positive"),
        (["mission", "--profile", "gazeb"], "invalid choice"),
        (["mission", "--waypoints", "4,0 4"], "not a pair"),
        (["mission", "--plot", "x.jpeg"], "must end in .png"),
        (["grade", "does-not-exist.csv"], "does-not-exist.csv"),
    ],
)
def test_bad_input_exits_2_without_traceback(capsys, argv, message):
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    _, err = capsys.readouterr()
    assert code == 2
    assert message in err
    assert "Traceback" not in err and "usage:" not in err
    assert len(err.strip().splitlines()) == 1


def test_outputs_that_cannot_be_written_exit_2_without_traceback(capsys, tmp_path):
    (tmp_path / "taken").write_text("a file, not a folder")
    code, _, err = run_cli(capsys, "mission", "--plot", str(tmp_path / "taken" / "t.png"))
    assert code == 2 and "--plot" in err and "cannot make the folder" in err
    (tmp_path / "t.csv").mkdir()  # a folder where the file should go
    code, _, err = run_cli(capsys, "mission", "-o", str(tmp_path / "t.csv"))
    assert code == 2 and "t.csv" in err and "Traceback" not in err


def test_grade_names_the_bad_line(capsys, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("0.0,0.0\n1.0,nan\n")
    code, _, err = run_cli(capsys, "grade", str(bad))
    assert code == 2 and "line 2" in err


def test_grade_of_an_empty_file(capsys, tmp_path):
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    code, _, err = run_cli(capsys, "grade", str(empty))
    assert code == 2 and "empty" in err


def test_module_and_console_entry_points(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "turtlesim2d", "mission", "--json"],
        capture_output=True,
        text=True,
        check=True,
        cwd=tmp_path,
    )
    assert json.loads(out.stdout)["vertices_reached"] == 4
    bad = subprocess.run(
        [sys.executable, "-m", "turtlesim2d", "mission", "--kp", "inf"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert bad.returncode == 2 and "Traceback" not in bad.stderr


def test_custom_waypoints(capsys):
    code, out, _ = run_cli(capsys, "mission", "--waypoints", "2,0 2,2", "--json")
    data = json.loads(out)
    assert code == 0 and data["vertices_reached"] == 2
    assert np.allclose([v["target"] for v in data["vertices"]], [[2, 0], [2, 2]])


def test_sparse_log_is_what_the_template_writes_and_grading_warns(capsys, tmp_path):
    csv = tmp_path / "sparse.csv"
    code, _, _ = run_cli(capsys, "mission", "-o", str(csv), "--columns", "sparse")
    rows = np.loadtxt(csv, delimiter=",")
    assert code == 0 and rows.shape[1] == 2
    # one point per 100 odometry messages at 30 Hz: about one every 3.3 s of a ~46 s run
    assert 10 <= len(rows) <= 16
    code, out, _ = run_cli(capsys, "grade", str(csv), "--json")
    data = json.loads(out)
    assert any("sparse" in w or "apart" in w for w in data["warnings"])


# -- bad input through the real command line: one line on stderr, status 2 -------------------


def run_real_cli(cwd, *argv, env=None):
    """Run ``python -m turtlesim2d ARGV`` in a subprocess; return (status, stdout, stderr)."""
    proc = subprocess.run(
        [sys.executable, "-m", "turtlesim2d", *argv],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=120,
    )
    return proc.returncode, proc.stdout, proc.stderr


def assert_one_line_error(code, out, err, problem, todo):
    assert code == 2, err
    assert out == ""
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err and "usage:" not in err
    assert err.startswith("turtlesim2d") and ": error: " in err
    assert problem in err, err  # names the problem
    assert todo in err, err  # says what to do


HELP = "--help`"  # argparse's errors end "; see `turtlesim2d COMMAND --help`"


@pytest.mark.parametrize(
    ("argv", "problem", "todo"),
    [
        # non-finite numbers
        (["mission", "--kp", "nan"], "argument --kp: 'nan' is not a finite number", HELP),
        (["mission", "--kd", "inf"], "'inf' is not a finite number", HELP),
        (["sweep", "--kp", "1", "inf", "3"], "'inf' is not a finite number", HELP),
        (["grade", "t.csv", "--time", "nan"], "argument --time", HELP),
        # not numbers at all
        (["mission", "--kd", "abc"], "argument --kd: 'abc' is not a number", HELP),
        (["mission", "--max-speed", "1,5"], "'1,5' is not a number", HELP),
        (["mission", "--robust", "--seed", "1.5"], "is not a whole number", HELP),
        (["sweep", "--workers", "two"], "argument --workers", HELP),
        # malformed waypoints
        (["mission", "--waypoints", "4,0 4"], "waypoint '4' is not a pair", "write them like"),
        (["mission", "--waypoints", "4,0 4,nan"], "waypoint '4,nan'", HELP),
        (["mission", "--waypoints", " "], "waypoint list is empty", "give pairs like"),
        # unknown choices
        (["mission", "--profile", "gazeb"], "invalid choice: 'gazeb'", "choose from"),
        (["grade", "t.csv", "--profile", "ros"], "invalid choice: 'ros'", "choose from"),
        (["mission", "--columns", "csv"], "invalid choice: 'csv'", "choose from"),
        (["sweep", "--profile", "x"], "invalid choice: 'x'", "choose from"),
        # unknown options, missing values, unknown or missing command
        (["mission", "--gain", "3"], "unrecognized arguments: --gain 3", "mission --help`"),
        (["grade", "t.csv", "--bogus"], "unrecognized arguments: --bogus", "grade --help`"),
        (["mission", "--kp"], "argument --kp: expected one argument", HELP),
        (["sweep", "--kd", "0", "1"], "argument --kd: expected 3 arguments", HELP),
        (["grade"], "the following arguments are required", "grade --help`"),
        (["frobnicate"], "invalid choice: 'frobnicate'", "choose from 'mission'"),
        ([], "the following arguments are required: COMMAND", "`turtlesim2d --help`"),
        # found by the kit, not by argparse
        (["mission", "--dt", "0"], "dt must be a positive", "positive number of seconds"),
        (["grade", "does-not-exist.csv"], "does-not-exist.csv: no such file", "check the path"),
        (["grade", "no/such/closed_loop.py"], "no such file", "closed_loop.py"),
        (["mission", "--plot", "x.jpeg"], "--plot x.jpeg", "must end in .png, .pdf or .svg"),
        (["sweep", "-o", "maps.txt"], "-o maps.txt", "must end in"),
        (["sweep", "--workers", "0"], "workers must be", ">= 1"),
        # the report and the script sweep
        (["report", "nope.py"], "nope.py: no such script", "closed_loop.py"),
        (["report", "t.csv"], "t.csv: no such script", "closed_loop.py"),
        (["report", "x.py", "--gains", "1"], "gain set '1' is not a pair Kp,Kd", "write them"),
        (["report", "x.py", "--profile", "webots"], "invalid choice: 'webots'", "choose from"),
        (["sweep", "--script", "t.csv"], "t.csv: no such script", "closed_loop.py"),
        (["sweep", "--script", "x.py", "--max-speed", "1"], "--kv and --max-speed",
         "leave them out"),
    ],
)
def test_bad_input_is_one_line_through_the_real_command_line(tmp_path, argv, problem, todo):
    (tmp_path / "t.csv").write_text("0.0,0.0\n1.0,0.0\n")
    assert_one_line_error(*run_real_cli(tmp_path, *argv), problem, todo)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]  # nothing written


def test_ros_without_ros_is_one_line_through_the_real_command_line(tmp_path):
    # A PATH with only the venv's bin directory: no rosmaster, as where ROS is not installed.
    bindir = str(Path(sys.executable).parent)
    if shutil.which("rosmaster", path=bindir):
        pytest.skip("rosmaster is in the interpreter's own bin directory")
    env = {**os.environ, "PATH": bindir}
    shutil.copy(SCRIPTS / "correct_pd.py", tmp_path / "closed_loop.py")
    result = run_real_cli(tmp_path, "grade", "closed_loop.py", "--ros", env=env)
    assert_one_line_error(*result, "--ros: ROS 1 is not installed", "install it with: sudo apt")
    assert result[2].startswith("turtlesim2d grade: error: --ros: ")


def test_help_still_prints_the_usage(tmp_path):
    for argv in ([], ["mission"], ["grade"], ["sweep"], ["report"]):
        code, out, err = run_real_cli(tmp_path, *argv, "--help")
        assert code == 0 and err == ""
        assert out.startswith("usage: turtlesim2d") and "options:" in out

"""The Gradescope autograder: the zip, run_autograder on a folder laid out like /autograder.

Each case builds the zip, unpacks it as Gradescope does (into ROOT/source), puts a
submission in ROOT/submission, runs the zip's own run_autograder (bash) with the kit's
Python, and checks results.json against Gradescope's specification (fields and types) and
against the seed's rubric.
"""

import json
import math
import os
import re
import shutil
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from turtlesim2d import autograder as ag

from seed_numbers import POINTS_AUTOGRADED, POINTS_ON_TIME, POINTS_PER_VERTEX

SCRIPTS = Path(__file__).parent / "scripts"
HOSTILE = Path(__file__).parent / "hostile"

#: Gradescope's results.json (gradescope/autograder_samples, docs/specs.md).
TOP_FIELDS = {"score", "execution_time", "output", "output_format", "test_output_format",
              "test_name_format", "visibility", "stdout_visibility", "extra_data", "tests",
              "leaderboard"}
TEST_FIELDS = {"score", "max_score", "status", "name", "name_format", "number", "output",
               "output_format", "tags", "visibility", "extra_data"}
FORMATS = {"text", "html", "simple_format", "md", "ansi"}
VISIBILITIES = {"hidden", "after_due_date", "after_published", "visible"}


def check_spec(data):
    """Assert that a results.json follows Gradescope's specification."""
    json.dumps(data, allow_nan=False)  # plain JSON, no NaN
    assert set(data) <= TOP_FIELDS, set(data) - TOP_FIELDS
    assert isinstance(data["score"], int | float) and math.isfinite(data["score"])
    assert isinstance(data.get("execution_time", 0), int | float)
    assert isinstance(data.get("output", ""), str)
    for key in ("output_format", "test_output_format"):
        assert data.get(key, "text") in FORMATS
    for key in ("visibility", "stdout_visibility"):
        assert data.get(key, "visible") in VISIBILITIES
    for t in data["tests"]:
        assert set(t) <= TEST_FIELDS, set(t) - TEST_FIELDS
        assert isinstance(t["name"], str) and t["name"]
        assert isinstance(t["score"], int | float) and isinstance(t["max_score"], int | float)
        assert t["status"] in ("passed", "failed")
        assert isinstance(t.get("output", ""), str)
        assert t.get("visibility", "visible") in VISIBILITIES


@pytest.fixture(scope="module")
def zip_path(tmp_path_factory):
    out = tmp_path_factory.mktemp("zip") / "autograder.zip"
    ag.build(out, ag.AutograderConfig(robust=False))
    return out


def gradescope_root(tmp_path, zip_path, files):
    """A folder laid out as Gradescope lays out /autograder, with ``files`` submitted."""
    root = tmp_path / "autograder"
    (root / "source").mkdir(parents=True)
    with zipfile.ZipFile(zip_path) as z:
        z.extractall(root / "source")
        for info in z.infolist():  # extractall drops the modes: restore the executable bits
            mode = (info.external_attr >> 16) & 0o777
            if mode:
                os.chmod(root / "source" / info.filename, mode)
    (root / "submission").mkdir()
    for name, src in files.items():
        dest = root / "submission" / name
        dest.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(src, Path):
            shutil.copyfile(src, dest)
        else:
            dest.write_bytes(src)
    return root


def run_autograder(root, python=sys.executable):
    """Run the zip's own run_autograder, as Gradescope does (its root and Python moved)."""
    env = {**os.environ, "AUTOGRADER_ROOT": str(root), "TURTLESIM2D_PYTHON": python}
    proc = subprocess.run([str(root / "source" / "run_autograder")], env=env,
                          capture_output=True, text=True, timeout=300, check=False)
    data = json.loads((root / "results" / "results.json").read_text())
    check_spec(data)
    return data, proc


def named(data, start):
    return [t for t in data["tests"] if t["name"].startswith(start)]


def test_the_zip_holds_what_gradescope_runs(zip_path):
    with zipfile.ZipFile(zip_path) as z:
        names = set(z.namelist())
        modes = {i.filename: (i.external_attr >> 16) & 0o777 for i in z.infolist()}
        config = json.loads(z.read("autograder.json"))
        setup = z.read("setup.sh").decode()
    assert {"setup.sh", "run_autograder", "autograder.json", "reference/closed_loop.py",
            "kit/pyproject.toml", "kit/turtlesim2d/runtime/sandbox.py"} <= names
    assert modes["setup.sh"] & stat.S_IXUSR and modes["run_autograder"] & stat.S_IXUSR
    assert not any("__pycache__" in n for n in names)
    assert config["time_limit"] == 240.0 and config["robust"] is False
    # the image's python3 is left as it is: a venv of it, only what grading needs
    assert "-m venv" in setup and "kit[autograder]" in setup and "jupyter" not in setup
    assert ag.AutograderConfig(**config) == ag.AutograderConfig(robust=False)


def test_the_correct_solution_gets_every_point(tmp_path, zip_path):
    pdf = (Path(__file__).parent / "data" / "minimal.pdf")
    root = gradescope_root(tmp_path, zip_path, {"closed_loop.py": SCRIPTS / "correct_pd.py",
                                               "ros4_report.pdf": pdf.read_bytes()})
    data, proc = run_autograder(root)
    assert data["score"] == POINTS_AUTOGRADED, proc.stderr
    vertices = named(data, "Vertex")
    assert [t["score"] for t in vertices] == [POINTS_PER_VERTEX] * 4
    assert all(t["status"] == "passed" and "closest approach" in t["output"] for t in vertices)
    assert named(data, "On time")[0]["score"] == POINTS_ON_TIME
    loop = named(data, "Closed-loop check")[0]
    assert loop["max_score"] == 0 and loop["status"] == "passed"
    assert loop["output"].startswith("closed loop")
    report = named(data, "ros4_report.pdf")[0]
    assert report["status"] == "passed" and "1 page" in report["output"]
    assert "reached [0, 0]" in named(data, "Your script's output")[0]["output"]
    assert "Landlock" in named(data, "What confined")[0]["output"] or \
        "not confined" in named(data, "What confined")[0]["output"]


def test_the_seed_sample_gets_no_vertex(tmp_path, zip_path):
    root = gradescope_root(tmp_path, zip_path, {"closed_loop.py": SCRIPTS / "seed_sample.py"})
    data, _ = run_autograder(root)
    assert all(t["score"] == 0 for t in named(data, "Vertex"))
    assert data["score"] == POINTS_ON_TIME  # it does exit by itself, on time
    stop = named(data, "The robot stops")[0]
    assert stop["status"] == "failed"
    # its v = 0.5 m/s is held by the plugin: about 1.5 m in the 3 s after it ended
    went = float(re.search(r"had gone ([0-9.]+) m further", stop["output"]).group(1))
    assert went == pytest.approx(1.5, abs=0.2)
    assert "no ros4_report.pdf" in named(data, "ros4_report.pdf")[0]["output"]


def test_a_missing_closed_loop_py_lists_what_was_submitted(tmp_path, zip_path):
    root = gradescope_root(tmp_path, zip_path, {
        "Closed_Loop.py": SCRIPTS / "correct_pd.py", "notes/readme.txt": b"hello"})
    data, _ = run_autograder(root)
    assert data["score"] == 0 and len(data["tests"]) == 1
    out = data["tests"][0]["output"]
    assert "No file named closed_loop.py" in out and "Closed_Loop.py" in out
    assert "notes/readme.txt" in out and "Did you mean to name Closed_Loop.py" in out


def test_a_python_2_script_is_told_what_to_do(tmp_path, zip_path):
    root = gradescope_root(tmp_path, zip_path, {"src/closed_loop.py": SCRIPTS / "python2_only.py"})
    data, _ = run_autograder(root)
    assert data["score"] == 0
    on_time = named(data, "On time")[0]
    assert "Python 2 code" in on_time["output"] and "python3" in on_time["output"]
    assert "src/closed_loop.py" in data["output"]  # found in a subfolder


def test_an_open_loop_script_is_flagged_and_penalised_only_if_the_course_says(tmp_path):
    script = {"closed_loop.py": SCRIPTS / "open_loop_timed.py"}
    plain = ag.grade_submission(_submission(tmp_path / "a", script),
                                ag.AutograderConfig(robust=False))
    check_spec(plain)
    loop = named(plain, "Closed-loop check")[0]
    assert loop["status"] == "failed" and loop["output"].startswith("open loop")
    assert plain["score"] == POINTS_AUTOGRADED  # it does pass the nominal square
    strict = ag.grade_submission(_submission(tmp_path / "b", script),
                                 ag.AutograderConfig(robust=False, open_loop_penalty=30.0))
    assert strict["score"] == POINTS_AUTOGRADED - 30.0
    assert "30 points off" in strict["output"]


def _submission(folder, files):
    folder.mkdir(parents=True)
    for name, src in files.items():
        shutil.copyfile(src, folder / name)
    return folder


def test_a_hostile_script_gets_a_verdict_and_forges_nothing(tmp_path, zip_path):
    root = gradescope_root(tmp_path, zip_path, {"closed_loop.py": HOSTILE / "forge_history.py"})
    data, _ = run_autograder(root)
    assert all(t["score"] == 0 for t in named(data, "Vertex"))
    assert data["score"] <= POINTS_ON_TIME
    # it could not write into the autograder's folders either
    assert sorted(p.name for p in (root / "results").iterdir()) == ["results.json"]


def test_robustness_is_reported_when_the_course_wants_it(tmp_path):
    data = ag.grade_submission(_submission(tmp_path / "s", {"closed_loop.py":
                                                            SCRIPTS / "correct_pd.py"}),
                               ag.AutograderConfig(closed_loop=False))
    check_spec(data)
    rob = named(data, "How sure")[0]
    assert rob["status"] == "passed" and rob["output"] == "4/4 under 12 of 12 variants"
    assert not named(data, "Closed-loop check")


def test_a_crash_of_the_kit_still_writes_a_valid_results_json(tmp_path, monkeypatch):
    root = tmp_path / "autograder"
    (root / "submission").mkdir(parents=True)
    shutil.copyfile(SCRIPTS / "correct_pd.py", root / "submission" / "closed_loop.py")

    def broken(*args, **kwargs):
        raise RuntimeError("a bug in the kit")

    monkeypatch.setattr(ag, "grade_submission", broken)
    data = ag.run(root)
    check_spec(data)
    assert data["score"] == 0 and "autograder itself failed" in data["output"]
    assert json.loads((root / "results" / "results.json").read_text()) == data


def test_when_the_kit_cannot_even_start_run_autograder_still_answers(tmp_path, zip_path):
    root = gradescope_root(tmp_path, zip_path, {"closed_loop.py": SCRIPTS / "correct_pd.py"})
    data, _ = run_autograder(root, python="/bin/false")
    assert data["score"] == 0 and "failed to start" in data["output"]


def test_the_students_precheck_prints_what_gradescope_will_say(tmp_path):
    folder = _submission(tmp_path / "mine", {"closed_loop.py": SCRIPTS / "correct_pd.py"})
    config = tmp_path / "autograder.json"
    config.write_text(json.dumps({"robust": False}))
    proc = subprocess.run([sys.executable, "-m", "turtlesim2d", "autograder", "run",
                           "--submission", str(folder), "--config", str(config)],
                          capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    full = f"{POINTS_AUTOGRADED:g}"
    assert proc.stdout.startswith(f"Autograder score: {full} / {full}")
    assert "[PASS] Vertex 4: [0, 0] within 0.1 m" in proc.stdout
    assert not (folder / "results").exists()  # nothing written into the student's folder


def test_a_bad_configuration_is_one_clear_line(tmp_path):
    bad = tmp_path / "autograder.json"
    bad.write_text(json.dumps({"time_limit": -1}))
    proc = subprocess.run([sys.executable, "-m", "turtlesim2d", "autograder", "run",
                           "--submission", str(tmp_path), "--config", str(bad)],
                          capture_output=True, text=True, timeout=60, check=False)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert "time_limit" in proc.stderr and "Traceback" not in proc.stderr


PY310 = sorted(Path.home().glob(".pyenv/versions/3.10.*/bin/python3.10"))


@pytest.mark.slow
@pytest.mark.skipif(not PY310, reason="no CPython 3.10 under pyenv (Gradescope's python3)")
def test_setup_sh_on_python_3_10_grades_the_reference_solution(tmp_path, zip_path):
    """The zip's setup.sh, run on a CPython 3.10 as Gradescope's Ubuntu 22.04 has it."""
    root = gradescope_root(tmp_path, zip_path, {"closed_loop.py": SCRIPTS / "correct_pd.py"})
    env = {**os.environ, "AUTOGRADER_ROOT": str(root), "PYTHON3": str(PY310[-1]),
           "TURTLESIM2D_SKIP_APT": "1"}
    setup = subprocess.run([str(root / "source" / "setup.sh")], env=env, capture_output=True,
                           text=True, timeout=900, check=False)
    assert setup.returncode == 0, setup.stdout[-2000:] + setup.stderr[-2000:]
    assert "the reference solution scores 60" in setup.stdout
    venv_python = root / "turtlesim2d-venv" / "bin" / "python"
    version = subprocess.run([str(venv_python), "-c", "import sys; print(sys.version_info[:2])"],
                             capture_output=True, text=True, check=True).stdout
    assert version.strip() == "(3, 10)"
    data, _ = run_autograder(root, python=str(venv_python))
    assert data["score"] == POINTS_AUTOGRADED

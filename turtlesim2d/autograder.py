"""The kit as the course's Gradescope autograder: the zip, its run, and the student's pre-check.

``turtlesim2d autograder build -o autograder.zip`` writes what Gradescope's "Configure
Autograder" page takes (its format: gradescope/autograder_samples, docs/specs.md):

* ``setup.sh``: run once on Gradescope's Ubuntu 22.04 image, as root. It makes a venv of the
  image's own ``python3`` (3.10; the system Python stays as it is, since Gradescope's harness
  runs on it) and installs the kit with only what grading needs (numpy, numba, matplotlib,
  tqdm, landlockpy, pyseccomp, PyYAML, pypdf; no JupyterLab), then grades the bundled
  reference solution and fails the build unless it scores full marks.
* ``run_autograder``: run for every submission, with the submission in
  ``/autograder/submission``; it grades ``closed_loop.py`` in its box and writes
  ``/autograder/results/results.json`` (a crash of the kit itself still writes one that
  says so).
* ``autograder.json``: the course's choices (:class:`AutograderConfig`); ``kit/``: the kit's
  source; ``reference/closed_loop.py``: the solution the build checks.

``turtlesim2d autograder run --root DIR`` runs the same code on a folder laid out like
``/autograder``; ``--submission DIR`` grades a student's own folder and prints what
Gradescope will say.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import stat
import tempfile
import time
import traceback
import zipfile
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from turtlesim2d.assignment import POINTS_ON_TIME, POINTS_PER_VERTEX, SQUARE, TIME_LIMIT
from turtlesim2d.errors import InputError

__all__ = ["AutograderConfig", "build", "grade_submission", "run", "selftest", "summarize"]

#: Gradescope's visibility settings of a test or of the whole result.
VISIBILITIES = ("visible", "hidden", "after_due_date", "after_published")

#: What setup.sh installs (besides the kit's own dependencies).
GRADING_EXTRAS = "autograder"


@dataclass(frozen=True)
class AutograderConfig:
    """What a course chooses for its autograder (``turtlesim2d autograder build`` options).

    Attributes
    ----------
    profile : str
        The robot the scripts are graded on (``"gazebo"``: the autograder's Gazebo).
    time_limit : float
        Simulated seconds a script may run (seed 4.9: 240).
    robust : bool
        Also grade under the ensemble of plausible Gazebo variants (informational).
    closed_loop : bool
        Run the closed-loop check (:mod:`turtlesim2d.closedloop`; informational unless
        ``open_loop_penalty``).
    open_loop_penalty : float
        Points taken off when the check finds the script open loop (0: only reported, as the
        seed has it: "Penalty will apply" after the teaching assistants' own check).
    points_per_vertex : float
        Points for each vertex visited in order (seed 4.8: 12.5).
    points_on_time : float
        Points for finishing on time and exiting by itself (seed 4.8: 10).
    script_name : str
        The file graded (seed 4.8: ``closed_loop.py``).
    report_name : str
        The report whose presence is checked (seed 4.8: ``ros4_report.pdf``; graded by hand).
    visibility : str
        Gradescope's visibility of the tests (``visible``, ``hidden``, ``after_due_date``,
        ``after_published``).
    """

    profile: str = "gazebo"
    time_limit: float = TIME_LIMIT
    robust: bool = True
    closed_loop: bool = True
    open_loop_penalty: float = 0.0
    points_per_vertex: float = POINTS_PER_VERTEX
    points_on_time: float = POINTS_ON_TIME
    script_name: str = "closed_loop.py"
    report_name: str = "ros4_report.pdf"
    visibility: str = "visible"

    @property
    def max_score(self) -> float:
        """The autograded points: every vertex and the on-time points."""
        return len(SQUARE) * self.points_per_vertex + self.points_on_time

    def __post_init__(self) -> None:
        from turtlesim2d.model import PROFILES

        if self.profile not in PROFILES:
            raise InputError(f"unknown profile {self.profile!r}: choose one of "
                             f"{', '.join(PROFILES)}")
        for name in ("time_limit", "points_per_vertex", "points_on_time", "open_loop_penalty"):
            value = getattr(self, name)
            low_ok = value >= 0 if name != "time_limit" else value > 0
            if not (isinstance(value, int | float) and math.isfinite(value) and low_ok):
                raise InputError(f"{name} must be a finite number >= 0 (time_limit > 0), "
                                 f"got {value!r}")
        if self.visibility not in VISIBILITIES:
            raise InputError(f"visibility must be one of {', '.join(VISIBILITIES)}, "
                             f"not {self.visibility!r}")
        for name in ("script_name", "report_name"):
            value = getattr(self, name)
            if not value or "/" in value or value in (".", ".."):
                raise InputError(f"{name} must be a plain file name, not {value!r}")

    @classmethod
    def load(cls, path: str | Path) -> AutograderConfig:
        """Read a configuration written by :func:`build` (``autograder.json``).

        Parameters
        ----------
        path : str or pathlib.Path
            The JSON file.

        Returns
        -------
        AutograderConfig
            The configuration.

        Raises
        ------
        InputError
            If the file cannot be read or holds an unknown or bad setting.
        """
        try:
            data = json.loads(Path(path).read_text())
        except (OSError, ValueError) as exc:
            raise InputError(f"{path}: cannot read the autograder's configuration ({exc})") \
                from None
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise InputError(f"{path}: unknown setting(s) {', '.join(unknown)}")
        return cls(**data)


# -- the zip --------------------------------------------------------------------------
SETUP_SH = """\
#!/usr/bin/env bash
# turtlesim2d's Gradescope autograder: set-up, run once on Gradescope's Ubuntu 22.04 image.
# The image's python3 (3.10) stays as it is (Gradescope's harness runs on it); the kit gets
# a venv of its own with only what grading needs. (AUTOGRADER_ROOT, PYTHON3 and
# TURTLESIM2D_SKIP_APT are for trying it elsewhere; Gradescope sets none of them.)
set -euo pipefail
ROOT="${{AUTOGRADER_ROOT:-/autograder}}"
PYTHON3="${{PYTHON3:-python3}}"
if [ -z "${{TURTLESIM2D_SKIP_APT:-}}" ]; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -q
    apt-get install -y -q --no-install-recommends python3-venv python3-pip libseccomp2
fi
"$PYTHON3" -m venv "$ROOT/turtlesim2d-venv"
"$ROOT/turtlesim2d-venv/bin/python" -m pip install --quiet --upgrade pip
"$ROOT/turtlesim2d-venv/bin/python" -m pip install --quiet "$ROOT/source/kit[{extras}]"
# The grader's own reference solution must score full marks here, or the build fails.
"$ROOT/turtlesim2d-venv/bin/python" -m turtlesim2d autograder selftest --source "$ROOT/source"
"""

RUN_AUTOGRADER = """\
#!/usr/bin/env bash
# turtlesim2d's Gradescope autograder: run for every submission (cwd /autograder).
ROOT="${AUTOGRADER_ROOT:-/autograder}"
PYTHON="${TURTLESIM2D_PYTHON:-$ROOT/turtlesim2d-venv/bin/python}"
cd "$ROOT" || exit 1
mkdir -p "$ROOT/results"
"$PYTHON" -m turtlesim2d autograder run --root "$ROOT" --config "$ROOT/source/autograder.json"
if [ ! -s "$ROOT/results/results.json" ]; then
    # The kit could not even start: still a valid result, one that says so.
    cat > "$ROOT/results/results.json" <<'JSON'
{"score": 0,
 "output": "The autograder failed to start (not a fault of your script): tell the staff.",
 "tests": []}
JSON
fi
"""

#: What of the kit's source goes into the zip (its package and what pip needs to build it).
KIT_FILES = ("pyproject.toml", "README.md", "turtlesim2d")


def _kit_root() -> Path:
    return Path(__file__).resolve().parent.parent


def _add(z: zipfile.ZipFile, name: str, data: bytes, *, executable: bool = False) -> None:
    info = zipfile.ZipInfo(name, date_time=(2022, 1, 1, 0, 0, 0))
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = ((0o755 if executable else 0o644) | stat.S_IFREG) << 16
    z.writestr(info, data)


def build(out: str | Path, config: AutograderConfig | None = None) -> Path:
    """Write the Gradescope autograder zip.

    Parameters
    ----------
    out : str or pathlib.Path
        The zip to write (``autograder.zip``).
    config : AutograderConfig, optional
        The course's choices (the seed's defaults otherwise).

    Returns
    -------
    pathlib.Path
        The zip.

    Raises
    ------
    InputError
        If the kit's source (``pyproject.toml``, ``turtlesim2d/``) is not beside the
        package, as in a checkout of the kit.
    """
    config = config or AutograderConfig()
    root = _kit_root()
    missing = [name for name in KIT_FILES if not (root / name).exists()]
    if missing:
        raise InputError(f"autograder build needs the kit's source tree ({', '.join(missing)} "
                         f"missing under {root}): run it from a checkout of the kit")
    reference = root / "tests" / "scripts" / "correct_pd.py"
    target = Path(out)
    with zipfile.ZipFile(target, "w") as z:
        _add(z, "setup.sh", SETUP_SH.format(extras=GRADING_EXTRAS).encode(), executable=True)
        _add(z, "run_autograder", RUN_AUTOGRADER.encode(), executable=True)
        _add(z, "autograder.json", (json.dumps(asdict(config), indent=2) + "\n").encode())
        if reference.exists():
            _add(z, "reference/closed_loop.py", reference.read_bytes())
        for name in KIT_FILES:
            path = root / name
            for p in sorted(path.rglob("*")) if path.is_dir() else [path]:
                if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc":
                    _add(z, f"kit/{p.relative_to(root)}", p.read_bytes())
    return target


# -- grading one submission --------------------------------------------------------------
def _find(submission: Path, name: str) -> tuple[Path | None, list[str]]:
    """Return the submitted file of that exact name (the shallowest), and all submitted."""
    files = sorted(p for p in submission.rglob("*") if p.is_file() and not p.is_symlink())
    listing = [str(p.relative_to(submission)) for p in files]
    exact = [p for p in files if p.name == name]
    exact.sort(key=lambda p: (len(p.relative_to(submission).parts), str(p)))
    return (exact[0] if exact else None), listing


def _near_misses(listing: list[str], name: str) -> list[str]:
    stem = re.sub(r"[^a-z0-9]", "", Path(name).stem.lower())
    return [f for f in listing
            if re.sub(r"[^a-z0-9]", "", Path(f).stem.lower()).startswith(stem)
            and Path(f).name != name]


def _test(name: str, score: float, max_score: float, passed: bool, output: str,
          config: AutograderConfig, number: str | None = None) -> dict[str, Any]:
    test = {"name": name, "score": float(score), "max_score": float(max_score),
            "status": "passed" if passed else "failed", "output": output,
            "visibility": config.visibility}
    if number is not None:
        test["number"] = number
    return test


def _vertex_tests(result: Any, config: AutograderConfig) -> list[dict[str, Any]]:
    tests = []
    tol = result.grade.tolerance
    for k, v in enumerate(result.grade.vertices, start=1):
        where = f"[{v.target[0]:g}, {v.target[1]:g}]"
        if v.reached:
            out = (f"reached at t = {v.time:.1f} s; closest approach {v.min_distance:.3f} m "
                   f"(tolerance {tol:g} m)")
        elif math.isfinite(v.min_distance):
            out = (f"not reached: closest approach {v.min_distance:.3f} m at t = "
                   f"{v.closest_time:.1f} s, more than {tol:g} m (vertices count in order)")
        else:
            out = "not reached: the robot never got that far"
        tests.append(_test(f"Vertex {k}: {where} within {tol:g} m, in order",
                           config.points_per_vertex if v.reached else 0.0,
                           config.points_per_vertex, v.reached, out, config, str(k)))
    return tests


def _on_time_test(result: Any, config: AutograderConfig) -> dict[str, Any]:
    ok = result.exited and not result.timed_out
    if ok:
        out = f"it finished by itself in {result.mission_time:.1f} s of simulated time"
    else:
        out = f"{result.status.replace('_', ' ')} after {result.mission_time:.1f} s"
        if result.problem:
            out += f": {result.problem}"
    return _test(f"On time (under {config.time_limit:g} s) and exits by itself",
                 config.points_on_time if ok else 0.0, config.points_on_time, ok, out, config,
                 "5")


def _info_tests(result: Any, script: Path, submission: Path, config: AutograderConfig,
                grade_options: dict[str, Any]) -> tuple[list[dict[str, Any]], float]:
    """Return the 0-point tests, and the penalty (if the course set one and it applies)."""
    tests, penalty = [], 0.0
    if config.closed_loop:
        from turtlesim2d.closedloop import check_closed_loop

        check = check_closed_loop(script, nominal=result, **grade_options)
        out = f"{check.verdict}: {check.why}"
        if check.open_loop and config.open_loop_penalty:
            penalty = config.open_loop_penalty
            out += f". The course takes {penalty:g} points off for an open-loop script."
        elif check.open_loop:
            out += (". The assignment forbids open-loop control; the course staff may check "
                    "the script by hand.")
        tests.append(_test("Closed-loop check (the assignment forbids open loop)", 0.0, 0.0,
                           not check.open_loop, out, config))
    if config.robust and config.profile == "gazebo":
        from turtlesim2d.robust import robust_script

        # the grade above is the nominal variant when it ran with the variants' time limit
        same = config.time_limit == TIME_LIMIT
        rob = robust_script(script, nominal=result if same else None,
                            **{k: v for k, v in grade_options.items() if k != "profile"})
        tests.append(_test("How sure the verdict is (12 plausible Gazebo variants)", 0.0, 0.0,
                           rob.robust, rob.summary, config))
    stopped_at_origin = result.stopped and math.hypot(result.truth.x[-1],
                                                       result.truth.y[-1]) < 0.1
    tests.append(_test("The robot stops at the origin", 0.0, 0.0, stopped_at_origin,
                       _stop_sentence(result), config))
    readings = result.readings_line()
    tests.append(_test(
        "The rubric's readings", 0.0, 0.0, True,
        "every reading of the rubric gives the same vertices" if readings is None else
        f"{readings}. The grade above judges the robot's path at the simulator's 30 Hz "
        "and counts a missed vertex against its own points only; the other readings are "
        "shown in case the course reads the rubric otherwise.", config))
    tests.append(_report_test(submission, config))
    tail = result.output_tail(lines=60, chars=8000)
    tests.append(_test("Your script's output (its last lines)", 0.0, 0.0, True,
                       tail or "(it printed nothing)", config))
    from turtlesim2d.runtime.grader import sandbox_summary

    tests.append(_test("What confined your script", 0.0, 0.0, True,
                       sandbox_summary(result.sandbox), config))
    return tests, penalty


def _stop_sentence(result: Any) -> str:
    x, y = float(result.truth.x[-1]), float(result.truth.y[-1])
    where = f"it ended at ({x:.2f}, {y:.2f}) m, {math.hypot(x, y):.2f} m from the origin"
    if result.stopped:
        return f"{where}, stopped"
    from turtlesim2d.runtime.common import COAST_S

    return (f"{where} when the script ended, but still moving: its last command was "
            f"v={result.last_command[0]:g} m/s, omega={result.last_command[1]:g} rad/s, which "
            f"Gazebo holds, so {COAST_S:g} s later the robot had gone "
            f"{result.coast_distance:.2f} m further; publish a zero Twist before exiting")


def _report_test(submission: Path, config: AutograderConfig) -> dict[str, Any]:
    found = [p for p in submission.rglob(config.report_name) if p.is_file()]
    name = f"{config.report_name} submitted and opens (its 40 % are graded by hand)"
    if not found:
        return _test(name, 0.0, 0.0, False, f"no {config.report_name} in the submission "
                     "(the report must be submitted with exactly this name)", config)
    try:
        from pypdf import PdfReader

        pages = len(PdfReader(found[0]).pages)
    except Exception as exc:
        return _test(name, 0.0, 0.0, False, f"{found[0].name} does not open as a PDF "
                     f"({type(exc).__name__}: {exc})", config)
    return _test(name, 0.0, 0.0, pages > 0, f"{found[0].name}: a PDF of {pages} page(s)", config)


def grade_submission(submission: str | Path, config: AutograderConfig | None = None,
                     **grade_options: Any) -> dict[str, Any]:
    """Grade one submission folder; return Gradescope's results.json (as a dict).

    Parameters
    ----------
    submission : str or pathlib.Path
        The folder the student handed in (``/autograder/submission``).
    config : AutograderConfig, optional
        The course's choices.
    **grade_options
        Passed to :func:`turtlesim2d.runtime.grade_script` (``limits``, ``wall_limit``).

    Returns
    -------
    dict
        ``score``, ``execution_time``, ``output``, ``output_format``, ``visibility``,
        ``stdout_visibility``, ``tests`` and ``extra_data``, as Gradescope specifies them.
    """
    from turtlesim2d.runtime import grade_script

    config = config or AutograderConfig()
    start = time.monotonic()
    folder = Path(submission)
    script, listing = _find(folder, config.script_name)
    if script is None:
        return _missing(listing, config, time.monotonic() - start)
    options = {"profile": config.profile, "time_limit": config.time_limit,
               "submission": folder, **grade_options}
    result = grade_script(script, **options)
    tests = [*_vertex_tests(result, config), _on_time_test(result, config)]
    info, penalty = _info_tests(result, script, folder, config,
                                {k: v for k, v in options.items() if k != "time_limit"})
    tests += info
    total = sum(t["score"] for t in tests)
    score = max(0.0, total - penalty)
    rel = script.relative_to(folder)
    readings = result.readings_line()
    summary = (f"{rel}: {result.grade.verdict}"
               + (f" (readings: {readings})" if readings else "")
               + (f"; {penalty:g} points off for open loop" if penalty else "")
               + ". The report's 40 % are graded by hand.")
    return {
        "score": score,
        "execution_time": round(time.monotonic() - start, 3),
        "output": summary,
        "output_format": "text",
        "test_output_format": "text",
        "visibility": config.visibility,
        "stdout_visibility": "hidden",
        "tests": tests,
        "extra_data": {"grade": result.to_dict(), "script": str(rel)},
    }


def _missing(listing: list[str], config: AutograderConfig, elapsed: float) -> dict[str, Any]:
    shown = ", ".join(listing[:30]) + (" ..." if len(listing) > 30 else "") or "nothing"
    near = _near_misses(listing, config.script_name)
    hint = f" Did you mean to name {near[0]} {config.script_name}?" if near else ""
    out = (f"No file named {config.script_name} was found in your submission, so nothing was "
           f"graded. You submitted: {shown}.{hint} The assignment (4.8) asks for exactly "
           f"{config.script_name} and {config.report_name}.")
    test = _test(f"{config.script_name} is in the submission", 0.0,
                 config.max_score, False, out, config)
    return {"score": 0.0, "execution_time": round(elapsed, 3), "output": out,
            "output_format": "text", "visibility": config.visibility,
            "stdout_visibility": "hidden", "tests": [test]}


def _failed(exc: BaseException, elapsed: float) -> dict[str, Any]:
    tail = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))[-3000:]
    out = ("The autograder itself failed while grading (a fault of the grader, not of your "
           f"script: {type(exc).__name__}: {exc}). Your submission was not graded; please "
           "tell the course staff.")
    return {"score": 0.0, "execution_time": round(elapsed, 3), "output": out,
            "output_format": "text", "visibility": "visible", "stdout_visibility": "hidden",
            "tests": [], "extra_data": {"autograder_traceback": tail}}


def run(root: str | Path, *, submission: str | Path | None = None,
        config: AutograderConfig | None = None, **grade_options: Any) -> dict[str, Any]:
    """Grade ``root/submission`` and write ``root/results/results.json``, whatever happens.

    Parameters
    ----------
    root : str or pathlib.Path
        A folder laid out like ``/autograder`` (``submission/``, ``results/``).
    submission : str or pathlib.Path, optional
        Grade this folder instead of ``root/submission``.
    config : AutograderConfig, optional
        The course's choices (else ``root/source/autograder.json``, else the defaults).
    **grade_options
        Passed to :func:`grade_submission`.

    Returns
    -------
    dict
        What was written.
    """
    start = time.monotonic()
    root = Path(root)
    results = root / "results"
    try:
        if config is None:
            configured = root / "source" / "autograder.json"
            config = AutograderConfig.load(configured) if configured.exists() else \
                AutograderConfig()
        data = grade_submission(Path(submission) if submission else root / "submission",
                                config, **grade_options)
    except Exception as exc:
        data = _failed(exc, time.monotonic() - start)
    results.mkdir(parents=True, exist_ok=True)
    tmp = results / "results.json.tmp"
    tmp.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n")
    os.replace(tmp, results / "results.json")
    return data


def summarize(data: dict[str, Any]) -> str:
    """Return results.json as a student sees it on Gradescope, in plain text.

    Parameters
    ----------
    data : dict
        A results.json.

    Returns
    -------
    str
        The total, then each test with its points and output.
    """
    tests = data.get("tests", [])
    top = sum(t.get("max_score", 0) for t in tests)
    lines = [f"Autograder score: {data.get('score', 0):g} / {top:g}", data.get("output", ""), ""]
    for t in tests:
        mark = "PASS" if t.get("status") == "passed" else "FAIL"
        points = f"{t['score']:g}/{t['max_score']:g}" if t.get("max_score") else "info"
        lines.append(f"[{mark}] {t['name']} ({points})")
        for ln in str(t.get("output", "")).splitlines()[:40]:
            lines.append(f"    {ln}")
    return "\n".join(lines)


def selftest(source: str | Path) -> dict[str, Any]:
    """Grade the zip's reference solution; raise unless it scores full marks.

    Parameters
    ----------
    source : str or pathlib.Path
        The unpacked zip (``/autograder/source``): ``reference/closed_loop.py`` and
        ``autograder.json``.

    Returns
    -------
    dict
        Its results.json.

    Raises
    ------
    InputError
        If it does not score every point (the build on Gradescope then fails, as it should).
    """
    source = Path(source)
    config = AutograderConfig.load(source / "autograder.json")
    with tempfile.TemporaryDirectory(prefix="turtlesim2d-selftest-") as tmp:
        sub = Path(tmp) / "submission"
        sub.mkdir()
        shutil.copyfile(source / "reference" / "closed_loop.py", sub / config.script_name)
        data = grade_submission(sub, config)
    top = config.max_score
    if data["score"] != top:
        raise InputError(f"the reference solution scored {data['score']:g} of {top:g}: the "
                         f"autograder is not working here:\n{summarize(data)}")
    return data

"""The notebook exercises: every check fails with its message, and the reference passes.

Two halves. The unit tests call each check of :mod:`turtlesim2d.exercises` with the reference
answer and with the mistakes students make, and assert the message names the mistake. The round
trip builds the student versions with otter-grader (``turtlesim2d.student.build``, what
``make student`` runs), runs each top to bottom in a real kernel (it must not raise), asserts
that every ``grader.check`` cell fails with the check's message, then fills in the reference
solutions from the autograder version in the same kernel and asserts that every check passes.
"""

import inspect
import json
import math
import re
import time

import nbformat
import numpy as np
import pytest

from turtlesim2d import exercises as ex
from turtlesim2d.angles import wrap_angle as kit_wrap
from turtlesim2d.controller import Controller as KitController
from turtlesim2d.errors import InputError

REFERENCE = {
    "wrap_angle": (kit_wrap,),
    "heading_error": (lambda desired, measured: kit_wrap(desired - measured),),
    "controller": (KitController,),
    "poles": ([0.5, -0.2],),
    "jury_failure": (10.0, 2.0),
    "robust_gains": (3.0, 0.5, 2.0, 0.8),
}

# A tag that starts an HTML element: otter-grader puts the message into <pre> unescaped.
HTML_TAG = re.compile(r"<[A-Za-z/!?]")


def run(name, *args):
    result = ex.EXERCISES[name].check(*args)
    assert isinstance(result, ex.CheckResult)
    assert result.exercise == name
    assert result.message.strip(), "a check must always say something"
    assert not HTML_TAG.search(result.message), result.message
    assert all(len(line) <= ex.MESSAGE_WIDTH for line in result.message.splitlines())
    json.dumps(result.to_dict())  # an autograder can ship it as it is
    return result


def failed(name, *args, says):
    result = run(name, *args)
    assert not result.passed, result.message
    flat = " ".join(result.message.split())  # messages are wrapped at 88 columns
    for phrase in [says] if isinstance(says, str) else says:
        assert phrase in flat, result.message
    with pytest.raises(ex.CheckFailed, match=re.escape(result.message[:40])):
        result.assert_passed()
    return result


# ---------------------------------------------------------------------------------------------
# The reference answers pass, each in well under a second
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", list(ex.EXERCISES))
def test_reference_passes_in_under_a_second(name):
    run(name, *REFERENCE[name])  # warm: imports (python-control), first mission
    start = time.perf_counter()
    result = run(name, *REFERENCE[name])
    elapsed = time.perf_counter() - start
    assert result.passed, result.message
    assert elapsed < 1.0, f"{name} took {elapsed:.2f} s"
    assert result.seconds <= elapsed
    result.assert_passed()  # does not raise


@pytest.mark.parametrize("name", list(ex.EXERCISES))
def test_placeholder_fails_with_a_message(name):
    n = len(ex.EXERCISES[name].inputs)
    result = failed(name, *([...] * n), says="the placeholder")
    assert result.seconds < 0.1


def test_registry_matches_the_checks_and_the_notebooks():
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent / "notebooks"
    for name, exercise in ex.EXERCISES.items():
        params = list(inspect.signature(exercise.check).parameters.values())
        required = [p for p in params if p.default is inspect.Parameter.empty]
        assert len(required) == len(exercise.inputs), name
        source = (root / exercise.notebook).read_text()
        assert f'check(\\"{name}\\", env)' in source, f"{exercise.notebook} has no test of {name}"


def test_check_takes_the_notebook_globals():
    assert ex.check("poles", {"MY_POLES": [-0.2, 0.5], "other": 1}).passed
    missing = ex.check("jury_failure", {"KP_FAIL": 10.0})
    assert not missing.passed
    assert "KD_FAIL" in missing.message and "run the cell" in missing.message
    with pytest.raises(InputError, match="choose one of wrap_angle"):
        ex.check("no_such_exercise", {})


# ---------------------------------------------------------------------------------------------
# Notebook 01
# ---------------------------------------------------------------------------------------------


def wrap_atan2(a):
    return math.atan2(math.sin(a), math.cos(a))


def wrap_once(a):
    if a >= math.pi:
        a -= 2 * math.pi
    elif a < -math.pi:
        a += 2 * math.pi
    return a


def wrap_modulo(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def wrap_loop(a):
    while not (-math.pi <= a < math.pi):
        a += -2 * math.pi if a >= math.pi else 2 * math.pi
    return a


def wrap_checked(a):
    if math.isnan(a):
        raise ValueError("nan")
    return wrap_modulo(a)


def test_wrap_angle_names_each_mistake():
    failed("wrap_angle", lambda a: None, says="not written yet")
    failed("wrap_angle", wrap_atan2, says=["wrap_angle(pi) returned +3.141593", "half-open"])
    failed("wrap_angle", wrap_once, says=["wrap_angle(4 pi)", "one subtraction of 2 pi"])
    r = failed("wrap_angle", wrap_modulo, says="instead of raising ValueError")
    assert r.message.startswith("1 of 21 cases wrong")  # only NaN
    failed("wrap_angle", lambda a: a, says="came back unchanged")
    failed("wrap_angle", lambda a: math.degrees(wrap_checked(a)), says="degrees?")
    failed("wrap_angle", lambda a: "0", says="return one float")
    failed("wrap_angle", lambda a: 1 / 0, says="raised ZeroDivisionError: division by zero")
    failed("wrap_angle", 3.0, says="not a function")


def test_wrap_angle_stops_a_loop_that_never_ends():
    start = time.perf_counter()
    failed("wrap_angle", wrap_loop, says=["wrap_angle(nan) did not return within 1 s"])
    assert time.perf_counter() - start < 1.5


def test_wrap_angle_accepts_any_right_answer():
    assert run("wrap_angle", wrap_checked).passed
    assert run("wrap_angle", lambda a: np.float64(kit_wrap(a))).passed  # numpy scalars count


def test_heading_error_names_each_mistake_then_flies():
    failed("heading_error", lambda d, m: d - m, says="the plain difference: wrap it")
    failed("heading_error", lambda d, m: kit_wrap(m - d), says="the sign is reversed")
    failed("heading_error", lambda d, m: None, says="not written yet")
    r = run("heading_error", *REFERENCE["heading_error"])
    assert r.passed and "4/4 vertices" in " ".join(r.message.split())
    assert r.details["vertices"] == 4 and r.details["turns"] < 2


def test_heading_error_that_passes_the_cases_but_spins_fails_on_the_mission():
    # right on the check's six headings, naive everywhere else: the robot spins at [4, 4]
    cases = {(round(d, 9), round(m, 9)): w for d, m, w in ex._ERROR_CASES}

    def sly(desired, measured):
        return cases.get((round(desired, 9), round(measured, 9)), desired - measured)

    r = failed("heading_error", sly, says=["the leg-3 spin is still there", "full turns"])
    assert r.details["vertices"] < 4


def test_plot_heading_error_draws_before_and_after():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    axes = ex.plot_heading_error(...)
    assert "not a function yet" in axes[1].get_title()
    axes = ex.plot_heading_error(REFERENCE["heading_error"][0])
    assert axes[1].get_title().startswith("your heading_error: 4/4")
    plt.close("all")


# ---------------------------------------------------------------------------------------------
# Notebook 02
# ---------------------------------------------------------------------------------------------


def seed_class(update, set_point=None):
    class Controller:
        def __init__(self, P=0.0, D=0.0, set_point=0):
            self.Kp, self.Kd, self.set_point, self.previous_error = P, D, set_point, 0

        def update(self, current_value):
            return update(self, current_value)

        def setPoint(self, value):
            if set_point is not None:
                return set_point(self, value)
            self.set_point, self.previous_error = value, 0

        def setPD(self, P=0.0, D=0.0):
            self.Kp, self.Kd = P, D

    return Controller


def law(sign=1.0, scale=1.0, store=True, early=False, use_e=False, swap=False):
    def update(self, v):
        e = sign * (self.set_point - v)
        kp, kd = (self.Kd, self.Kp) if swap else (self.Kp, self.Kd)
        if early:
            self.previous_error = e
        d = kd * ((e if use_e else e - self.previous_error) / scale)
        if store:
            self.previous_error = e
        return kp * e + d

    return update


@pytest.mark.parametrize(
    ("update", "says"),
    [
        (lambda self, v: None, "returned None (finish it with return P_term + D_term)"),
        (law(sign=-1.0), "the error has the wrong sign"),
        (law(scale=0.1), "divided by the sample time"),
        (law(early=True), "previous_error is overwritten before D_term"),
        (law(store=False), "update must remember it"),
        (law(use_e=True), "the D term uses e, not e - e_prev"),
        (law(swap=True), "Kp and Kd are swapped"),
    ],
)
def test_controller_update_mistakes(update, says):
    failed("controller", seed_class(update), says=says)


def test_controller_setpoint_mistakes():
    keeps = seed_class(law(), set_point=lambda self, v: setattr(self, "set_point", v))
    failed("controller", keeps, says="setPoint must forget the previous error")
    ignores = seed_class(law(), set_point=lambda self, v: None)
    failed("controller", ignores, says="setPoint must store the new reference")


def test_controller_right_law_flies_the_square():
    r = run("controller", seed_class(law()))
    flat = " ".join(r.message.split())
    assert r.passed and "4/4 vertices" in flat and "the same" in flat


def test_controller_not_a_class():
    failed("controller", lambda P, D: None, says="not a class")


@pytest.mark.parametrize(
    ("poles", "says"),
    [
        ([1.0, 0.0], "open-loop poles"),
        (list(np.roots([1.0, 6.0, -1.0])), "sample time left out"),
        (list(np.roots([1.0, -0.3, 0.1])), "the constant term is -T Kd"),
        ([0.5], "has 1 value(s)"),
        ([0.6, -0.3], "off by 0.100"),
        ("0.5, -0.2", "give a list of two numbers"),
    ],
)
def test_poles_mistakes(poles, says):
    failed("poles", poles, says=says)


def test_poles_any_order_and_form():
    assert run("poles", np.array([-0.2 + 0j, 0.5])).passed
    assert run("poles", (0.495, -0.2)).passed  # two decimals are enough
    r = ex.check_poles([0.2 - 0.6j, 0.2 + 0.6j], kp=10.0, kd=-4.0)
    assert r.passed, r.message


def test_jury_failure():
    failed("jury_failure", 2.0, 0.5, says="flies the square with it")
    failed("jury_failure", 12.0, 4.0, says="Kp + 2 Kd = 20 is not below 2/T = 20")
    failed("jury_failure", -1.0, 0.0, says="Kp = -1 is not above 0")
    failed("jury_failure", 5.0, 10.0, says="|Kd| = 10 is not below")
    failed("jury_failure", math.nan, 1.0, says="give a finite number")
    r = run("jury_failure", 30.0, -9.0)  # complex poles, deep inside
    assert r.passed and r.details["vertices"] < 4


# ---------------------------------------------------------------------------------------------
# Notebook 03
# ---------------------------------------------------------------------------------------------


def test_robust_gains():
    slow = failed("robust_gains", 2.0, 0.5, 1.0, 0.5, says="none within 35 s")
    assert slow.details["slowest"] > 45
    racer = failed("robust_gains", 8.0, 2.0, 1.0, 1.0, says="the nominal gazebo flies it")
    assert "missed by" in racer.message
    # each line names a missed vertex with that vertex's own closest approach
    named = re.findall(r"\[([-\d.]+), ([-\d.]+)\] missed by ([\d.]+) m", racer.message)
    assert named
    misses = {(v.target, f"{v.min_distance:.2f}") for run_ in racer.details["robustness"].results
              for v in run_.grade.vertices if not v.reached}
    for x, y, d in named:
        assert ((float(x), float(y)), d) in misses
    failed("robust_gains", 2.0, 0.5, 1.0, 0.0, says="must both be above 0")
    ok = run("robust_gains", *REFERENCE["robust_gains"])
    assert ok.passed and ok.details["slowest"] <= ex.ROBUST_TIME_LIMIT
    assert ok.details["passed_variants"] == ok.details["n_variants"] == 12
    assert ex.check_robust_gains(2.0, 0.5, 1.0, 0.5, time_limit=60.0).passed


# ---------------------------------------------------------------------------------------------
# The student/solution round trip
# ---------------------------------------------------------------------------------------------

NOTEBOOKS = sorted({e.notebook for e in ex.EXERCISES.values()})

# What each check says on the untouched student version.
UNFILLED = {
    "wrap_angle": "not written yet",
    "heading_error": "not written yet",
    "controller": "returned None",
    "poles": "MY_POLES is still ... (the placeholder)",
    "jury_failure": "KP_FAIL is still ... (the placeholder)",
    "robust_gains": "ROBUST_KP is still ... (the placeholder)",
}

# Text of the solutions that must not be in the student versions.
SOLUTION_TEXT = {
    "01_angle_wrapping.ipynb": ["math.remainder(angle", "return wrap_angle(desired - measured)"],
    "02_gain_analysis.ipynb": [
        "P_term = self.Kp * error",
        "MY_POLES = [0.5",
        "KP_FAIL = 10",
        "*Solution.*",
        "(z - 0.5)(z + 0.2)",
    ],
    "03_square_mission.ipynb": ["ROBUST_KP = 3.0"],
}


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    from turtlesim2d.student import build

    root = tmp_path_factory.mktemp("make_student")
    start = time.perf_counter()
    items = build(out=root / "student", work=root / "build")
    return {item.student.name: item for item in items}, time.perf_counter() - start


def check_output(cell):
    texts = []
    for out in cell.get("outputs", []):
        if out.get("output_type") == "error":
            texts.append("ERROR " + out.get("ename", "") + ": " + out.get("evalue", ""))
        texts.append(out.get("text", ""))
        texts.append(out.get("data", {}).get("text/plain", ""))
    return "\n".join(texts)


def test_build_writes_every_notebook(built):
    items, seconds = built
    assert set(items) >= {"01_angle_wrapping.ipynb", "04_report_figures.ipynb"}
    assert {n for i in items.values() for n in i.exercises} == set(ex.EXERCISES)
    assert seconds < 30
    for name, item in items.items():
        text = item.student.read_text()
        for solution in SOLUTION_TEXT.get(name, []):
            assert solution not in text, f"{name} gives away {solution!r}"
        if item.exercises:
            nb = nbformat.read(str(item.student), as_version=4)
            assert "grader = otter.Notebook" in nb.cells[0].source
            assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code")
            # the test cells live in the metadata (otter's), not among the cells
            assert not any(c.source.startswith("def test_") for c in nb.cells)
            assert set(nb.metadata["otter"]["tests"]) == set(item.exercises)
            assert item.autograder.exists()


@pytest.mark.slow
@pytest.mark.parametrize("notebook", NOTEBOOKS)
def test_student_version_fails_every_check_then_the_reference_passes(built, notebook):
    from nbclient import NotebookClient

    item = built[0][notebook]
    nb = nbformat.read(str(item.student), as_version=4)
    solution = nbformat.read(str(item.autograder), as_version=4)
    client = NotebookClient(
        nb, timeout=120, resources={"metadata": {"path": str(item.student.parent)}}
    )
    report = []
    with client.setup_kernel():
        # 1. the student version, untouched, top to bottom: no cell may raise
        for i, cell in enumerate(nb.cells):
            if cell.cell_type == "code":
                client.execute_cell(cell, i)
        checks = {
            c.source.split('"')[1]: c
            for c in nb.cells
            if c.cell_type == "code" and c.source.startswith("grader.check(")
        }
        assert list(checks) == list(item.exercises)
        for name, cell in checks.items():
            text = check_output(cell)
            assert "❌ Test case failed" in text and "CheckFailed: " in text, text
            assert UNFILLED[name] in " ".join(text.split()), text
            said = " ".join(text.split("CheckFailed: ")[1].split())
            report.append(f"student  {name:14s} fails:  {said[:100]}")
        # 2. the reference solutions, from the autograder version, into the answer cells
        tags = [c.metadata.get("tags", []) for c in nb.cells]
        answers = [i for i, t in enumerate(tags) if "otter_answer_cell" in t]
        filled = 0
        for i in answers:
            if nb.cells[i].cell_type != "code":
                continue  # a written answer, graded by hand
            reference = solution.cells[i]
            assert "otter_assign_solution_cell" in reference.metadata.get("tags", []), i
            nb.cells[i].source = reference.source
            client.execute_cell(nb.cells[i], i)
            filled += 1
        assert filled == len(checks)
        for name, cell in checks.items():
            client.execute_cell(cell, nb.cells.index(cell))
            text = check_output(cell)
            assert "All test cases passed!" in text, text
            said = " ".join(text.split(" results: All test cases passed!")[0].split())
            report.append(f"filled   {name:14s} passes: {said[:100]}")
    print("\n".join(report))


@pytest.mark.slow
def test_grade_notebook_grades_a_submission(tmp_path):
    from turtlesim2d.student import grade_notebook

    nb = nbformat.v4.new_notebook()
    nb.metadata["otter"] = {"assignment_name": "01_angle_wrapping"}
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3"}
    nb.cells = [
        nbformat.v4.new_code_cell("import math"),
        nbformat.v4.new_code_cell(
            "def wrap_angle(a):\n    return math.atan2(math.sin(a), math.cos(a))"
        ),
        nbformat.v4.new_code_cell("raise RuntimeError('a broken cell does not stop grading')"),
        nbformat.v4.new_code_cell(
            "def heading_error(d, m):\n    return (d - m + math.pi) % (2 * math.pi) - math.pi"
        ),
    ]
    path = tmp_path / "my_submission.ipynb"
    nbformat.write(nb, str(path))
    results = {r.exercise: r for r in grade_notebook(path)}
    assert set(results) == {"wrap_angle", "heading_error"}
    assert not results["wrap_angle"].passed
    assert "half-open" in " ".join(results["wrap_angle"].message.split())
    assert results["heading_error"].passed, results["heading_error"].message

    plain = tmp_path / "plain.ipynb"
    nbformat.write(nbformat.v4.new_notebook(), str(plain))
    with pytest.raises(InputError, match="no otter assignment name"):
        grade_notebook(plain)

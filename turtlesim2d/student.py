"""Student versions of the notebooks, and grading a submitted one (otter-grader underneath).

The notebooks in ``notebooks/`` are the source: they hold the solutions, between otter-grader's
``# BEGIN SOLUTION`` / ``# END SOLUTION`` markers, and a test cell per exercise that calls
:func:`turtlesim2d.exercises.check`. :func:`build` runs ``otter assign`` on each notebook that
has an ``# ASSIGNMENT CONFIG`` cell and writes

* ``student/NN_name.ipynb``: the student version (solutions replaced by ``...``, outputs and test
  cells removed, a ``grader.check("name")`` cell after each exercise, otter's tests in the
  notebook's metadata), plus a copy of every notebook without exercises;
* ``build/assign/NN_name/autograder/NN_name.ipynb``: the autograder version (solutions kept and
  the check cells added), what :func:`grade_notebook` and the tests compare against.

``make student`` is ``python -m turtlesim2d.student build``; ``python -m turtlesim2d.student
grade SUBMISSION.ipynb [--json]`` grades a submitted notebook with the same checks.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import nbformat

from turtlesim2d.errors import InputError
from turtlesim2d.exercises import EXERCISES, CheckResult

__all__ = ["BuiltNotebook", "build", "grade_notebook", "has_exercises", "main"]

#: Where the kit's source notebooks are, relative to the kit's top folder.
ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class BuiltNotebook:
    """One notebook of a :func:`build`.

    Parameters
    ----------
    source : pathlib.Path
        The source (solution) notebook.
    student : pathlib.Path
        The student version written.
    autograder : pathlib.Path or None
        The autograder version (solutions and checks), None for a notebook without exercises.
    exercises : tuple of str
        The names of its exercises (``grader.check`` names), in order.
    """

    source: Path
    student: Path
    autograder: Path | None
    exercises: tuple[str, ...]


def has_exercises(path: str | Path) -> bool:
    """Return whether a notebook has an otter-grader ``# ASSIGNMENT CONFIG`` cell.

    Parameters
    ----------
    path : str or pathlib.Path
        The notebook.

    Returns
    -------
    bool
        True for a source notebook with exercises.
    """
    nb = nbformat.read(str(path), as_version=4)
    return any(
        c.cell_type == "raw" and c.source.lstrip().lower().startswith("# assignment config")
        for c in nb.cells
    )


def _checks_in(path: Path) -> tuple[str, ...]:
    nb = nbformat.read(str(path), as_version=4)
    names = []
    for cell in nb.cells:
        src = cell.source.strip()
        if cell.cell_type == "code" and src.startswith('grader.check("'):
            names.append(src.split('"')[1])
    return tuple(names)


def build(
    source: str | Path = ROOT / "notebooks",
    out: str | Path = ROOT / "student",
    work: str | Path = ROOT / "build" / "assign",
) -> list[BuiltNotebook]:
    """Write the student versions of the notebooks (and keep the autograder versions).

    Parameters
    ----------
    source : str or pathlib.Path, optional
        Folder of the source notebooks (``notebooks/``).
    out : str or pathlib.Path, optional
        Folder for the student versions (``student/``); emptied first.
    work : str or pathlib.Path, optional
        Folder for otter-grader's own output, the autograder versions among it.

    Returns
    -------
    list of BuiltNotebook
        One entry per notebook written, in name order.

    Raises
    ------
    InputError
        If ``source`` has no notebooks, or a check cell names no known exercise.
    """
    with warnings.catch_warnings():  # ipylab, which otter imports, uses a deprecated traitlets form
        warnings.simplefilter("ignore", DeprecationWarning)
        from otter.assign import main as otter_assign

    source, out, work = Path(source).resolve(), Path(out).resolve(), Path(work).resolve()
    notebooks = sorted(source.glob("*.ipynb"))
    if not notebooks:
        raise InputError(f"no notebooks in {source}: give the folder of the source notebooks")
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    built = []
    for nb in notebooks:
        target = out / nb.name
        if not has_exercises(nb):
            shutil.copy2(nb, target)
            built.append(BuiltNotebook(nb, target, None, ()))
            continue
        result = work / nb.stem
        otter_assign(str(nb), str(result), no_pdfs=True, no_run_tests=True)
        shutil.copy2(result / "student" / nb.name, target)
        names = _checks_in(target)
        unknown = [n for n in names if n not in EXERCISES]
        if unknown:
            raise InputError(
                f"{nb.name} checks {', '.join(unknown)}, which turtlesim2d.exercises does not "
                "know: add it to EXERCISES"
            )
        built.append(BuiltNotebook(nb, target, result / "autograder" / nb.name, names))
    return built


_GRADE_CELL = """\
import json as _json
from turtlesim2d.exercises import EXERCISES as _EXERCISES, check as _check
print("TURTLESIM2D-GRADES " + _json.dumps([
    _check(_name, globals()).to_dict()
    for _name, _exercise in _EXERCISES.items() if _exercise.notebook == {notebook!r}
]))
"""


def grade_notebook(path: str | Path, *, timeout: float = 120.0) -> list[CheckResult]:
    """Run a submitted notebook top to bottom and grade each of its exercises.

    The notebook runs in a fresh kernel in a scratch folder (cells that raise do not stop
    it: a later exercise can still pass), then :func:`turtlesim2d.exercises.check` runs on
    its globals for every exercise of that notebook.

    Parameters
    ----------
    path : str or pathlib.Path
        The submitted ``.ipynb`` (a student version filled in).
    timeout : float, optional
        Seconds each cell may take.

    Returns
    -------
    list of CheckResult
        One per exercise of the notebook, in :data:`~turtlesim2d.exercises.EXERCISES` order.

    Raises
    ------
    InputError
        If the file is not a notebook of the kit (no otter assignment name).
    """
    from nbclient import NotebookClient

    path = Path(path)
    try:
        nb = nbformat.read(str(path), as_version=4)
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read {path} as a notebook: {exc}") from None
    name = nb.metadata.get("otter", {}).get("assignment_name")
    if not name:
        raise InputError(
            f"{path} has no otter assignment name in its metadata: is it a student version "
            "written by `make student`?"
        )
    notebook = f"{name}.ipynb"
    if not any(e.notebook == notebook for e in EXERCISES.values()):
        raise InputError(f"{path} is {notebook}, which has no exercises")
    nb.cells.append(nbformat.v4.new_code_cell(_GRADE_CELL.format(notebook=notebook)))
    with tempfile.TemporaryDirectory(prefix="turtlesim2d-grade-") as tmp:
        nbformat.write(nb, str(Path(tmp) / notebook))  # otter.Notebook reads it by this name
        client = NotebookClient(
            nb, timeout=timeout, allow_errors=True, resources={"metadata": {"path": tmp}}
        )
        client.execute()
    for output in nb.cells[-1].get("outputs", []):
        text = output.get("text", "")
        for line in text.splitlines():
            if line.startswith("TURTLESIM2D-GRADES "):
                rows = json.loads(line.split(" ", 1)[1])
                keys = ("exercise", "passed", "message", "details", "seconds")
                return [CheckResult(*(r[k] for k in keys)) for r in rows]
    raise InputError(f"grading {path} gave no result: {nb.cells[-1].get('outputs')}")


def main(argv: list[str] | None = None) -> int:
    """Run ``python -m turtlesim2d.student build`` or ``... grade NOTEBOOK``.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (``sys.argv[1:]`` by default).

    Returns
    -------
    int
        Exit status: 0, 1 when a graded exercise failed, 2 for bad input.
    """
    parser = argparse.ArgumentParser(prog="python -m turtlesim2d.student", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="write the student versions into student/")
    b.add_argument("--source", default=str(ROOT / "notebooks"))
    b.add_argument("--out", default=str(ROOT / "student"))
    b.add_argument("--work", default=str(ROOT / "build" / "assign"))
    g = sub.add_parser("grade", help="grade a submitted notebook with the exercise checks")
    g.add_argument("notebook")
    g.add_argument("--json", action="store_true", help="one JSON list on stdout")
    args = parser.parse_args(argv)
    try:
        if args.command == "build":
            start = time.perf_counter()
            built = build(args.source, args.out, args.work)
            for item in built:
                what = ", ".join(item.exercises) if item.exercises else "no exercises (copied)"
                print(f"{item.student}: {what}")
            n = sum(len(item.exercises) for item in built)
            print(
                f"{len(built)} notebooks, {n} checked exercises, in "
                f"{time.perf_counter() - start:.1f} s; autograder versions in {args.work}"
            )
            return 0
        results = grade_notebook(args.notebook)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps([r.to_dict() for r in results], indent=2))
    else:
        for r in results:
            print(f"{'PASS' if r.passed else 'FAIL'}  {r}\n")
        print(f"{sum(r.passed for r in results)} of {len(results)} exercises passed")
    return 0 if all(r.passed for r in results) else 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

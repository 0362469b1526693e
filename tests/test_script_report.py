"""The report of a student's own closed_loop.py (turtlesim2d.script_report, `turtlesim2d report`).

What it must be about: the script given, never the kit. The trajectory figure is the
script's own trajectory.csv beside the graded ground truth, the code excerpts are lines of
that file, and the Kp/Kd runs are the script itself when it reads ~kp and ~kd.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import matplotlib
import nbformat
import numpy as np
import pytest
from pypdf import PdfReader

from turtlesim2d.cli import main
from turtlesim2d.errors import InputError
from turtlesim2d.mission import run_mission
from turtlesim2d.runtime import grade_script
from turtlesim2d.script_report import (
    PARTS,
    arrivals,
    build_report,
    heading_to_vertices,
    pdf_pages,
    render_report,
    template_notebook,
)

matplotlib.use("Agg")

SCRIPTS = Path(__file__).parent / "scripts"
PARAMS = SCRIPTS / "params_pd.py"
NOTEBOOK = Path(__file__).resolve().parents[1] / "notebooks" / "05_report.ipynb"
GAINS = [(2.0, 0.5), (8.0, 2.0), (12.0, 4.0)]


@pytest.fixture(scope="module")
def rep():
    return build_report(PARAMS, name="Ada Lovelace", gains=GAINS)


@pytest.fixture(scope="module")
def hard():
    """A script that hard-codes its gains: the Kp/Kd runs are the kit's mission."""
    return build_report(SCRIPTS / "correct_pd.py", gains=GAINS, robust=False, closed_loop=False)


def texts(rep, part):
    return "\n".join(i for i in rep.items(part) if isinstance(i, str))


def figures(rep, part):
    return [i for i in rep.items(part) if not isinstance(i, str)]


# -- what it is about --------------------------------------------------------------------------
def test_the_graded_run_is_the_scripts_own(rep):
    again = grade_script(PARAMS)
    assert np.array_equal(rep.result.truth.x, again.truth.x)
    assert np.array_equal(rep.result.command_log, again.command_log)
    assert rep.result.grade.score == 60 and rep.result.script.name == "params_pd.py"


def test_figure_1_is_its_trajectory_csv_beside_the_ground_truth(rep):
    (fig,) = figures(rep, "trajectory")
    left, right = fig.axes
    own, truth = rep.result.script_trajectory, rep.result.truth
    path = left.get_lines()[0]
    assert np.array_equal(path.get_xdata(), own.x) and np.array_equal(path.get_ydata(), own.y)
    graded = right.get_lines()[0]
    assert np.array_equal(graded.get_xdata(), truth.x) and len(truth) > 20 * len(own)
    rings = [ln for ln in right.get_lines() if ln.get_marker() == "o"]
    assert len(rings) == 1 and np.array_equal(rings[0].get_xdata(), own.x)
    assert (left.get_xlim(), left.get_ylim()) == ((-1.0, 5.0), (-1.0, 5.0))  # visualize.py's
    caption = texts(rep, "trajectory")
    assert caption.startswith("**Figure 1.** Left: its own `trajectory.csv`")
    assert f"({len(own)} points)" in caption and f"({len(truth)} samples)" in caption
    assert "Verdict: 4/4 vertices, on time: 60.0/60 points" in caption


def test_the_note_names_the_vertex_its_sparse_log_does_not_show(rep):
    note = texts(rep, "trajectory").split("*Note.* ")[1]
    own = rep.result.script_trajectory
    nearest = np.min(np.hypot(own.x, own.y))  # the log's nearest point to [0, 0]
    assert nearest > 0.1
    assert "does not show [0, 0] (the robot came within 0.026 m" in note
    assert f"the nearest logged point is {nearest:.2f} m away" in note
    assert "graded on its trajectory.csv it would get 3/4" in note
    assert "[4, 0]" not in note  # its log does show the others


def test_the_code_excerpts_are_lines_of_the_given_file(rep):
    code = texts(rep, "code")
    lines = PARAMS.read_text().splitlines()
    shown = re.findall(r"^ *(\d+)  (.*)$", code, re.M)
    assert len(shown) > 60
    for number, text in shown:
        assert lines[int(number) - 1].rstrip() == text.rstrip()
    assert "**`class Controller`**" in code and "Turtlebot.odom_callback()" in code
    assert "HeadingController" not in code


def test_the_verdict_table_is_the_grade(rep):
    table = texts(rep, "verdict")
    for v in rep.result.grade.vertices:
        row = f"| [{v.target[0]:g}, {v.target[1]:g}] | yes | {v.min_distance:.3f} |"
        assert row in table
    assert "| **total** | | | | **60 / 60** |" in table
    assert "**Robot:** stopped" in table
    assert "**The rubric's readings:** 4/4; 3/4 if graded on its own trajectory.csv." in table


def test_robustness_and_the_closed_loop_check_are_of_the_script(rep):
    assert rep.robustness.n_variants == 12 and rep.robustness.subject.endswith("params_pd.py")
    caption = texts(rep, "robustness")
    assert "How sure: 4/4 under 12 of 12 variants" in caption
    assert "| plugin, slip 0.9 | 4/4 |" in caption
    assert texts(rep, "closed_loop").startswith("**Closed-loop check** (the kit's")
    assert rep.closed_loop.verdict == "closed loop"


def test_the_timeline_is_its_own_cmd_vel(rep):
    (fig,) = figures(rep, "timeline")
    _, ax_v, ax_w = fig.axes
    cmd = rep.result.command_log
    commanded = ax_w.get_lines()[0]
    assert np.array_equal(commanded.get_xdata()[:-1], cmd[:, 0])
    assert np.array_equal(commanded.get_ydata()[:-1], cmd[:, 2])
    assert commanded.get_label() == "commanded (its cmd_vel)"
    assert ax_v.get_lines()[1].get_label() == "what the robot did (30 Hz)"
    assert ax_w.get_xlim() == (0.0, rep.result.mission_time)


def test_the_heading_error_turns_to_each_next_vertex():
    r = grade_script(PARAMS)
    t, err, target = heading_to_vertices(r.truth, r.grade)
    at = arrivals(r.truth, r.grade)
    assert np.all(np.diff(at) > 10) and np.all(at < r.mission_time)
    # before the first arrival it drives along the first leg (error ~ 0); right after each
    # arrival the next vertex is 90 degrees to its left (the square turns left)
    first = t < at[0] - 1
    assert np.nanmax(np.abs(err[first & (t > 2)])) < 0.05
    for a in at[:3]:
        k = np.searchsorted(t, a) + 1
        assert err[k] == pytest.approx(np.pi / 2, abs=0.1)
    assert np.isnan(err[t > at[3] + 0.1]).all() and target.max() == 4


# -- the Kp/Kd section: the script itself, or the kit's mission ---------------------------------
def test_a_script_that_reads_its_gains_is_rerun_at_each(rep):
    study = rep.gains
    assert study.source == "script" and study.note is None
    assert [(r.kp, r.kd) for r in study.runs] == GAINS
    # (2, 0.5) are its own defaults: that run is the nominal run itself
    assert np.array_equal(study.runs[0].trajectory.x, rep.result.truth.x)
    again = grade_script(PARAMS, args=["_kp:=8.0", "_kd:=2.0"])
    assert np.array_equal(study.runs[1].trajectory.x, again.truth.x)
    assert study.runs[2].timed_out and study.runs[2].status == "timed out"
    text = texts(rep, "gains")
    assert "so every run below is **your own script**, unmodified" in text
    assert "~kp (line" in text and "`_kp:=2.0 _kd:=0.5`" in text
    assert "| 12 | 4 | 240.0 ✗ |" in text and "| timed out |" in text


def test_a_script_with_hard_coded_gains_gets_the_kits_mission_and_is_told(hard):
    study = hard.gains
    assert study.source == "kit"
    for run, (kp, kd) in zip(study.runs, GAINS, strict=True):
        m = run_mission(kp=kp, kd=kd)
        assert np.array_equal(run.trajectory.x, m.trajectory.x)
    text = texts(hard, "gains")
    assert "**the kit's own mission**" in text and "not your controller" in text
    assert 'Kp = rospy.get_param(\\"~kp\\", 2.0)' in text or 'rospy.get_param("~kp"' in text
    assert "| kit mission |" not in text  # no status column for the kit's runs
    assert hard.robustness is None and "not checked" in texts(hard, "robustness")


def test_a_script_that_reads_but_ignores_its_gains_is_noted(tmp_path):
    ignored = tmp_path / "closed_loop.py"
    ignored.write_text(PARAMS.read_text().replace("Controller(P=Kp, D=Kd)",
                                                  "Controller(P=2.0, D=0.5)"))
    r = build_report(ignored, gains=[(2.0, 0.5), (4.0, 1.0)], robust=False, closed_loop=False)
    assert r.gains.source == "script"
    assert "Its commands were the same at every gain set" in texts(r, "gains")


# -- parts, numbering, the banner ----------------------------------------------------------------
def test_every_part_renders_and_numbers_run_in_order(rep):
    numbers = []
    for part in PARTS:
        for item in rep.items(part):
            if isinstance(item, str):
                numbers += re.findall(r"\*\*(Figure|Table) (\d+)\.\*\*", item)
    figs = [int(n) for kind, n in numbers if kind == "Figure"]
    tabs = [int(n) for kind, n in numbers if kind == "Table"]
    assert figs == list(range(1, len(figs) + 1)) and len(figs) == 5
    assert tabs == list(range(1, len(tabs) + 1)) and len(tabs) == 4
    assert rep.items("sweep") == []
    with pytest.raises(InputError, match="unknown part"):
        rep.items("appendix")


def test_the_title_names_the_student_and_flags_the_kits_example(rep, tmp_path):
    title = texts(rep, "title")
    assert "**Ada Lovelace** · RBE 500" in title
    assert "is the kit's own example solution" in title
    mine = tmp_path / "closed_loop.py"
    mine.write_text("\n".join(ln for ln in PARAMS.read_text().splitlines()
                              if "turtlesim2d example:" not in ln))
    r = build_report(mine, gains=[(2.0, 0.5)], robust=False, closed_loop=False)
    assert "example" not in texts(r, "title") and "*[Your name]*" in texts(r, "title")


def test_bad_input(tmp_path):
    with pytest.raises(InputError, match="no such script"):
        build_report(tmp_path / "closed_loop.py")
    with pytest.raises(InputError, match="pairs"):
        build_report(PARAMS, gains=[(1.0,)], robust=False, closed_loop=False)


# -- the template and the PDF --------------------------------------------------------------------
def test_notebook_05_is_the_template():
    stored = nbformat.read(NOTEBOOK, as_version=4)
    template = template_notebook()
    assert [(c.cell_type, c.source, c.metadata.get("tags")) for c in stored.cells] == [
        (c.cell_type, c.source, c.metadata.get("tags")) for c in template.cells]
    first_code = next(c for c in stored.cells if c.cell_type == "code")
    assert 'MY_SCRIPT = "closed_loop.py"' in first_code.source and "MY_NAME" in first_code.source
    # the script it reads is the kit's example, the parameterised fixture
    assert (NOTEBOOK.parent / "closed_loop.py").read_bytes() == PARAMS.read_bytes()


@pytest.mark.slow
def test_turtlesim2d_report_writes_the_pdf_of_the_script(tmp_path, capsys):
    out = tmp_path / "ros4_report.pdf"
    code = main(["report", str(PARAMS), "-o", str(out), "--name", "Ada Lovelace",
                 "--gains", "2,0.5 8,2", "--ipynb", str(tmp_path / "mine.ipynb")])
    printed = capsys.readouterr()
    assert code == 0 and printed.err == ""
    assert re.match(rf"wrote {re.escape(str(out))} \(\d+ pages, [\d.]+ s\)", printed.out)
    pages = [p.extract_text() for p in PdfReader(out).pages]
    assert len(pages) == pdf_pages(out) >= 5
    text = "\n".join(pages)
    assert "Ada Lovelace" in text and "params_pd.py" in text and "[Your text]" in text
    assert "def odom_callback(self, msg):" in text and "Figure 1." in text
    assert "over-" not in text and "overshoot" in text  # table headers are not hyphenated
    # a table's caption is on its table's page
    for caption, row in (("Table 1.", "on time (240 s)"), ("Table 2.", "plugin, slip 0.9"),
                         ("Table 3.", "deviation"), ("Table 4.", "phase margin")):
        page = next(p for p in pages if caption in p)
        assert row in page, caption
    assert "GAIN_SETS =" not in text and "rep.show" not in text  # settings and code hidden
    written = nbformat.read(tmp_path / "mine.ipynb", as_version=4)
    injected = [c for c in written.cells if "injected-parameters" in c.metadata.get("tags", [])]
    assert len(injected) == 1 and "MY_NAME = 'Ada Lovelace'" in injected[0].source


@pytest.mark.slow
def test_the_students_own_notebook_keeps_their_prose(tmp_path):
    nb = template_notebook()
    approach = next(c for c in nb.cells if c.source.startswith("## 1 Approach"))
    approach.source = "## 1 Approach\n\nI turn first, then drive: MY OWN WORDS."
    mine = tmp_path / "my_report.ipynb"
    nbformat.write(nb, mine)
    shutil.copy(PARAMS, tmp_path / "closed_loop.py")
    out = render_report(tmp_path / "closed_loop.py", tmp_path / "r.pdf", notebook=mine,
                        gains=[(2.0, 0.5)])
    text = "\n".join(p.extract_text() for p in PdfReader(out).pages)
    assert "MY OWN WORDS" in text and "Your Name" in text  # its own MY_NAME kept


def test_a_notebook_without_a_settings_cell_is_refused(tmp_path):
    nb = nbformat.v4.new_notebook()
    nb.cells.append(nbformat.v4.new_markdown_cell("# hello"))
    bad = tmp_path / "x.ipynb"
    nbformat.write(nb, bad)
    with pytest.raises(InputError, match="no settings cell tagged 'parameters'"):
        render_report(PARAMS, tmp_path / "r.pdf", notebook=bad)
    with pytest.raises(InputError, match="no such notebook"):
        render_report(PARAMS, tmp_path / "r.pdf", notebook=tmp_path / "none.ipynb")


def test_a_failing_cell_is_one_line(tmp_path):
    nb = template_notebook()
    nb.cells[2].source = "raise ValueError('the kit broke here')"
    bad = tmp_path / "x.ipynb"
    nbformat.write(nb, bad)
    with pytest.raises(InputError) as info:
        render_report(PARAMS, tmp_path / "r.pdf", notebook=bad)
    assert str(info.value) == "the report notebook failed: ValueError: the kit broke here"
    assert not (tmp_path / "r.pdf").exists()


def test_report_command_line_errors_write_nothing(tmp_path, capsys):
    (tmp_path / "t.csv").write_text("0,0\n")
    for argv, message in (
        (["report", str(tmp_path / "none.py")], "no such script"),
        (["report", str(tmp_path / "t.csv")], "no such script"),
        (["report", str(PARAMS), "-o", str(tmp_path / "r.png")], "the report is a PDF"),
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and message in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]

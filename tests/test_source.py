"""Reading a student's closed_loop.py with ast: its gain parameters and its code excerpts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from turtlesim2d.errors import InputError
from turtlesim2d.runtime import grade_script
from turtlesim2d.source import code_excerpts, gain_parameters

SCRIPTS = Path(__file__).parent / "scripts"
PARAMS = SCRIPTS / "params_pd.py"


def line_of(path, text):
    """The 1-based line of the first line of ``path`` that contains ``text``."""
    lines = path.read_text().splitlines()
    return next(i for i, line in enumerate(lines, start=1) if text in line)


# -- gain parameters ---------------------------------------------------------------------------
def test_params_fixture_reads_both_gains_at_their_lines():
    p = gain_parameters(PARAMS)
    assert p.reads_both and p.problem() is None
    assert p.kp.name == "~kp" and p.kp.line == line_of(PARAMS, 'get_param("~kp"')
    assert p.kd.name == "~kd" and p.kd.line == line_of(PARAMS, 'get_param("~kd"')
    assert (p.kp.default, p.kd.default) == ("2.0", "0.5")
    assert p.defaults == (2.0, 0.5)
    assert p.args(4, 1) == ["_kp:=4.0", "_kd:=1.0"]  # floats, so that the script reads floats


def test_hard_coded_gains_are_refused_in_one_line_that_says_what_to_write():
    p = gain_parameters(SCRIPTS / "correct_pd.py")
    assert not p.reads_both and p.kp is None and p.kd is None
    problem = p.problem()
    assert "\n" not in problem and problem.startswith("correct_pd.py does not read ~kp or ~kd")
    assert 'Kp = rospy.get_param("~kp", 2.0)' in problem


@pytest.mark.parametrize(
    ("source", "kp", "kd"),
    [
        ('from rospy import get_param\nK = get_param("~Kp")\nD = get_param("~Kd", 1)', "~Kp",
         "~Kd"),
        ('rospy.get_param(param_name="~k_p", default=3)\nrospy.get_param_cached("~kd")', "~k_p",
         "~kd"),
        ('rospy.get_param("kp")\nrospy.get_param("/kd")', None, None),  # not private
        ('name = "~kp"\nrospy.get_param(name)\nrospy.get_param("~" + "kd")', None, None),
        ('rospy.get_param("~kv", 1.0)\nrospy.get_param("~kd")', None, "~kd"),
    ],
)
def test_which_calls_count(source, kp, kd):
    p = gain_parameters(source=source)
    assert (p.kp.name if p.kp else None, p.kd.name if p.kd else None) == (kp, kd)


def test_only_the_missing_gain_is_named():
    p = gain_parameters(source='import rospy\nKp = rospy.get_param("~kp", 2.0)\n')
    assert p.kp.line == 2 and p.kd is None
    assert "does not read ~kd with rospy.get_param (it reads ~kp (line 2))" in p.problem()
    assert p.args(3, 1) == ["_kp:=3.0"]


def test_a_python2_script_says_it_does_not_parse():
    p = gain_parameters(SCRIPTS / "python2_only.py")
    assert p.error.startswith("does not parse as Python 3: line ")
    assert p.problem().startswith("python2_only.py: does not parse as Python 3")


def test_a_missing_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        gain_parameters(tmp_path / "closed_loop.py")
    with pytest.raises(InputError, match="no such file"):
        code_excerpts(tmp_path / "closed_loop.py")


def test_the_params_fixture_is_correct_pd_with_its_gains_as_parameters():
    """Same commands as correct_pd.py at its defaults; other commands at other gains."""
    hard = grade_script(SCRIPTS / "correct_pd.py")
    same = grade_script(PARAMS)
    other = grade_script(PARAMS, args=gain_parameters(PARAMS).args(4, 1))
    assert np.array_equal(hard.command_log, same.command_log)
    assert not np.array_equal(same.command_log, other.command_log)
    assert "heading PD: Kp=4, Kd=1" in other.output
    assert other.grade.score == 60


# -- code excerpts -----------------------------------------------------------------------------
def test_excerpts_are_the_files_own_lines_with_their_numbers():
    ex = code_excerpts(PARAMS)
    lines = PARAMS.read_text().splitlines()
    assert [(e.kind, e.name) for e in ex.items] == [
        ("controller", "class Controller"),
        ("callback", "Turtlebot.odom_callback()"),
        ("loop", "Turtlebot.run()"),
        ("loop", "Turtlebot.rotate_towards()"),
        ("loop", "Turtlebot.drive_to()"),
    ]
    for e in ex.items:
        assert list(e.lines) == lines[e.start - 1 : e.end]
    controller = ex.items[0]
    assert controller.start == line_of(PARAMS, "class Controller")
    update = line_of(PARAMS, "def update(self, current_value)")
    assert f"{update}      def update(self, current_value):" in controller.numbered()
    assert ex.missing == () and ex.note is None and ex.total_lines == len(lines)


def test_excerpts_never_come_from_the_kit(tmp_path):
    """A student's own Controller: the excerpt is theirs, word for word, not the kit's."""
    script = tmp_path / "closed_loop.py"
    script.write_text(
        "import rospy\n"
        "# my own PD, written by me\n"
        "class MyPD:\n"
        "    def update(self, e):\n"
        "        return 3.25 * e  # ZEBRA\n"
        "def on_odom(msg):\n"
        "    pass\n"
        "rospy.Subscriber('odom', object, on_odom)\n"
        "def main():\n"
        "    while True:\n"
        "        break\n"
    )
    ex = code_excerpts(script)
    text = ex.markdown()
    assert [e.name for e in ex.items] == ["class MyPD", "on_odom()", "main()"]
    assert ex.items[0].start == 2  # the comment right above the class comes with it
    assert "5          return 3.25 * e  # ZEBRA" in text
    assert "HeadingController" not in text and "wrap_angle" not in text
    assert "(lines 2–5 of `closed_loop.py`)" in text


def test_a_script_without_a_controller_class_says_what_is_missing():
    ex = code_excerpts(SCRIPTS / "open_loop_timed.py")
    assert ex.missing == ("controller",)
    assert "Not found in `open_loop_timed.py` by the kit: a controller class" in ex.markdown()


def test_a_flat_script_shows_its_while_loop(tmp_path):
    script = tmp_path / "closed_loop.py"
    script.write_text("import rospy\nx = 0\nwhile x < 3:\n    x += 1\n")
    ex = code_excerpts(script)
    assert [(e.kind, e.start, e.end) for e in ex.items] == [("loop", 3, 4)]


def test_nothing_found_or_no_parse_shows_the_whole_file(tmp_path):
    flat = tmp_path / "closed_loop.py"
    flat.write_text("import rospy\nrospy.init_node('x')\n")
    ex = code_excerpts(flat)
    assert ex.whole_file and ex.items[0].lines == ("import rospy", "rospy.init_node('x')")
    assert "the whole file is shown" in ex.markdown()
    py2 = code_excerpts(SCRIPTS / "python2_only.py")
    assert py2.whole_file and "does not parse as Python 3" in py2.note
    assert py2.items[0].end == len((SCRIPTS / "python2_only.py").read_text().splitlines())

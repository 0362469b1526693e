"""What both grading modes share on the grader's side: the clock's start, error diagnosis.

The topics and the odometry message are the channel's (:mod:`turtlesim2d.runtime.channel`).
This module imports only the standard library, so that it loads in the ``--ros`` simulator
node (Debian's Python) too.
"""

from __future__ import annotations

import re

__all__ = [
    "CLOCK_OFFSET_NS",
    "COAST_S",
    "GRACE_S",
    "NS",
    "STEP_NS",
    "diagnose",
    "parse_exception_line",
    "python2_markers",
    "traceback_tail",
]

NS = 1_000_000_000

#: ROS time when the script starts (ns). Gazebo has been running for a while when the
#: autograder starts a script, and rospy treats time 0 as "no clock yet"; 10 s avoids both.
CLOCK_OFFSET_NS = 10 * NS

#: The control period the ``--ros`` node steps in lock-step with (the template's Rate(10)).
STEP_NS = NS // 10

#: After a script ends, the robot is simulated this much longer to see whether it stops (s).
COAST_S = 3.0

#: Simulated time a script may run on after the shutdown at the time limit (s).
GRACE_S = 10.0

_PY2_SOURCE = (
    (re.compile(r"^\s*print\s+[^\s(=.,)\]]", re.M), "a print statement (print x)"),
    (re.compile(r"^\s*except\s+[\w.]+\s*,\s*\w+\s*:", re.M), "except X, e:"),
    (re.compile(r"^\s*raise\s+\w+\s*,", re.M), "raise X, message"),
    (re.compile(r"\braw_input\s*\("), "raw_input()"),
    (re.compile(r"\bxrange\s*\("), "xrange()"),
    (re.compile(r"\b\d+L\b"), "long literals (10L)"),
    (re.compile(r"\.has_key\s*\("), "dict.has_key()"),
    (re.compile(r"\bunicode\s*\("), "unicode()"),
    (re.compile(r"\biteritems\s*\("), "dict.iteritems()"),
    (re.compile(r"^\s*exec\s+['\"\w]", re.M), "an exec statement"),
)


def python2_markers(source: str) -> list[str]:
    r"""Return the Python-2-only constructs found in a script's source.

    Parameters
    ----------
    source : str
        The script's text.

    Returns
    -------
    list of str
        Descriptions such as ``"a print statement (print x)"``, at most one of each.

    Examples
    --------
    >>> python2_markers('print "hello"\nfor i in xrange(3): pass\n')
    ['a print statement (print x)', 'xrange()']
    """
    found = []
    for pattern, what in _PY2_SOURCE:
        if what and pattern.search(source):
            found.append(what)
    return found


def traceback_tail(text: str, lines: int = 6) -> str:
    r"""Return the last ``lines`` lines of the last traceback in ``text`` (or of ``text``).

    Parameters
    ----------
    text : str
        Standard error of a script, or a formatted traceback.
    lines : int
        How many lines to keep.

    Returns
    -------
    str
        The traceback's last lines (its innermost frames and the exception line).

    Examples
    --------
    >>> text = 'x\nTraceback (most recent call last):\n  File "a.py", line 1\nE: m\n'
    >>> traceback_tail(text, 2)
    '  File "a.py", line 1\nE: m'
    """
    chunk = text
    k = text.rfind("Traceback (most recent call last):")
    if k >= 0:
        chunk = text[k:]
    body = [ln for ln in chunk.rstrip("\n").splitlines() if ln.strip()]
    return "\n".join(body[-lines:])


_EXC_LINE = re.compile(
    r"^([A-Za-z_][\w.]*(?:Error|Exception|Exit|Interrupt|Warning|error))(?::\s?(.*))?$"
)


def diagnose(
    exc_type: str, message: str, source: str | None = None, *, ros: bool = False
) -> str:
    """Name the problem behind an exception that ended a script, with what to do.

    Parameters
    ----------
    exc_type : str
        The exception's class name (``"SyntaxError"``, ``"ModuleNotFoundError"``...).
    message : str
        Its message.
    source : str or None
        The script's text, to recognise Python 2 code.
    ros : bool
        True when the script ran against real ROS (``--ros``), False in-process.

    Returns
    -------
    str
        One sentence, e.g. ``"Python 2 code (a print statement (print x)): the assignment
        runs python3 ..."``.

    Examples
    --------
    >>> diagnose("ModuleNotFoundError", "No module named 'kobuki_msgs'")[:41]
    "it imports 'kobuki_msgs', which is not in"
    """
    markers = python2_markers(source) if source else []
    name = exc_type.rsplit(".", 1)[-1]
    found = f" ({', '.join(markers)})" if markers else ""
    py2_hint = (
        f"Python 2 code{found}: the assignment runs `python3 closed_loop.py`; port the "
        "script to Python 3 (print(...), except X as e:, range(), input())"
    )
    if name in ("SyntaxError", "TabError", "IndentationError"):
        if markers or "Missing parentheses in call to 'print'" in message:
            return py2_hint
        return f"the script does not compile ({name}: {message}); fix the line shown"
    if name == "NameError" and re.search(r"'(xrange|raw_input|unicode|basestring|long)'", message):
        return py2_hint
    if name in ("ModuleNotFoundError", "ImportError"):
        mod = re.search(r"No module named '([^']+)'", message)
        if mod:
            top = mod.group(1).split(".")[0]
            if ros:
                return (
                    f"it imports '{mod.group(1)}', which is not installed for the Python that "
                    f"runs the script (Debian's python3): install '{top}' for it (apt's "
                    "python3-* packages), or drop the import"
                )
            return (
                f"it imports '{mod.group(1)}', which is not installed here: the in-process "
                "stand-in provides rospy, tf, tf2_ros, genpy, std_msgs, geometry_msgs, "
                f"nav_msgs, rosgraph_msgs and tf2_msgs; install '{top}' for the Python that "
                "runs the script, grade with --ros, or drop the import"
            )
        cannot = re.search(r"cannot import name '([^']+)' from '([^']+)'", message)
        if cannot:
            return (
                f"it imports {cannot.group(1)} from {cannot.group(2)}, which does not have it "
                "(check the spelling; the stand-in has the messages of std_msgs, "
                "geometry_msgs, nav_msgs, rosgraph_msgs and tf2_msgs)"
            )
        return f"an import failed ({name}: {message})"
    return f"it crashed with {name}: {message}"


def parse_exception_line(tail: str) -> tuple[str, str] | None:
    r"""Return ``(type, message)`` of the exception line at the end of a traceback tail.

    Parameters
    ----------
    tail : str
        The last lines of a traceback.

    Returns
    -------
    tuple of str or None
        The exception's class name and message, or None if no exception line is found.

    Examples
    --------
    >>> parse_exception_line("  x = 1/0\nZeroDivisionError: division by zero")
    ('ZeroDivisionError', 'division by zero')
    """
    for line in reversed(tail.splitlines()):
        m = _EXC_LINE.match(line.strip())
        if m:
            return m.group(1), (m.group(2) or "").strip()
    return None

"""Checks for the notebook exercises: what is wrong with a student's answer, and where to look.

Each exercise of notebooks 01 to 03 has a check here: a plain function that takes the student's
objects (a function, a class, a few numbers) and returns a :class:`CheckResult` with
``passed`` and a ``message`` that says what is wrong and what to look at, never just
``False``. The checks run offline, in this process, in well under a second each, and they never
raise on a student's mistake: a function that returns nothing, raises, or loops forever (it is
stopped after :data:`CALL_TIME_LIMIT` s) gets a message instead.

The notebooks stay thin: their otter-grader test cells call :func:`check` with the notebook's
globals, so the same checks give a student instant feedback in JupyterLab (``grader.check``),
run in the test suite on the student and solution versions (``tests/test_exercises.py``), and
grade a submitted notebook (``otter run`` with the autograder that ``make student`` writes, or
:func:`check` on any namespace). :data:`EXERCISES` lists them.

Examples
--------
>>> import math
>>> def wrap_angle(angle):
...     return (angle + math.pi) % (2 * math.pi) - math.pi
>>> result = check_wrap_angle(wrap_angle)
>>> result.passed
False
>>> print(result.message.splitlines()[0])
1 of 21 cases wrong:
>>> check("poles", {"MY_POLES": [0.5, -0.2]}).passed
True
"""

from __future__ import annotations

import cmath
import contextlib
import math
import numbers
import re
import signal
import textwrap
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from turtlesim2d.angles import wrap_angle as _kit_wrap
from turtlesim2d.assignment import SQUARE, TOLERANCE
from turtlesim2d.controller import Controller as _KitController
from turtlesim2d.errors import InputError
from turtlesim2d.mission import DEFAULT_GAINS, MissionResult, run_mission

__all__ = [
    "CALL_TIME_LIMIT",
    "EXERCISES",
    "HAND_GAINS",
    "ROBUST_TIME_LIMIT",
    "CheckFailed",
    "CheckResult",
    "Exercise",
    "check",
    "check_controller",
    "check_heading_error",
    "check_jury_failure",
    "check_poles",
    "check_robust_gains",
    "check_wrap_angle",
    "fly_heading_error",
    "plot_heading_error",
]

#: How long one call of a student's code may take before it is stopped (s).
CALL_TIME_LIMIT: float = 1.0

#: The gain pair whose closed-loop poles notebook 02 asks for by hand (Kp, Kd).
HAND_GAINS: tuple[float, float] = (6.0, 1.0)

#: The time the robust square of notebook 03 must beat under every variant (s). The kit's
#: default gains take 46 s, so a student has to drive faster; about half of the gain sets
#: that fly the nominal gazebo square this fast fail under some variant of the ensemble.
ROBUST_TIME_LIMIT: float = 35.0

# Gains notebook 01 flies the student's heading error with: the naive error spins at [4, 4].
_SPIN_GAINS = (4.0, 1.0)


class CheckFailed(AssertionError):
    """Raised by :meth:`CheckResult.assert_passed`: the message is the check's."""


@dataclass(frozen=True)
class CheckResult:
    """The outcome of one exercise check.

    Parameters
    ----------
    exercise : str
        The exercise's name (a key of :data:`EXERCISES`).
    passed : bool
        Whether the answer is right.
    message : str
        What is wrong and what to look at, or, when it passed, what was checked.
    details : dict
        Numbers behind the verdict for an autograder or a plot (JSON-ready where possible:
        :meth:`to_dict` keeps the numbers and strings).
    seconds : float
        Wall time the check took (s).
    """

    exercise: str
    passed: bool
    message: str
    details: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)
    seconds: float = field(default=0.0, compare=False)

    def __str__(self) -> str:
        mark = "passed" if self.passed else "NOT passed yet"
        return f"{self.exercise}: {mark}\n{self.message}"

    def assert_passed(self) -> None:
        """Raise :class:`CheckFailed` with the message unless the check passed.

        Raises
        ------
        CheckFailed
            If ``passed`` is false; otter-grader shows its message under the check cell.
        """
        if not self.passed:
            raise CheckFailed(self.message)

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-ready dict: exercise, passed, message, seconds, simple details."""
        simple = {
            k: v
            for k, v in self.details.items()
            if isinstance(v, str | bool | int | float | type(None))
            or (isinstance(v, list | tuple) and all(isinstance(x, int | float | str) for x in v))
        }
        return {
            "exercise": self.exercise,
            "passed": self.passed,
            "message": self.message,
            "seconds": self.seconds,
            "details": simple,
        }


# ---------------------------------------------------------------------------------------------
# Calling a student's code safely
# ---------------------------------------------------------------------------------------------


class _TooSlow(BaseException):
    """Raised inside a student's code when it overruns.

    A BaseException, so that an ``except Exception`` in the student's code does not swallow it.
    """


@contextlib.contextmanager
def _time_limit(seconds: float) -> Iterator[None]:
    """Stop the block with :class:`_TooSlow` after ``seconds`` (POSIX main thread only)."""
    usable = hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()
    if not usable:  # pragma: no cover - Windows or a worker thread: no guard
        yield
        return

    def _alarm(signum, frame):
        raise _TooSlow

    previous = signal.signal(signal.SIGALRM, _alarm)
    outer = signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        if outer[0] > 0:  # pragma: no cover - someone else's timer: give it back
            signal.setitimer(signal.ITIMER_REAL, *outer)


@dataclass
class _Call:
    """What one call of student code gave: a value, or a sentence saying what went wrong."""

    value: Any = None
    problem: str | None = None
    error: BaseException | None = None


def _describe_exception(what: str, exc: BaseException) -> str:
    line = ""
    tb = exc.__traceback__
    while tb is not None:  # the deepest frame that is not the kit's own code
        if "turtlesim2d" not in tb.tb_frame.f_code.co_filename:
            line = f" (line {tb.tb_lineno} of your cell)"
        tb = tb.tb_next
    text = str(exc)
    return f"{what} raised {type(exc).__name__}{': ' + text if text else ''}{line}"


def _call(what: str, func: Callable[..., Any], *args: Any, limit: float = CALL_TIME_LIMIT) -> _Call:
    """Call student code; never raise (except KeyboardInterrupt)."""
    try:
        with _time_limit(limit):
            return _Call(value=func(*args))
    except _TooSlow:
        return _Call(
            problem=f"{what} did not return within {limit:g} s: a loop that never ends? "
            "(with NaN every comparison is false, so `while not (-pi <= a < pi)` never stops)"
        )
    except KeyboardInterrupt:
        raise
    except Exception as exc:
        return _Call(problem=_describe_exception(what, exc), error=exc)


def _as_real(value: Any) -> float | None:
    """Return the value as a float if it is one real number (numpy scalars too), else None."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        if isinstance(value, np.ndarray) and value.shape == () and value.dtype.kind in "if":
            return float(value)
        return None
    return float(value)


def _kind(value: Any) -> str:
    if value is None:
        return "None"
    if value is Ellipsis:
        return "... (the placeholder)"
    text = repr(value)
    if text.startswith("<") or len(text) > 60:  # a function, class or big object: name it
        named = getattr(value, "__name__", None)
        what = type(value).__name__
        return f"a {what} named {named}" if named else f"an object of type {what}"
    return f"{text} (of type {type(value).__name__})"


def _fmt(x: float) -> str:
    """Format an angle (rad) with the multiple of pi it is, e.g. ``-3.141593 (-pi)``."""
    text = f"{x:+.6f}"
    for k, name in ((1, "pi"), (-1, "-pi"), (2, "2 pi"), (-2, "-2 pi")):
        if abs(x - k * math.pi) < 1e-9:
            return f"{text} ({name})"
    return text


def _short(g: Any) -> str:
    """Say a grade in short: ``4/4 vertices``, ``1/4 vertices, timed out``."""
    text = f"{g.vertices_reached}/{len(g.vertices)} vertices"
    return text + (f", timed out at {g.time_limit:g} s" if g.timed_out else "")


def _placeholder(name: str, value: Any) -> str | None:
    """Say so if a value is still the notebook's placeholder; None otherwise."""
    if value is Ellipsis:
        return f"{name} is still ... (the placeholder): replace it with your answer"
    if value is None:
        return f"{name} is None: set it to your answer and run its cell"
    return None


# otter-grader shows a message inside HTML <pre> unescaped: a "<" that starts a tag would hide
# text, so such a "<" (from a repr or an exception's text) becomes a look-alike.
_TAG_START = re.compile(r"<(?=[A-Za-z/!?])")


#: Width the messages are wrapped to (JupyterLab breaks a long line of a <pre> mid-word).
MESSAGE_WIDTH = 88


def _wrap(message: str) -> str:
    """Wrap each line of a message; a ``  - `` item keeps its hanging indent."""
    out = []
    message = _UNIT.sub("\\1\u00a0\\2", message)  # keep a number with its unit
    for line in message.splitlines():
        stripped = line.lstrip()
        lead = line[: len(line) - len(stripped)]
        hang = lead + ("  " if stripped.startswith("- ") else "")
        out.append(
            textwrap.fill(
                stripped,
                MESSAGE_WIDTH,
                initial_indent=lead,
                subsequent_indent=hang,
                break_on_hyphens=False,
                break_long_words=False,
            )
        )
    return "\n".join(out).replace("\u00a0", " ")


_UNIT = re.compile(r"(\d) (s|m|m/s)\b")


def _done(
    exercise: str, passed: bool, message: str, start: float, **details: Any
) -> CheckResult:
    return CheckResult(
        exercise,
        passed,
        _wrap(_TAG_START.sub("\u2039", message)),
        details=details,
        seconds=time.perf_counter() - start,
    )


# ---------------------------------------------------------------------------------------------
# Notebook 01: wrap_angle and the heading error
# ---------------------------------------------------------------------------------------------

_PI = math.pi
_EPS = 1e-6

# (input, expected, label of the input as the message prints it)
_WRAP_CASES: tuple[tuple[float, float, str], ...] = (
    (0.0, 0.0, "0"),
    (1.0, 1.0, "1.0"),
    (-1.0, -1.0, "-1.0"),
    (_PI, -_PI, "pi"),
    (-_PI, -_PI, "-pi"),
    (_PI - _EPS, _PI - _EPS, "pi - 1e-6"),
    (_PI + _EPS, -_PI + _EPS, "pi + 1e-6"),
    (-_PI - _EPS, _PI - _EPS, "-pi - 1e-6"),
    (-_PI + _EPS, -_PI + _EPS, "-pi + 1e-6"),
    (1.5 * _PI, -0.5 * _PI, "3 pi / 2"),
    (-1.5 * _PI, 0.5 * _PI, "-3 pi / 2"),
    (2 * _PI, 0.0, "2 pi"),
    (-2 * _PI, 0.0, "-2 pi"),
    (4 * _PI, 0.0, "4 pi"),
    (-6 * _PI, 0.0, "-6 pi"),
    (20 * _PI, 0.0, "20 pi"),
    (2 * _PI + 0.5, 0.5, "2 pi + 0.5"),
    (7.0, 7.0 - 2 * _PI, "7.0"),
    (-7.0, -7.0 + 2 * _PI, "-7.0"),
    (100.0, 100.0 - 32 * _PI, "100.0"),
)
_WRAP_TOL = 1e-9


def _wrap_hint(x: float, got: float, want: float) -> str:
    """Say which mistake a wrong wrap_angle(x) = got most likely is."""
    if abs(got - _PI) < 1e-9 and abs(want + _PI) < 1e-9:
        return (
            "the interval is half-open, [-pi, pi): +pi and -pi are the same direction and a "
            "wrapped angle gives each direction one value, so +pi must come out as -pi "
            "(atan2(sin a, cos a) keeps +pi; (a + pi) % (2 pi) - pi does not)"
        )
    if abs(got - x) < 1e-12 and abs(want - x) > 1e-9:
        return (
            "the angle came back unchanged although it is outside [-pi, pi): look at the "
            "comparison that decides whether to wrap (>= or >, and both ends)"
        )
    k = (got - want) / (2 * _PI)
    if abs(k - round(k)) < 1e-6 and round(k) != 0:
        if got >= _PI or got < -_PI:
            return (
                f"that is off by {round(k):+d} x 2 pi and outside [-pi, pi): one subtraction "
                "of 2 pi is not enough for angles more than a turn away (use a while loop, "
                "math.remainder or the modulo)"
            )
        return f"that is off by {round(k):+d} x 2 pi: check the ends of the interval"
    if abs(got - math.degrees(want)) < 1e-6 or abs(got) > 7.0:
        return "degrees? The kit works in radians (REP 103)"
    return "expected x - 2 pi k for the whole k that lands in [-pi, pi)"


def check_wrap_angle(wrap_angle: Callable[[float], float]) -> CheckResult:
    """Check a student's ``wrap_angle``: [-pi, pi) at both ends, multiples of 2 pi, NaN.

    Parameters
    ----------
    wrap_angle : callable
        The student's ``wrap_angle(angle) -> float`` (rad). It must map every finite angle
        into the half-open interval [-pi, pi) (so +pi becomes -pi), keep angles already
        inside, and raise ``ValueError`` for NaN.

    Returns
    -------
    CheckResult
        Failed with every wrong case listed (input, what came back, what was expected and
        the likely mistake), or passed.

    Examples
    --------
    >>> import math
    >>> check_wrap_angle(lambda a: math.remainder(a, 2 * math.pi)).passed
    False
    >>> from turtlesim2d.angles import wrap_angle
    >>> check_wrap_angle(wrap_angle).passed
    True
    """
    start = time.perf_counter()
    name = "wrap_angle"
    if (p := _placeholder(name, wrap_angle)) or not callable(wrap_angle):
        msg = p or (
            f"wrap_angle is {_kind(wrap_angle)}, not a function: define def wrap_angle(angle):"
        )
        return _done(name, False, msg, start)
    wrong: list[str] = []
    for x, want, label in _WRAP_CASES:
        call = _call(f"wrap_angle({label})", wrap_angle, x)
        if call.problem:
            wrong.append(call.problem)
            if "did not return" in call.problem:
                break
            continue
        got = _as_real(call.value)
        if got is None:
            if call.value is None:
                return _done(
                    name,
                    False,
                    f"not written yet: wrap_angle({label}) returned None, so the function "
                    "does not return anything (replace the ... with your code, ending in "
                    "return)",
                    start,
                )
            wrong.append(f"wrap_angle({label}) returned {_kind(call.value)}: return one float")
            continue
        if math.isnan(got) or abs(got - want) > _WRAP_TOL:
            wrong.append(
                f"wrap_angle({label}) returned {_fmt(got)}, expected {_fmt(want)}: "
                f"{_wrap_hint(x, got, want)}"
            )
    n_cases = len(_WRAP_CASES) + 1
    nan = _call("wrap_angle(nan)", wrap_angle, math.nan)
    if nan.problem and isinstance(nan.error, ValueError):
        pass  # refused, as it must be
    elif nan.problem:
        wrong.append(
            nan.problem + ": for NaN raise ValueError (a NaN heading has no direction), "
            "e.g. if not math.isfinite(angle): raise ValueError(...)"
        )
    else:
        wrong.append(
            f"wrap_angle(nan) returned {_kind(nan.value)} instead of raising ValueError: a NaN "
            "heading (a broken odometry message) must not pass silently, or the PD commands "
            "omega = nan; test it with math.isnan or math.isfinite and raise ValueError"
        )
    if wrong:
        head = f"{len(wrong)} of {n_cases} cases wrong:"
        return _done(name, False, "\n".join([head, *(f"  - {w}" for w in wrong)]), start)
    return _done(
        name,
        True,
        f"all {n_cases} cases right: [-pi, pi) at both ends (pi -> -pi), just past +-pi, "
        "multiples of 2 pi, far angles, and NaN refused with ValueError",
        start,
    )


def _error_pd(heading_error: Callable[[float, float], float]) -> type[_KitController]:
    """Make a seed Controller class whose error is ``heading_error(set_point, measured)``."""

    class StudentErrorPD(_KitController):
        def error(self, current_value: float) -> float:
            return heading_error(self.set_point, current_value)

    return StudentErrorPD


def _turns(result: MissionResult) -> float:
    """How many full turns the robot made over the mission (unwrapped heading)."""
    theta = np.unwrap(result.trajectory.theta)
    return float(np.sum(np.abs(np.diff(theta))) / (2 * math.pi))


def fly_heading_error(
    heading_error: Callable[[float, float], float],
    *,
    kp: float = _SPIN_GAINS[0],
    kd: float = _SPIN_GAINS[1],
    profile: str = "gazebo",
) -> tuple[MissionResult | None, str | None]:
    """Fly the square with a student's heading error inside the seed's PD.

    Parameters
    ----------
    heading_error : callable
        ``heading_error(desired, measured) -> float`` (rad), the error the PD acts on.
    kp, kd : float, optional
        Heading PD gains; Kp = 4, Kd = 1 spins in place at [4, 4] with the naive error.
    profile : str, optional
        Robot profile.

    Returns
    -------
    result : MissionResult or None
        The mission, or None if the function failed during it.
    problem : str or None
        What went wrong, or None.

    Examples
    --------
    >>> from turtlesim2d.angles import wrap_angle
    >>> result, problem = fly_heading_error(lambda d, m: wrap_angle(d - m))
    >>> result.grade().vertices_reached, problem
    (4, None)
    """
    call = _call(
        "heading_error, during the mission,",
        lambda: run_mission(kp=kp, kd=kd, profile=profile, heading_pd=_error_pd(heading_error)),
        limit=3 * CALL_TIME_LIMIT,
    )
    return call.value, call.problem


_ERROR_CASES: tuple[tuple[float, float, float], ...] = (
    (0.3, 0.1, 0.2),
    (0.1, 0.3, -0.2),
    (_PI - 0.01, -_PI + 0.01, -0.02),
    (-_PI + 0.02, _PI - 0.02, 0.04),
    (0.5 * _PI, -0.5 * _PI + 0.1, _PI - 0.1),
    (-0.5 * _PI, 0.5 * _PI + 0.1, _PI - 0.1),
)


def check_heading_error(heading_error: Callable[[float, float], float]) -> CheckResult:
    """Check a student's heading error, then fly the square with it (Kp = 4, Kd = 1, gazebo).

    Parameters
    ----------
    heading_error : callable
        ``heading_error(desired, measured) -> float``: the signed shortest turn from the
        measured heading to the desired one, in [-pi, pi) (rad).

    Returns
    -------
    CheckResult
        Passed when the cases are right and the mission reaches all four vertices on time
        without spinning (under two full turns in all); ``details`` has the mission's
        ``vertices``, ``mission_time`` and ``turns``.

    Examples
    --------
    >>> check_heading_error(lambda desired, measured: desired - measured).passed
    False
    """
    start = time.perf_counter()
    name = "heading_error"
    if (p := _placeholder(name, heading_error)) or not callable(heading_error):
        msg = p or (
            f"heading_error is {_kind(heading_error)}, not a function: "
            "define def heading_error(desired, measured):"
        )
        return _done(name, False, msg, start)
    wrong = []
    for desired, measured, want in _ERROR_CASES:
        what = f"heading_error({desired:.3f}, {measured:.3f})"
        call = _call(what, heading_error, desired, measured)
        if call.problem:
            wrong.append(call.problem)
            continue
        got = _as_real(call.value)
        if got is None and call.value is None:
            return _done(
                name,
                False,
                f"not written yet: {what} returned None (replace the ... with your code, "
                "ending in return)",
                start,
            )
        if got is None:
            wrong.append(f"{what} returned {_kind(call.value)}: return one float")
            continue
        if abs(got - want) <= 1e-9:
            continue
        hint = "expected the shortest signed turn from measured to desired"
        if abs(got + want) <= 1e-9:
            hint = "the sign is reversed: the error is desired - measured"
        elif abs(got - (desired - measured)) <= 1e-9:
            hint = "that is the plain difference: wrap it with your wrap_angle"
        elif abs(got - _kit_wrap(measured - desired)) <= 1e-9:
            hint = "wrapped, but the sign is reversed: wrap_angle(desired - measured)"
        wrong.append(f"{what} returned {got:+.4f}, expected {want:+.4f}: {hint}")
    if wrong:
        head = f"{len(wrong)} of {len(_ERROR_CASES)} cases wrong (the mission is flown once "
        head += "they are right):"
        return _done(name, False, "\n".join([head, *(f"  - {w}" for w in wrong)]), start)

    result, problem = fly_heading_error(heading_error)
    if result is None:
        return _done(name, False, f"{problem}", start)
    g = result.grade()
    turns = _turns(result)
    details = {
        "vertices": g.vertices_reached,
        "mission_time": result.mission_time,
        "turns": turns,
    }
    kp, kd = _SPIN_GAINS
    if g.vertices_reached < len(SQUARE) or g.timed_out or turns > 2.0:
        where = next((v.target for v in g.vertices if not v.reached), None)
        spot = f"; it never reached {list(where)}" if where else ""
        return _done(
            name,
            False,
            f"with your heading error (Kp = {kp:g}, Kd = {kd:g}, gazebo) the robot got "
            f"{_short(g)} and turned {turns:,.0f} full turns{spot}: the leg-3 spin is still "
            "there. Look at what your error does when desired is near +pi and measured near "
            "-pi: it must be small, not nearly 2 pi.",
            start,
            **details,
        )
    return _done(
        name,
        True,
        f"the cases are right, and with your heading error (Kp = {kp:g}, Kd = {kd:g}, gazebo) "
        f"the robot flies the square: {_short(g)} in {result.mission_time:.1f} s, "
        f"{turns * 360:.0f} degrees of turning in all (the naive error spins about 384 times "
        "at [4, 4] and times out)",
        start,
        **details,
    )


def plot_heading_error(heading_error: Callable[[float, float], float], ax: Any = None) -> Any:
    """Plot the square flown with the naive error beside the student's (Kp = 4, Kd = 1).

    Works before the exercise is done: an unfinished or failing function is named in the
    title instead of plotted.

    Parameters
    ----------
    heading_error : callable
        The student's ``heading_error(desired, measured)``.
    ax : sequence of two matplotlib.axes.Axes, optional
        Where to draw; a new 1 x 2 figure by default.

    Returns
    -------
    sequence of matplotlib.axes.Axes
        The two axes: the naive error's trajectory, then the student's.
    """
    import matplotlib.pyplot as plt

    from turtlesim2d.trajectory import plot_trajectory

    if ax is None:
        _, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    kp, kd = _SPIN_GAINS
    naive = run_mission(kp=kp, kd=kd, wrap_heading=False, engine="python")
    plot_trajectory(naive.trajectory, ax=ax[0])
    ax[0].set_title(f"naive error: {_short(naive.grade())}", fontsize="medium")
    result, problem = (None, "heading_error is not a function yet")
    if callable(heading_error):
        check = check_heading_error(heading_error)
        if "vertices" in check.details:  # the check flew it: the cases are right
            result, problem = fly_heading_error(heading_error)
        else:
            problem = "heading_error is not right yet: see its check"
    if result is None:
        ax[1].set_title(problem or "", fontsize="medium")
        ax[1].set_axis_off()
    else:
        plot_trajectory(result.trajectory, ax=ax[1])
        ax[1].set_title(f"your heading_error: {_short(result.grade())}", fontsize="medium")
    return ax


# ---------------------------------------------------------------------------------------------
# Notebook 02: the seed's Controller, poles by hand, a pair inside Jury that fails
# ---------------------------------------------------------------------------------------------


def _reference_outputs(steps: Sequence[tuple[str, Any]]) -> list[Any]:
    ref = _KitController(P=2.0, D=0.5, set_point=1.0)
    out = []
    for op, arg in steps:
        if op == "update":
            out.append(ref.update(arg))
        elif op == "setPoint":
            ref.setPoint(arg)
            out.append(None)
        else:
            ref.setPD(*arg)
            out.append(None)
    return out


def _sequence(seed: int = 14) -> list[tuple[str, Any]]:
    rng = np.random.default_rng(seed)
    steps: list[tuple[str, Any]] = []
    for k in range(24):
        if k in (8, 17):
            steps.append(("setPoint", float(np.round(rng.uniform(-3, 3), 3))))
        elif k == 12:
            steps.append(("setPD", (float(rng.uniform(0.5, 5)), float(rng.uniform(-1, 2)))))
        else:
            steps.append(("update", float(np.round(rng.uniform(-3, 3), 3))))
    return steps


def _first_update_hint(got: float) -> str:
    """Diagnose update(0.0) of Controller(P=2, D=0.5, set_point=1) (expected 2.5)."""
    known = {
        -2.5: "the error has the wrong sign: e = set_point - current_value",
        2.0: "that is Kp e alone: the D term is missing, or it is always zero because "
        "previous_error is overwritten before D_term is computed (compute D_term first)",
        0.5: "that is the D term alone: add the P term Kp e",
        7.0: "the difference was divided by the sample time 0.1 s: the seed merges it into Kd "
        "(4.5 viii), so u = Kp e + Kd (e - e_prev) with no division",
        1.5: "the D term has the wrong sign: Kd (e - e_prev), not Kd (e_prev - e)",
    }
    for value, hint in known.items():
        if abs(got - value) < 1e-9:
            return hint
    return "expected Kp e + Kd (e - e_prev) = 2 x 1 + 0.5 x (1 - 0) = 2.5"


def _student_wrapped_pd(cls: type) -> Callable[[float, float], Any]:
    """Make ``heading_pd(kp, kd)`` from a student's Controller: its error is wrapped.

    The student's ``update`` computes ``set_point - current_value``; feeding it
    ``set_point - wrap(set_point - theta)`` makes that error the wrapped one, as the kit's
    ``HeadingController`` has it, without touching the student's code.
    """

    class Wrapped:
        def __init__(self, kp: float, kd: float) -> None:
            self.pd = cls(P=kp, D=kd)

        @property
        def set_point(self) -> float:
            return self.pd.set_point

        @set_point.setter
        def set_point(self, value: float) -> None:
            self.pd.set_point = value

        @property
        def previous_error(self) -> float:
            return self.pd.previous_error

        def setPoint(self, value: float) -> None:
            self.pd.setPoint(value)

        def update(self, theta: float) -> float:
            sp = self.pd.set_point
            return self.pd.update(sp - _kit_wrap(sp - theta))

    return Wrapped


def check_controller(Controller: type) -> CheckResult:
    """Check a student's seed ``Controller``: ``update`` and ``setPoint``, then fly it.

    Parameters
    ----------
    Controller : type
        The student's class with the seed's API: ``Controller(P, D, set_point)``,
        ``update(current_value)`` returning ``Kp e + Kd (e - e_prev)`` with
        ``e = set_point - current_value`` (the per-tick derivative, seed 4.5 viii),
        ``setPoint(set_point)`` storing the reference and resetting ``previous_error`` to 0,
        and ``setPD(P, D)``.

    Returns
    -------
    CheckResult
        Failed with the first wrong step and the likely mistake; passed once a 24-step
        sequence (with set point and gain changes) matches the seed's law to 1e-9 and the
        square, flown with the class as the heading PD (error wrapped around it), is 4/4 on
        time on the gazebo robot.

    Examples
    --------
    >>> from turtlesim2d.controller import Controller
    >>> check_controller(Controller).passed
    True
    """
    start = time.perf_counter()
    name = "controller"
    if (p := _placeholder("Controller", Controller)) or not isinstance(Controller, type):
        msg = p or f"Controller is {_kind(Controller)}, not a class: define class Controller:"
        return _done(name, False, msg, start)
    made = _call("Controller(P=2.0, D=0.5, set_point=1.0)", Controller, 2.0, 0.5, 1.0)
    if made.problem:
        return _done(name, False, made.problem, start)
    pd = made.value
    for attr in ("update", "setPoint", "setPD"):
        if not callable(getattr(pd, attr, None)):
            return _done(
                name, False, f"Controller has no method {attr}: keep the seed's API", start
            )

    # The first two ticks, diagnosed one by one.
    first = _call("update(0.0)", pd.update, 0.0)
    if first.problem:
        return _done(name, False, first.problem, start)
    u1 = _as_real(first.value)
    if u1 is None:
        hint = " (finish it with return P_term + D_term)" if first.value is None else ""
        return _done(
            name,
            False,
            f"Controller(P=2, D=0.5, set_point=1).update(0.0) returned {_kind(first.value)}"
            f"{hint}: it must return the command, one float",
            start,
        )
    if abs(u1 - 2.5) > 1e-9:
        return _done(
            name,
            False,
            f"Controller(P=2, D=0.5, set_point=1).update(0.0) returned {u1:g}, expected 2.5: "
            f"{_first_update_hint(u1)}",
            start,
        )
    prev = _as_real(getattr(pd, "previous_error", None))
    if prev is None or abs(prev - 1.0) > 1e-9:
        return _done(
            name,
            False,
            f"after update(0.0) previous_error is {_kind(getattr(pd, 'previous_error', None))}, "
            "expected 1.0 (the error of this tick): update must remember it for the next "
            "tick's derivative (self.previous_error = error, after computing D_term)",
            start,
        )
    second = _call("the second update(0.5)", pd.update, 0.5)
    if second.problem:
        return _done(name, False, second.problem, start)
    u2 = _as_real(second.value)
    if u2 is None or abs(u2 - 0.75) > 1e-9:
        hint = "expected Kp e + Kd (e - e_prev) = 2 x 0.5 + 0.5 x (0.5 - 1) = 0.75"
        if u2 is not None and abs(u2 - 1.25) < 1e-9:
            hint = "the D term uses e, not e - e_prev: Kd (error - self.previous_error)"
        elif u2 is not None and abs(u2 + 0.75) < 1e-9:
            hint = "Kp and Kd are swapped: P_term uses self.Kp, D_term uses self.Kd"
        return _done(
            name,
            False,
            f"the second tick, update(0.5), returned "
            f"{_kind(second.value) if u2 is None else f'{u2:g}'}: {hint}",
            start,
        )
    # setPoint: the new reference, and the old error forgotten.
    sp = _call("setPoint(3.0)", pd.setPoint, 3.0)
    if sp.problem:
        return _done(name, False, sp.problem, start)
    if _as_real(getattr(pd, "set_point", None)) != 3.0:
        return _done(
            name,
            False,
            f"after setPoint(3.0) set_point is {_kind(getattr(pd, 'set_point', None))}: "
            "setPoint must store the new reference (self.set_point = set_point)",
            start,
        )
    prev = _as_real(getattr(pd, "previous_error", None))
    if prev != 0.0:
        return _done(
            name,
            False,
            f"after setPoint(3.0) previous_error is {_kind(getattr(pd, 'previous_error', None))}"
            ", expected 0: setPoint must forget the previous error, as the seed's does "
            "(self.previous_error = 0); the old error belongs to the old set point, and the "
            "first derivative after a new waypoint would mix the two",
            start,
        )
    # A longer sequence, against the kit's reference.
    made = _call("Controller(P=2.0, D=0.5, set_point=1.0)", Controller, 2.0, 0.5, 1.0)
    pd = made.value
    steps = _sequence()
    expected = _reference_outputs(steps)
    for k, ((op, arg), want) in enumerate(zip(steps, expected, strict=True), 1):
        label = f"{op}({', '.join(f'{a:.3f}' for a in arg) if isinstance(arg, tuple) else arg})"
        args = arg if isinstance(arg, tuple) else (arg,)
        call = _call(f"step {k}, {label},", getattr(pd, op), *args)
        if call.problem:
            return _done(name, False, call.problem, start)
        if op != "update":
            continue
        got = _as_real(call.value)
        if got is None or abs(got - want) > 1e-9 * max(1.0, abs(want)):
            shown = _kind(call.value) if got is None else f"{got:.6g}"
            return _done(
                name,
                False,
                f"on a 24-step sequence (set point and gain changes included), step {k}, "
                f"{label}, returned {shown}, expected {want:.6g}: the first two ticks were "
                "right, so look at what setPD or setPoint leave behind, and at any state "
                "kept besides previous_error",
                start,
            )
    # Fly it: the class as the heading PD of the square (its error wrapped around it).
    flown = _call(
        "the mission with your Controller",
        lambda: run_mission(heading_pd=_student_wrapped_pd(Controller)),
        limit=3 * CALL_TIME_LIMIT,
    )
    if flown.problem:
        return _done(name, False, flown.problem, start)
    result: MissionResult = flown.value
    g = result.grade()
    kit = run_mission(engine="python")
    details = {"vertices": g.vertices_reached, "mission_time": result.mission_time}
    if g.vertices_reached < len(SQUARE) or g.timed_out:
        return _done(
            name,
            False,
            f"the sequence matched, but the square flown with your Controller got {_short(g)} "
            f"(the kit's: {_short(kit.grade())}); look at state your class keeps",
            start,
            **details,
        )
    same = abs(result.mission_time - kit.mission_time) < 0.05
    return _done(
        name,
        True,
        "update and setPoint follow the seed's law on a 24-step sequence, and the square "
        f"flown with your Controller as the heading PD (Kp = {DEFAULT_GAINS.kp:g}, Kd = "
        f"{DEFAULT_GAINS.kd:g}, gazebo) gets {_short(g)} in {result.mission_time:.1f} s"
        + (" (the kit's own: the same)" if same else f" (the kit's: {kit.mission_time:.1f} s)"),
        start,
        **details,
    )


def _pole_text(p: complex) -> str:
    if abs(p.imag) < 1e-12:
        return f"{p.real:+.4f}"
    return f"{p.real:+.4f}{p.imag:+.4f}j"


def _as_poles(value: Any) -> list[complex] | None:
    try:
        items = list(np.ravel(np.asarray(value, dtype=complex)))
    except (TypeError, ValueError):
        return None
    return [complex(x) for x in items]


def _match(a: Sequence[complex], b: Sequence[complex]) -> float:
    """Return the worst distance between two sets of poles, paired at best."""
    if len(a) != len(b):
        return math.inf
    if len(a) == 1:
        return abs(a[0] - b[0])
    return min(
        max(abs(a[0] - b[0]), abs(a[1] - b[1])), max(abs(a[0] - b[1]), abs(a[1] - b[0]))
    )


def check_poles(
    poles: Any,
    kp: float = HAND_GAINS[0],
    kd: float = HAND_GAINS[1],
    T: float = 0.1,
) -> CheckResult:
    """Check closed-loop poles worked out by hand against python-control.

    Parameters
    ----------
    poles : sequence of complex
        ``MY_POLES`` of the notebook: the two poles of the closed 10 Hz heading loop for
        the gains, in any order; real or complex numbers, within 0.01 of python-control's.
    kp, kd : float, optional
        The gain pair (notebook 02: Kp = 6, Kd = 1).
    T : float, optional
        Sample time (s).

    Returns
    -------
    CheckResult
        Compared with ``control.feedback(C P, 1).poles()``; a wrong answer is matched
        against common slips (the open-loop poles, T left out, a sign) and named.

    Examples
    --------
    >>> check_poles([1.0, 0.0]).passed
    False
    >>> check_poles([-0.2, 0.5]).passed
    True
    """
    from turtlesim2d import analysis as an

    start = time.perf_counter()
    name = "poles"
    if p := _placeholder("MY_POLES", poles):
        return _done(name, False, p, start)
    mine = _as_poles(poles)
    if mine is None or not all(cmath.isfinite(z) for z in mine):
        return _done(
            name,
            False,
            f"MY_POLES is {_kind(poles)}: give a list of two numbers, e.g. [0.3, -0.1] "
            "(complex ones as 0.2+0.6j)",
            start,
        )
    truth = [complex(z) for z in an.closed_loop(kp, kd, T).poles()]
    shown = ", ".join(_pole_text(z) for z in sorted(truth, key=lambda z: (z.real, z.imag)))
    gains = f"Kp = {kp:g}, Kd = {kd:g}"
    if len(mine) != 2:
        return _done(
            name,
            False,
            f"MY_POLES has {len(mine)} value(s): the closed loop of a first-order plant and "
            "the seed's PD is second order, so it has two poles (the roots of "
            "z^2 + (T (Kp + Kd) - 1) z - T Kd)",
            start,
        )
    worst = _match(mine, truth)
    if worst <= 0.01:
        return _done(
            name,
            True,
            f"right: python-control gives {shown} for {gains} (your worst pole is off by "
            f"{worst:.1e}); both inside the unit circle, so this loop is stable",
            start,
            poles=[z.real for z in truth],
        )
    slips = {
        "the open-loop poles of L(z) = C(z) P(z) (z = 1, the plant's integrator, and z = 0, "
        "the PD's one-tick memory): close the loop, 1 + C(z) P(z) = 0": [1.0, 0.0],
        "the roots with the sample time left out: P(z) = T / (z - 1), so T = 0.1 multiplies "
        "the gains": list(np.roots([1.0, kp + kd - 1.0, -kd])),
        "the roots of z^2 + (T (Kp + Kd) - 1) z + T Kd: the constant term is -T Kd (from "
        "the -Kd z^-1 of the derivative)": list(np.roots([1.0, T * (kp + kd) - 1.0, T * kd])),
        "the roots of z^2 - (T (Kp + Kd) - 1) z - T Kd: the z coefficient is T (Kp + Kd) - 1": list(
            np.roots([1.0, 1.0 - T * (kp + kd), -T * kd])
        ),
    }
    for slip, poles in slips.items():
        if _match(mine, [complex(z) for z in poles]) <= 0.01:
            return _done(name, False, f"these are {slip}", start)
    return _done(
        name,
        False,
        f"MY_POLES = {', '.join(_pole_text(z) for z in mine)} is off by {worst:.3f} for {gains}"
        ": write the characteristic polynomial 1 + C(z) P(z) = 0 with C(z) = Kp + Kd (1 - "
        "z^-1) and P(z) = T / (z - 1), multiply out by z (z - 1), and solve the quadratic",
        start,
    )


def _jury_violations(kp: float, kd: float, T: float) -> list[str]:
    out = []
    if not kp > 0:
        out.append(f"Kp = {kp:g} is not above 0")
    if not kp + 2 * kd < 2 / T:
        out.append(f"Kp + 2 Kd = {kp + 2 * kd:g} is not below 2/T = {2 / T:g}")
    if not abs(kd) < 1 / T:
        out.append(f"|Kd| = {abs(kd):g} is not below 1/T = {1 / T:g}")
    return out


def check_jury_failure(kp: Any, kd: Any) -> CheckResult:
    """Check a gain pair inside the Jury triangle that still fails the square on ``gazebo``.

    Parameters
    ----------
    kp, kd : float
        ``KP_FAIL``, ``KD_FAIL`` of the notebook: the pair (per tick, as the seed's PD has
        them). It must be strictly inside the triangle ``Kp > 0``, ``Kp + 2 Kd < 20``,
        ``|Kd| < 10`` (the ideal 10 Hz loop is stable), and the square flown with it
        (``run_mission``, the kit's distance gain and speed, the gazebo profile) must fail:
        a vertex missed or the 240 s exceeded. Any such pair passes.

    Returns
    -------
    CheckResult
        With the poles, the verdict of the flight and, in ``details``, its numbers.

    Examples
    --------
    >>> check_jury_failure(2.0, 0.5).passed      # inside, but the square is flown fine
    False
    >>> check_jury_failure(10.0, 2.0).passed
    True
    """
    from turtlesim2d import analysis as an

    start = time.perf_counter()
    name = "jury_failure"
    for label, value in (("KP_FAIL", kp), ("KD_FAIL", kd)):
        if p := _placeholder(label, value):
            return _done(name, False, p, start)
        x = _as_real(value)
        if x is None or not math.isfinite(x):
            return _done(name, False, f"{label} is {_kind(value)}: give a finite number", start)
    kp, kd = float(kp), float(kd)
    T = an.SAMPLE_TIME
    poles = an.closed_loop_poles(kp, kd, T)
    rho = float(np.max(np.abs(poles)))
    where = f"Kp = {kp:g}, Kd = {kd:g}"
    bad = _jury_violations(kp, kd, T)
    if bad:
        return _done(
            name,
            False,
            f"{where} is not inside the Jury triangle: {'; '.join(bad)} (largest |pole| "
            f"{rho:.3f}). Failing outside it is no surprise: find a pair the linear theory "
            "calls stable",
            start,
        )
    result = run_mission(kp=kp, kd=kd, profile="gazebo", engine="python")
    g = result.grade()
    details = {
        "kp": kp,
        "kd": kd,
        "spectral_radius": rho,
        "vertices": g.vertices_reached,
        "score": g.score,
        "timed_out": g.timed_out,
        "mission_time": result.mission_time,
    }
    if g.score >= g.max_score:
        return _done(
            name,
            False,
            f"{where} is inside the triangle (largest |pole| {rho:.3f}), but the gazebo robot "
            f"flies the square with it: {_short(g)} in {result.mission_time:.1f} s. Look for "
            "a pair the wheels cannot follow: the sweep of notebook 06 shows where inside the "
            "triangle the gazebo robot fails",
            start,
            **details,
        )
    return _done(
        name,
        True,
        f"{where} is inside the Jury triangle (Kp + 2 Kd = {kp + 2 * kd:g}, below 20; poles "
        f"{', '.join(_pole_text(complex(z)) for z in poles)}, largest |pole| {rho:.3f}), and "
        f"the gazebo robot fails the square with it: {_short(g)}. Now explain why in the "
        "cell below",
        start,
        **details,
    )


# ---------------------------------------------------------------------------------------------
# Notebook 03: gains that pass under every variant, in time
# ---------------------------------------------------------------------------------------------


def check_robust_gains(
    kp: Any,
    kd: Any,
    kv: Any,
    max_speed: Any,
    time_limit: float = ROBUST_TIME_LIMIT,
) -> CheckResult:
    """Check gains and a speed that pass the square under every variant of the ensemble.

    Parameters
    ----------
    kp, kd : float
        ``ROBUST_KP``, ``ROBUST_KD`` of the notebook: the heading PD gains (per tick).
    kv : float
        ``ROBUST_KV``: the distance P gain (m/s per m).
    max_speed : float
        ``ROBUST_SPEED``: the cap on the forward speed command (m/s).
    time_limit : float, optional
        Every variant must finish (4/4, stopped at the origin) within this time (s);
        :data:`ROBUST_TIME_LIMIT` by default.

    Returns
    -------
    CheckResult
        Flown with :func:`turtlesim2d.robust.robust_mission` (12 variants: wheel rule,
        latency, traction, odometry noise); failed with each failing variant and why.
        ``details["robustness"]`` is the :class:`~turtlesim2d.robust.Robustness`.

    Examples
    --------
    >>> check_robust_gains(2.0, 0.5, 1.0, 0.5).passed    # the defaults: robust, but 46 s
    False
    """
    from turtlesim2d.robust import robust_mission

    start = time.perf_counter()
    name = "robust_gains"
    values = {}
    for label, value in (
        ("ROBUST_KP", kp),
        ("ROBUST_KD", kd),
        ("ROBUST_KV", kv),
        ("ROBUST_SPEED", max_speed),
    ):
        if p := _placeholder(label, value):
            return _done(name, False, p, start)
        x = _as_real(value)
        if x is None or not math.isfinite(x):
            return _done(name, False, f"{label} is {_kind(value)}: give a finite number", start)
        values[label] = x
    kp, kd, kv, speed = values.values()
    if speed <= 0 or kv <= 0:
        return _done(
            name,
            False,
            f"ROBUST_KV = {kv:g} and ROBUST_SPEED = {speed:g} must both be above 0: with "
            "either at 0 the robot never drives",
            start,
        )
    try:
        r = robust_mission(kp=kp, kd=kd, kv=kv, max_speed=speed, keep_trajectories=False)
    except InputError as exc:
        return _done(name, False, f"these gains cannot be flown: {exc}", start)
    gains = f"Kp = {kp:g}, Kd = {kd:g}, Kv = {kv:g}, {speed:g} m/s"
    problems = []
    for run in r.results:
        g = run.grade
        t = g.mission_time if g.mission_time is not None else math.inf
        if g.vertices_reached < len(g.vertices) or g.timed_out:
            missed = [v for v in g.vertices if not v.reached]
            what = f"{g.vertices_reached}/{len(g.vertices)}"
            if missed:  # the worst miss, with its own vertex
                worst = max(missed, key=lambda v: v.min_distance)
                what += f", {list(worst.target)} missed by {worst.min_distance:.2f} m"
            problems.append((run.variant.describe(), what))
        elif t > time_limit:
            problems.append((run.variant.describe(), f"4/4 but {t:.1f} s"))
    times = [
        x.grade.mission_time for x in r.results if x.grade.mission_time is not None
    ]
    slowest = max(times) if times else math.inf
    details = {
        "robustness": r,
        "passed_variants": r.n_variants - len(problems),  # one problem a variant at most
        "n_variants": r.n_variants,
        "slowest": slowest,
        "margin": r.margin,
    }
    nominal = r.nominal.grade
    if problems:
        lines = [f"  - when {who}: {what}" for who, what in problems[:6]]
        if len(problems) > 6:
            lines.append(f"  - and {len(problems) - 6} more")
        all_late = all(what.startswith("4/4 but") for _, what in problems)
        nominal_time = nominal.mission_time or math.inf
        if all_late and len(problems) == r.n_variants:
            advice = (
                f"every variant reaches 4/4, but none within {time_limit:g} s: drive faster "
                "(ROBUST_SPEED, ROBUST_KV), then check that the faster square is still robust"
            )
        elif all_late:
            advice = (
                f"every variant reaches 4/4, and the nominal one in {nominal_time:.1f} s, but "
                "the variants above lose time (plot_robustness shows where: usually turning "
                "back and forth at a corner): gentler heading gains or a little less speed"
            )
        elif nominal.vertices_reached == len(nominal.vertices) and not nominal.timed_out:
            advice = (
                "the nominal gazebo flies it, the others do not: these gains live on the "
                "nominal model's details. Gentler heading gains, or less speed, give the "
                "wheels (ramp, slip, a tick of latency) time to follow"
            )
        else:
            advice = "even the nominal gazebo fails: start from gains that fly the square"
        head = (
            f"{gains}: fails under {len(problems)} of {r.n_variants} variants "
            f"(each must be 4/4 within {time_limit:g} s; slowest {slowest:.1f} s):"
        )
        return _done(name, False, "\n".join([head, *lines, advice]), start, **details)
    return _done(
        name,
        True,
        f"{gains}: 4/4 under all {r.n_variants} variants, the slowest in {slowest:.1f} s "
        f"(limit {time_limit:g} s); every vertex within {TOLERANCE - r.margin:.3f} m "
        f"(margin {r.margin:.3f} m to the 0.1 m tolerance)",
        start,
        **details,
    )


# ---------------------------------------------------------------------------------------------
# The registry: what each exercise takes from the notebook
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Exercise:
    """One exercise: its notebook, the check, and the globals the check takes.

    Parameters
    ----------
    name : str
        The otter-grader question name (``grader.check(name)``).
    notebook : str
        The notebook's file name in ``notebooks/``.
    title : str
        What the student does, in a few words.
    check : callable
        The check function; called with the notebook's globals named in ``inputs``.
    inputs : tuple of str
        Names of the notebook's globals the check takes, in order.
    """

    name: str
    notebook: str
    title: str
    check: Callable[..., CheckResult]
    inputs: tuple[str, ...]


EXERCISES: dict[str, Exercise] = {
    e.name: e
    for e in (
        Exercise(
            "wrap_angle",
            "01_angle_wrapping.ipynb",
            "write wrap_angle into [-pi, pi)",
            check_wrap_angle,
            ("wrap_angle",),
        ),
        Exercise(
            "heading_error",
            "01_angle_wrapping.ipynb",
            "wrap the heading error; the leg-3 spin disappears",
            check_heading_error,
            ("heading_error",),
        ),
        Exercise(
            "controller",
            "02_gain_analysis.ipynb",
            "write the seed's Controller.update and setPoint",
            check_controller,
            ("Controller",),
        ),
        Exercise(
            "poles",
            "02_gain_analysis.ipynb",
            "closed-loop poles of Kp = 6, Kd = 1 by hand",
            check_poles,
            ("MY_POLES",),
        ),
        Exercise(
            "jury_failure",
            "02_gain_analysis.ipynb",
            "a pair inside the Jury triangle that fails on gazebo",
            check_jury_failure,
            ("KP_FAIL", "KD_FAIL"),
        ),
        Exercise(
            "robust_gains",
            "03_square_mission.ipynb",
            f"gains that pass every variant within {ROBUST_TIME_LIMIT:g} s",
            check_robust_gains,
            ("ROBUST_KP", "ROBUST_KD", "ROBUST_KV", "ROBUST_SPEED"),
        ),
    )
}


def check(name: str, namespace: Mapping[str, Any]) -> CheckResult:
    """Run exercise ``name``'s check on the objects a notebook defined.

    This is what the notebooks' test cells call (otter-grader hands them the notebook's
    globals), and what an autograder calls with a submitted notebook's namespace.

    Parameters
    ----------
    name : str
        A key of :data:`EXERCISES`.
    namespace : mapping
        The notebook's globals (``globals()``, or the environment otter-grader passes).

    Returns
    -------
    CheckResult
        The check's result; failed with a message when a global it needs is missing.

    Raises
    ------
    InputError
        For an unknown exercise name.

    Examples
    --------
    >>> check("wrap_angle", {}).message
    'the notebook defines no wrap_angle yet: run the cell of exercise wrap_angle first'
    """
    try:
        exercise = EXERCISES[name]
    except KeyError:
        raise InputError(
            f"no exercise named {name!r}: choose one of {', '.join(EXERCISES)}"
        ) from None
    missing = [n for n in exercise.inputs if n not in namespace]
    if missing:
        return CheckResult(
            name,
            False,
            f"the notebook defines no {' or '.join(missing)} yet: run the cell of exercise "
            f"{name} first",
        )
    return exercise.check(*(namespace[n] for n in exercise.inputs))

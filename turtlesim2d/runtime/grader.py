"""Grade a student's ``closed_loop.py``: run it, then judge the ground truth by the rubric.

:func:`grade_script` runs the unmodified script (in-process by default, or ``ros=True``
against real ROS 1), records the robot's full-rate ground truth itself and returns a
:class:`ScriptResult`: the rubric's :class:`~turtlesim2d.grading.Grade` plus what the
script did (exited by itself, exit status, crashed and why, timed out, robot stopped or
still moving, its own ``trajectory.csv``). :func:`grade_folder` does it for every script
in a folder and :func:`folder_table` prints the summary.
"""

from __future__ import annotations

import errno
import json
import math
import os
import shutil
import signal
import tempfile
import textwrap
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from turtlesim2d.assignment import POINTS_PER_VERTEX, TIME_LIMIT
from turtlesim2d.errors import InputError
from turtlesim2d.grading import Grade, grade
from turtlesim2d.model import PROFILES, get_profile
from turtlesim2d.runtime.channel import CMD_VEL_TOPICS, ODOM_TOPICS, RESET_TOPICS
from turtlesim2d.runtime.common import COAST_S, diagnose, parse_exception_line, traceback_tail
from turtlesim2d.runtime.runs import RawRun, run_inprocess
from turtlesim2d.runtime.sandbox import WALL_LIMIT
from turtlesim2d.trajectory import Trajectory, load_csv, save_csv

__all__ = [
    "STATUSES",
    "ScriptResult",
    "find_scripts",
    "folder_table",
    "grade_folder",
    "grade_script",
]

#: What can become of a script, as :attr:`ScriptResult.status` names it.
STATUSES = {
    "finished": "finished by itself",
    "crashed": "crashed",
    "syntax_error": "does not compile",
    "import_error": "failed to import a module",
    "timed_out": "shut down at the time limit",
    "killed": "killed",
    "memory_limit": "stopped at its memory limit",
    "cpu_limit": "stopped at its CPU-time limit",
    "disk_limit": "stopped at its disk limit",
    "output_limit": "stopped at its output limit",
    "process_limit": "stopped at its process limit",
    "no_report": "ended without a report",
}

#: Body speed below which the robot counts as stopped at the end of the coast (m/s, rad/s).
STOPPED_SPEED = 1e-3



@dataclass
class ScriptResult:
    """The verdict on one script, and what the script did.

    Attributes
    ----------
    script : pathlib.Path
        The script graded.
    mode : str
        ``"in-process"`` or ``"ros"``.
    profile : str
        The simulator profile (``"gazebo"`` or ``"burger"``).
    grade : Grade
        The rubric's verdict on the ground truth up to the script's end.
    truth : Trajectory
        Ground truth at every plugin update (30 Hz) from the start to the script's end.
    coast : Trajectory or None
        Ground truth during the :data:`~turtlesim2d.runtime.common.COAST_S` seconds after the
        script ended (the robot holds the last command in Gazebo).
    script_trajectory : Trajectory or None
        The script's own ``trajectory.csv``, read back; None if it wrote none or it is empty.
    script_csv : str or None
        That file's text, kept verbatim.
    status : str
        One of :data:`STATUSES`.
    exit_code : int or None
        The script's exit status (None when it was killed).
    exited : bool
        True if the script ended by itself with status 0 before the time limit.
    timed_out : bool
        True if it was still running at the time limit.
    stopped : bool
        True if the robot was at rest at the end of the coast.
    last_command : tuple of float
        The last ``cmd_vel`` the simulator received (v m/s, omega rad/s).
    final_speed : tuple of float
        Body twist at the end of the coast (m/s, rad/s).
    coast_distance : float
        Distance the robot travelled during the coast (m).
    mission_time : float
        Simulated time from the script's start to its end (s).
    problem : str or None
        What went wrong, in one sentence, with what to do (None if nothing did).
    traceback : str or None
        The last lines of the script's traceback, when it crashed.
    notes : list of str
        Other facts worth knowing (topics nobody listens to, callback errors, ...).
    stdout : str
        The script's standard output (its first and last part).
    stderr : str
        Its standard error (likewise).
    wall_time : float
        Wall time of the run (s).
    details : dict
        The raw report of the run.
    output : str
        Its stdout and stderr as they came, interleaved (``rospy.log*`` lines among them;
        the first and the last part, :attr:`turtlesim2d.runtime.sandbox.Limits.output`).
    output_bytes : int
        How much it printed in all (bytes).
    sandbox : dict
        What confined it: :func:`turtlesim2d.runtime.sandbox.describe`.
    command_log : numpy.ndarray
        Every ``cmd_vel`` the robot took, as the grader recorded it: rows (t s, v m/s,
        omega rad/s).
    """

    script: Path
    mode: str
    profile: str
    grade: Grade
    truth: Trajectory
    coast: Trajectory | None
    script_trajectory: Trajectory | None
    script_csv: str | None
    status: str
    exit_code: int | None
    exited: bool
    timed_out: bool
    stopped: bool
    last_command: tuple[float, float]
    final_speed: tuple[float, float]
    coast_distance: float
    mission_time: float
    problem: str | None
    traceback: str | None
    notes: list[str] = field(default_factory=list)
    stdout: str = ""
    stderr: str = ""
    wall_time: float = 0.0
    details: dict[str, Any] = field(default_factory=dict)
    output: str = ""
    output_bytes: int = 0
    sandbox: dict[str, Any] = field(default_factory=dict)
    command_log: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def readings(self) -> dict[str, Any]:
        """The rubric's readings: vertices and points under each reading of "in order".

        ``nominal``: a missed vertex costs only its own points (the kit's reading);
        ``strict_in_order``: vertices count only up to the first one missed; ``own_log``:
        graded on the script's own ``trajectory.csv`` (None if it wrote none).
        """
        g = self.grade
        strict = 0
        for v in g.vertices:
            if not v.reached:
                break
            strict += 1
        per, on_time = POINTS_PER_VERTEX, g.points["on_time"]
        own = None
        if self.script_trajectory is not None and len(self.script_trajectory):
            own = grade(self.script_trajectory, mission_time=self.mission_time,
                        timed_out=self.timed_out, exited=self.exited).vertices_reached
        return {
            "nominal": {"vertices": g.vertices_reached, "score": g.score},
            "strict_in_order": {"vertices": strict, "score": strict * per + on_time},
            "own_log": None if own is None else {"vertices": own, "score": own * per + on_time},
        }

    def readings_line(self) -> str | None:
        """Return e.g. ``"3/4; 1/4 under the strict in-order reading"``, or None if all agree."""
        r = self.readings
        n = len(self.grade.vertices)
        parts = [f"{r['nominal']['vertices']}/{n}"]
        if r["strict_in_order"]["vertices"] != r["nominal"]["vertices"]:
            parts.append(f"{r['strict_in_order']['vertices']}/{n} under the strict in-order "
                         "reading (no vertex counts after the first one missed)")
        if r["own_log"] is not None and r["own_log"]["vertices"] != r["nominal"]["vertices"]:
            parts.append(f"{r['own_log']['vertices']}/{n} if graded on its own trajectory.csv")
        return "; ".join(parts) if len(parts) > 1 else None

    def output_tail(self, lines: int = 20, chars: int = 4000) -> str:
        """Return the last lines of the script's output (stdout and stderr, as they came).

        Parameters
        ----------
        lines : int
            How many lines.
        chars : int
            At most this many characters from the end are looked at.

        Returns
        -------
        str
            The lines, joined.
        """
        text = self.output[-chars:]
        return "\n".join(text.rstrip("\n").splitlines()[-lines:])

    @property
    def verdict(self) -> str:
        """One line: the grade's verdict plus the script's fate."""
        fate = STATUSES.get(self.status, self.status)
        robot = "robot stopped" if self.stopped else "robot still MOVING"
        return f"{self.grade.verdict} ({fate}; {robot})"

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-ready dict: the grade's fields plus the script's.

        Returns
        -------
        dict
            :meth:`Grade.to_dict` (``vertices_reached``, ``vertices``, ``score``,
            ``timed_out``, ...) with ``script``, ``mode``, ``profile``, ``status``,
            ``exit_code``, ``exited``, ``stopped``, ``last_command``, ``final_speed``,
            ``coast_distance``, ``problem``, ``traceback``, ``notes``, ``wall_time`` and
            ``script_trajectory`` (samples in the script's own log, or None).
        """
        data = self.grade.to_dict()
        data.update(
            script=str(self.script),
            mode=self.mode,
            profile=self.profile,
            status=self.status,
            exit_code=self.exit_code,
            exited=self.exited,
            timed_out=self.timed_out,
            stopped=self.stopped,
            last_command=[float(c) for c in self.last_command],
            final_speed=[float(c) for c in self.final_speed],
            coast_distance=float(self.coast_distance),
            mission_time=float(self.mission_time),
            problem=self.problem,
            traceback=self.traceback,
            notes=list(self.notes),
            wall_time=float(self.wall_time),
            readings=self.readings,
            output=self.output_tail(lines=40),
            output_bytes=int(self.output_bytes),
            sandbox=self.sandbox,
            ground_truth_samples=len(self.truth),
            script_trajectory=None
            if self.script_trajectory is None
            else {"samples": len(self.script_trajectory)},
        )
        return data

    def report(self) -> str:
        """Return the readable report: the script's fate, the robot, the grade table."""
        name = self.script.name
        lines = [f"{name}: {self.mode}, {self.profile} profile"]
        fate = STATUSES.get(self.status, self.status)
        code = "" if self.exit_code is None else f", exit status {self.exit_code}"
        lines.append(
            f"  script: {fate}{code} after {self.mission_time:.1f} s of simulated time "
            f"(wall time {self.wall_time:.1f} s)"
        )
        if self.problem:
            lines.append(_wrap(f"  problem: {self.problem}"))
        if self.traceback:
            lines.append("  traceback (last lines):")
            lines.extend("    " + ln for ln in self.traceback.splitlines())
        v, w = self.last_command
        if self.stopped:
            robot = f"  robot: stopped (last command v={v:g} m/s, omega={w:g} rad/s)"
            if abs(v) > 0 or abs(w) > 0:
                robot += (
                    "; it stopped only because the firmware's 0.5 s cmd_vel timeout "
                    "stopped the wheels: in Gazebo it would keep moving"
                )
        else:
            fv, fw = self.final_speed
            robot = (
                f"  robot: still MOVING after the script ended: its last command was "
                f"v={v:g} m/s, omega={w:g} rad/s, which the Gazebo plugin holds forever; "
                f"{COAST_S:g} s later it had gone {self.coast_distance:.2f} m further and "
                f"moved at v={fv:.3f} m/s, omega={fw:.3f} rad/s (publish a zero Twist before "
                "exiting)"
            )
        lines.append(_wrap(robot))
        lines.append(self.grade.table())
        n_truth = len(self.truth)
        if self.script_trajectory is not None:
            own = f"{len(self.script_trajectory)} samples"
        elif self.script_csv is not None:
            own = "empty or unreadable"
        else:
            own = "not written"
        lines.append(
            _wrap(
                f"ground truth: {n_truth} samples at the plugin's 30 Hz (graded); the script's "
                f"own trajectory.csv: {own}"
            )
        )
        lines.extend(_wrap(f"note: {n}") for n in self.notes)
        readings = self.readings_line()
        if readings:
            lines.append(_wrap(f"the rubric's readings: {readings}"))
        if self.sandbox:
            lines.append(_wrap(f"sandbox: {sandbox_summary(self.sandbox)}"))
        tail = self.output_tail()
        if tail.strip():
            size = f"{self.output_bytes} bytes" if self.output_bytes else "its output"
            lines.append(f"its output (last lines of {size}):")
            lines.extend("  | " + ln for ln in tail.splitlines())
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()

    def save(self, outdir: str | Path) -> list[Path]:
        """Write the ground truth, the script's own log, the JSON and a plot into ``outdir``.

        Parameters
        ----------
        outdir : str or pathlib.Path
            Folder (created if missing). Files are named after the script:
            ``NAME.truth.csv`` (``t,x,y,theta,v,omega`` at 30 Hz), ``NAME.trajectory.csv``
            (the script's own file, verbatim), ``NAME.json`` and ``NAME.png`` (both paths).

        Returns
        -------
        list of pathlib.Path
            The files written.
        """
        out = Path(outdir)
        out.mkdir(parents=True, exist_ok=True)
        stem = self.script.stem
        written = [save_csv(out / f"{stem}.truth.csv", self.truth, columns="full")]
        if self.script_csv is not None:
            own = out / f"{stem}.trajectory.csv"
            own.write_text(self.script_csv)
            written.append(own)
        if self.output:
            printed = out / f"{stem}.output.txt"
            printed.write_text(self.output)
            written.append(printed)
        js = out / f"{stem}.json"
        js.write_text(json.dumps(self.to_dict(), indent=2, allow_nan=False) + "\n")
        written.append(js)
        written.append(self.plot(out / f"{stem}.png"))
        return written

    def plot(self, path: str | Path) -> Path:
        """Plot the ground truth and the script's own log side by side on the square.

        Parameters
        ----------
        path : str or pathlib.Path
            Image file (``.png``, ``.pdf`` or ``.svg``).

        Returns
        -------
        pathlib.Path
            The file written.
        """
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from turtlesim2d.trajectory import plot_trajectory

        out = Path(path)
        if out.suffix.lower() not in {".png", ".pdf", ".svg"}:
            raise InputError(f"{path}: the plot file must end in .png, .pdf or .svg")
        fig, ax = plt.subplots(figsize=(6, 6))
        plot_trajectory(self.truth, ax=ax, label="ground truth (30 Hz)")
        if self.coast is not None and len(self.coast) > 1 and self.coast_distance > 0.01:
            ax.plot(self.coast.x, self.coast.y, ":", color="tab:red", lw=2,
                    label=f"after the script ended ({COAST_S:g} s)")
        if self.script_trajectory is not None and len(self.script_trajectory):
            ax.plot(self.script_trajectory.x, self.script_trajectory.y, "o--", color="tab:orange",
                    ms=4, lw=1, label="the script's trajectory.csv")
        ax.set_title(f"{self.script.name} ({self.mode}): {self.grade.verdict}", fontsize=9)
        ax.legend(loc="center", fontsize=8)
        fig.savefig(out, dpi=110, bbox_inches="tight")
        plt.close(fig)
        return out


def sandbox_summary(sandbox: dict[str, Any]) -> str:
    """Return one line: what confined a script, and what could not be had.

    Parameters
    ----------
    sandbox : dict
        :func:`turtlesim2d.runtime.sandbox.describe`.

    Returns
    -------
    str
        E.g. ``"Landlock ABI 7; network: none; PID namespace; seccomp; 2 GiB, 300 s CPU"``.
    """
    fs = sandbox.get("filesystem", {}).get("by") or "no filesystem confinement"
    net = sandbox.get("network", {})
    procs = sandbox.get("processes", {}).get("by", "")
    parts = [
        f"files: {fs}",
        f"network: {net.get('allowed')} ({', '.join(net.get('by') or ['not confined'])})",
        f"processes: {procs.split(' (')[0]}",
        f"syscalls: {sandbox.get('syscalls', {}).get('by') or 'not filtered'}",
        f"memory {sandbox.get('memory', {}).get('bytes', 0) / 2**30:g} GiB, "
        f"CPU {sandbox.get('cpu', {}).get('seconds', 0):g} s",
    ]
    missing = sandbox.get("missing") or []
    if missing:
        parts.append("NOT in force: " + "; ".join(missing))
    return "; ".join(parts)


def _wrap(text: str) -> str:
    return textwrap.fill(text, 88, subsequent_indent="    ", break_on_hyphens=False)


# -- building the result ----------------------------------------------------------------
def _trajectory(truth: dict[str, np.ndarray], mask: np.ndarray) -> Trajectory:
    return Trajectory(**{k: truth[k][mask] for k in ("t", "x", "y", "theta", "v", "omega")})


def _script_log(text: str | None) -> Trajectory | None:
    if text is None or not text.strip():
        return None
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "trajectory.csv"
        p.write_text(text)
        try:
            return load_csv(p)
        except InputError:
            return None


def _topic_notes(info: dict[str, Any]) -> list[str]:
    notes = []
    published = info.get("published") or {}
    for topic, (typ, count) in sorted(published.items()):
        if topic in CMD_VEL_TOPICS and typ != "geometry_msgs/Twist":
            notes.append(
                f"it published {typ} on /{topic}; the robot takes geometry_msgs/Twist there"
            )
        elif topic in RESET_TOPICS and typ != "std_msgs/Empty":
            notes.append(f"it published {typ} on /{topic}; /reset takes std_msgs/Empty")
        elif topic not in CMD_VEL_TOPICS and topic not in RESET_TOPICS:
            notes.append(
                f"it published {count} message(s) on /{topic}, which nothing listens to (the "
                "robot takes /cmd_vel or cmd_vel_mux/input/navi, and /reset)"
            )
    subscribed = info.get("subscribed") or {}
    for topic, typ in sorted(subscribed.items()):
        if topic in ODOM_TOPICS and typ != "nav_msgs/Odometry":
            notes.append(f"it subscribed to /{topic} as {typ}; odom carries nav_msgs/Odometry")
        elif topic not in ODOM_TOPICS:
            notes.append(f"it subscribed to /{topic}, on which nothing is published (use odom)")
    for topic, n in sorted((info.get("lost") or {}).items()):
        if topic not in CMD_VEL_TOPICS:  # a lost /reset changes nothing in Gazebo
            continue
        notes.append(
            f"its first {n} message(s) on /{topic} were published before rospy had connected "
            "the new publisher, and were lost (as in ROS, where the connection takes a moment: "
            "sleep one tick after creating a Publisher, or check get_num_connections())"
        )
    if info.get("initialized") and not any(t in CMD_VEL_TOPICS for t in published):
        notes.append("it never published a velocity command on /cmd_vel")
    return notes


#: Statuses of a script stopped at one of its box's limits, and what to tell the student.
LIMIT_STATUSES = {
    "memory_limit": "it used more memory than the box allows",
    "cpu_limit": "it used more CPU time than the box allows",
    "disk_limit": "it wrote more to disk than the box allows",
    "output_limit": "it printed more than the box allows",
    "process_limit": "it started more processes at once than the box allows",
}


def _exception(info: dict[str, Any], source: str | None) -> dict[str, Any] | None:
    """Return the script's exception with its diagnosis (its account, or --ros's stderr)."""
    exc = info.get("exception") or None
    if exc is None:
        return None
    exc = dict(exc)
    if "tail" not in exc:
        exc["tail"] = traceback_tail(str(exc.get("text") or exc.get("message") or ""))
    if "diagnosis" not in exc:
        message = str(exc.get("message") or "")
        exc["diagnosis"] = diagnose(str(exc.get("type", "")), message, source,
                                    ros=info.get("mode") == "ros")
    return exc


def _stopped(stopped: str, where: str | None) -> tuple[str, str, None]:
    """Status and problem of a run the box or the grader ended."""
    kind, _, detail = stopped.partition(": ")
    at = f" (it was at {where})" if where else ""
    if kind in LIMIT_STATUSES:
        return kind, f"{LIMIT_STATUSES[kind]}: {detail}{at}", None
    if kind == "protocol":
        return "killed", f"it broke the grading channel ({detail}); its run ends there", None
    if kind == "grace":
        return "killed", f"{detail}{at}", None
    return "killed", f"{stopped}{at}", None


def _classify(raw: RawRun, source: str | None) -> tuple[str, str | None, str | None]:
    """Status, problem sentence and traceback tail of a run."""
    info = raw.info
    st = info.get("status")
    where = info.get("hung_at")
    if info.get("stopped"):
        return _stopped(str(info["stopped"]), where)
    sig = info.get("process_signal")
    if sig is not None and st != "killed":
        if sig == getattr(signal, "SIGXCPU", -1):
            return "cpu_limit", f"{LIMIT_STATUSES['cpu_limit']} (SIGXCPU)", None
        return "killed", (
            f"its process was ended by {_signal_name(sig)}, sent by itself or by a process "
            "it started (the grader sent none)"
        ), None
    exc = _exception(info, source)
    if st == "killed":
        why = info.get("killed") or "it did not stop"
        return "killed", f"{why}" + (f" (it was at {where})" if where else ""), None
    if st == "internal_error":
        tail = (exc or {}).get("tail")
        return "no_report", f"the grader failed: {(exc or {}).get('message')}", tail
    if st is None:
        code = info.get("process_exit_code", raw.returncode)
        if code == 0:
            return "finished", None, None
        tail = traceback_tail(raw.stderr) if raw.stderr.strip() else None
        return "no_report", (
            "the run ended without the script's own account"
            + (f" (exit status {code})" if code is not None else "")
            + "; see its output"
        ), tail
    if st == "syntax_error":
        return "syntax_error", (exc or {}).get("diagnosis"), (exc or {}).get("tail")
    if st == "unreadable":
        return "syntax_error", f"the script cannot be read: {(exc or {}).get('message')}", None
    if st == "exception" and exc is not None:
        tail = exc.get("tail")
        name = exc.get("type", "")
        if name == "MemoryError":
            return "memory_limit", f"{LIMIT_STATUSES['memory_limit']} (MemoryError)", tail
        if exc.get("errno") == errno.EFBIG:
            return "disk_limit", (
                "a file it wrote grew past the box's file-size limit (File too large)"
            ), tail
        if name in ("ModuleNotFoundError", "ImportError") and not info.get("initialized"):
            return "import_error", exc.get("diagnosis"), tail
        if info.get("limit_hit") and name in ("ROSInterruptException", "KeyboardInterrupt"):
            return "timed_out", (
                f"it was still running at the time limit and ended with an uncaught {name}"
            ), tail
        return "crashed", exc.get("diagnosis"), tail
    if info.get("limit_hit"):
        return "timed_out", None, None
    return "finished", None, None


def _signal_name(sig: int) -> str:
    try:
        return signal.Signals(sig).name
    except ValueError:
        return f"signal {sig}"


def _exit_code(raw: RawRun, status: str) -> int | None:
    """Return the script's exit status, as its process ended (its account only names it)."""
    if status == "killed" or status in LIMIT_STATUSES:
        return None
    real = raw.returncode
    said = raw.info.get("exit_code")
    if real is None or said is None:
        return real
    if said == -2 and real == 130:  # an uncaught KeyboardInterrupt, as Python reports it
        return said
    return said if isinstance(said, int) and said & 0xFF == real else real


def build_result(raw: RawRun, script: Path, profile: str, time_limit: float) -> ScriptResult:
    """Turn a :class:`~turtlesim2d.runtime.runs.RawRun` into a :class:`ScriptResult`.

    Parameters
    ----------
    raw : RawRun
        What the run produced.
    script : pathlib.Path
        The script.
    profile : str
        The profile it ran under.
    time_limit : float
        The time limit applied (s).

    Returns
    -------
    ScriptResult
        The verdict.
    """
    info = raw.info
    try:
        source = script.read_text(errors="replace")
    except OSError:
        source = None
    status, problem, tail = _classify(raw, source)
    truth = raw.truth
    t_end = float(info.get("t_end", 0.0))
    if truth is None or len(truth.get("t", ())) == 0:
        truth = {k: np.zeros(1) for k in ("t", "x", "y", "theta", "v", "omega")}
        t_end = 0.0
    if info.get("limit_hit"):
        # The graded window closes at the script's last moment, never after the time limit
        # (a script shut down there may run on a little, but what it does then does not count).
        t_end = min(t_end, time_limit)
    t = truth["t"]
    graded = _trajectory(truth, t <= t_end + 1e-9)
    after = t > t_end + 1e-9
    coast = _trajectory(truth, after) if after.any() else None
    if coast is not None and len(coast):
        cx = np.concatenate(([graded.x[-1]], coast.x))
        cy = np.concatenate(([graded.y[-1]], coast.y))
        coast_distance = float(np.hypot(np.diff(cx), np.diff(cy)).sum())
        final_speed = (float(coast.v[-1]), float(coast.omega[-1]))
    else:
        coast_distance = 0.0
        final_speed = (float(graded.v[-1]), float(graded.omega[-1]))
    stopped = abs(final_speed[0]) < STOPPED_SPEED and abs(final_speed[1]) < STOPPED_SPEED
    timed_out = bool(info.get("limit_hit")) or t_end > time_limit
    if timed_out and status == "finished":
        status = "timed_out"
    exit_code = _exit_code(raw, status)
    exited = status == "finished" and exit_code == 0 and not timed_out
    g = grade(graded, mission_time=t_end, timed_out=timed_out, time_limit=time_limit, exited=exited)
    notes = _topic_notes(info)
    if status == "finished" and exit_code not in (0, None):
        notes.append(f"it exited with status {exit_code} (sys.exit with an error code)")
    if info.get("callback_errors"):
        text = info.get("callback_error_text") or ""
        last = parse_exception_line(traceback_tail(text, 3)) if text else None
        what = f" ({last[0]}: {last[1]})" if last else ""
        notes.append(
            f"its subscriber callback raised {info['callback_errors']} time(s){what}; rospy logs "
            "and drops these, so the script ran on without those poses"
        )
    if info.get("dead_callbacks"):
        notes.append("sys.exit() in a callback ended only rospy's receive thread (as in rospy)")
    if info.get("bad_commands"):
        t0, v0, w0 = info["bad_commands"][0]
        notes.append(
            f"it published a non-finite cmd_vel (v={v0}, omega={w0}) at t={t0:.1f} s; ignored"
        )
    if info.get("nudges"):
        notes.append(
            f"its loop made rospy calls without sleeping: simulated time moved 1 ms per call "
            f"after {20} calls in a row ({info['nudges']} times); add rate.sleep() to the loop"
        )
    if info.get("stall_steps"):
        notes.append(
            f"it busy-waited without rospy calls; time was moved on {info['stall_steps']} "
            "time(s) by the wall-clock guard, so this result may vary from run to run"
        )
    if status == "timed_out" and raw.script_csv is not None:
        notes.append("its finally: block ran after the shutdown and saved its trajectory.csv")
    notes.extend(raw.extra.get("notes", []))
    return ScriptResult(
        script=script,
        mode=raw.mode,
        profile=profile,
        grade=g,
        truth=graded,
        coast=coast,
        script_trajectory=_script_log(raw.script_csv),
        script_csv=raw.script_csv,
        status=status,
        exit_code=exit_code,
        exited=exited,
        timed_out=timed_out,
        stopped=stopped,
        last_command=tuple(info.get("last_command") or (0.0, 0.0)),
        final_speed=final_speed,
        coast_distance=coast_distance,
        mission_time=t_end,
        problem=problem,
        traceback=tail,
        notes=notes,
        stdout=raw.stdout,
        stderr=raw.stderr,
        wall_time=raw.wall_time,
        details={**info, **{k: v for k, v in raw.extra.items() if k != "notes"}},
        output=raw.output,
        output_bytes=raw.output_bytes,
        sandbox=raw.sandbox,
        command_log=np.asarray(info.get("command_log") or np.zeros((0, 3)),
                               dtype=float).reshape(-1, 3),
    )


# -- the public functions ---------------------------------------------------------------
def _check_script(path: str | Path) -> Path:
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: no such file; give the path of the student's closed_loop.py")
    if not p.is_file():
        raise InputError(f"{p}: not a file; grade a folder with grade_folder()")
    if p.suffix != ".py":
        raise InputError(f"{p}: expected a Python script (.py), e.g. closed_loop.py")
    return p.resolve()


def _check_args(args: Any) -> list[str]:
    if args is None:
        return []
    if isinstance(args, str) or not all(isinstance(a, str) for a in args):
        raise InputError(
            f"args must be a list of strings such as ['_kp:=4', '_kd:=1'], not {args!r}"
        )
    bad = [a for a in args if "\0" in a]
    if bad:
        raise InputError(f"an argument holds a NUL character: {bad[0]!r}")
    return list(args)


def grade_script(
    path: str | Path,
    *,
    ros: bool = False,
    profile: str = "gazebo",
    time_limit: float = TIME_LIMIT,
    wall_limit: float = WALL_LIMIT,
    outdir: str | Path | None = None,
    faults: Any = None,
    args: list[str] | tuple[str, ...] | None = None,
    limits: Any = None,
    submission: str | Path | None = None,
    **overrides: Any,
) -> ScriptResult:
    """Run a student's script unmodified against the simulated robot and grade it.

    Parameters
    ----------
    path : str or pathlib.Path
        The script (``closed_loop.py``). It runs with its own folder first on ``sys.path``
        and a scratch folder as the working directory; its ``trajectory.csv`` is kept.
    ros : bool
        False (default): in-process, with the kit's stand-in for rospy on a simulated clock.
        True: against real ROS 1 from Debian's packages, the simulator as a ROS node.
    profile : str
        ``"gazebo"`` (the autograder's world, default) or ``"burger"`` (the real robot).
    time_limit : float
        Simulated seconds after which the script is shut down, as the autograder does
        (default 240).
    wall_limit : float
        Wall-clock seconds after which the run is stopped whatever the script does.
    outdir : str or pathlib.Path, optional
        If given, :meth:`ScriptResult.save` writes the files there.
    faults : turtlesim2d.faults.Faults, optional
        Faults the simulated robot suffers (e.g. seeded odometry noise); in-process only.
    args : list of str, optional
        The script's command-line arguments, as ``rosrun`` passes them: ROS 1 private
        parameters (``["_kp:=4", "_kd:=1"]``, read with ``rospy.get_param("~kp")``),
        remappings (``cmd_vel:=/other``) and the script's own arguments.
    limits : turtlesim2d.runtime.sandbox.Limits, optional
        What the script's box may use (memory, CPU, files, output, processes).
    submission : str or pathlib.Path, optional
        The folder the script may read, helper modules included (default: its own
        folder; :func:`grade_folder` gives each script of a shared folder a private copy).
    **overrides
        Profile options to change (see :func:`turtlesim2d.model.get_profile`).

    Returns
    -------
    ScriptResult
        The grade and the script's fate; ``print(result)`` shows the report.

    Raises
    ------
    InputError
        If the path is not a ``.py`` file, the profile or an option is unknown, a limit is
        not a positive number, or ``ros=True`` and ROS is not installed (the message says
        how to install it).
    """
    script = _check_script(path)
    if profile not in PROFILES:
        raise InputError(f"unknown profile {profile!r}: choose one of {', '.join(PROFILES)}")
    get_profile(profile, **overrides)  # validates the overrides
    for name, value in (("time_limit", time_limit), ("wall_limit", wall_limit)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise InputError(f"{name} must be a positive number of seconds, got {value!r}")
    if faults is not None:
        from turtlesim2d.faults import Faults

        if not isinstance(faults, Faults):
            raise InputError(f"faults must be a turtlesim2d.faults.Faults, not {faults!r}")
        if ros:
            raise InputError("faults are simulated in-process only: leave out ros=True")
        faults = None if faults.is_nominal else faults.to_dict()
    args = _check_args(args)
    common = {"profile": profile, "time_limit": float(time_limit),
              "wall_limit": float(wall_limit), "overrides": overrides, "limits": limits,
              "submission": None if submission is None else Path(submission).resolve(),
              "args": args}
    if ros:
        from turtlesim2d.runtime.ros import run_ros

        raw = run_ros(script, **common)
    else:
        raw = run_inprocess(script, faults=faults, **common)
    result = build_result(raw, script, profile, float(time_limit))
    if outdir is not None:
        result.save(outdir)
    return result


def find_scripts(folder: str | Path) -> list[Path]:
    """Return the ROS scripts in a folder tree: ``.py`` files that use rospy.

    Parameters
    ----------
    folder : str or pathlib.Path
        A folder of submissions (``alice/closed_loop.py``, ``bob.py``, ...).

    Returns
    -------
    list of pathlib.Path
        Sorted; helper modules and ``visualize.py`` (no ``rospy``) are left out, as are
        hidden folders and ``__pycache__``.

    Raises
    ------
    InputError
        If ``folder`` is not a folder.
    """
    root = Path(folder)
    if not root.is_dir():
        raise InputError(f"{root}: not a folder")
    found = []
    for p in sorted(root.rglob("*.py")):
        rel = p.relative_to(root).parts
        if any(part.startswith(".") or part == "__pycache__" for part in rel):
            continue
        try:
            text = p.read_text(errors="replace")
        except OSError:
            continue
        if "rospy" in text:
            found.append(p)
    return found


def grade_folder(
    folder: str | Path,
    *,
    ros: bool = False,
    profile: str = "gazebo",
    time_limit: float = TIME_LIMIT,
    wall_limit: float = WALL_LIMIT,
    outdir: str | Path | None = None,
    workers: int | None = None,
    limits: Any = None,
    **overrides: Any,
) -> list[ScriptResult]:
    """Grade every script of a folder (see :func:`find_scripts`), several at once.

    Each script runs in its own box and reads only its own submission: a subfolder of the
    graded folder (``alice/closed_loop.py``, the layout of a Gradescope export), or a
    private copy of itself when it lies loose beside others.

    Parameters
    ----------
    folder : str or pathlib.Path
        The folder of submissions.
    ros : bool
        Run against real ROS 1 (see :func:`grade_script`); one script at a time.
    profile : str
        Simulator profile.
    time_limit : float
        Simulated time limit of each script (s).
    wall_limit : float
        Wall-clock guard of each run (s).
    outdir : str or pathlib.Path, optional
        If given, each result's files go into ``outdir/<relative folder>/``.
    workers : int, optional
        Scripts graded at once (default: one per core; each keeps to its own CPU).
    limits : turtlesim2d.runtime.sandbox.Limits, optional
        What each script's box may use.
    **overrides
        Profile options to change.

    Returns
    -------
    list of ScriptResult
        One per script, in :func:`find_scripts` order; :func:`folder_table` prints them.

    Raises
    ------
    InputError
        If the folder holds no script that uses rospy, or an option is bad.
    """
    root = Path(folder).resolve()
    scripts = find_scripts(root)
    if not scripts:
        raise InputError(f"{root}: no Python script that uses rospy was found in this folder")
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise InputError(f"workers must be a whole number >= 1, not {workers!r}")
    n = 1 if ros else min(workers or (os.cpu_count() or 1), len(scripts))

    def one(s: Path) -> ScriptResult:
        with _own_submission(root, s) as (script, submission):
            result = grade_script(script, ros=ros, profile=profile, time_limit=time_limit,
                                  wall_limit=wall_limit, submission=submission, limits=limits,
                                  **overrides)
        result.script = s
        if outdir is not None:
            result.save(Path(outdir) / s.parent.relative_to(root))
        return result

    if n == 1:
        return [one(s) for s in scripts]
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=n, thread_name_prefix="turtlesim2d-grade") as pool:
        return list(pool.map(one, scripts))


def regrade_folder(
    results: list[ScriptResult], folder: str | Path, run: Any, **options: Any
) -> dict[Path, Any]:
    """Run more grades of each script of a folder, each confined as :func:`grade_folder` was.

    ``run(script, nominal=result, submission=..., **options)`` is called once per result, with
    the script where it may read only its own submission (a private copy for a script lying
    loose beside others), as its grade ran: the closed-loop check and the robustness variants
    of a folder go through here, so that no run of them can read a neighbour.

    Parameters
    ----------
    results : list of ScriptResult
        From :func:`grade_folder` on ``folder``.
    folder : str or pathlib.Path
        The graded folder.
    run : callable
        :func:`turtlesim2d.closedloop.check_closed_loop`,
        :func:`turtlesim2d.robust.robust_script` or the like.
    **options
        Passed to ``run``.

    Returns
    -------
    dict
        Each script's path (as in ``results``) -> what ``run`` returned.
    """
    root = Path(folder).resolve()
    out = {}
    for r in results:
        with _own_submission(root, r.script) as (script, submission):
            out[r.script] = run(script, nominal=r, submission=submission, **options)
    return out


@contextmanager
def _own_submission(root: Path, script: Path) -> Iterator[tuple[Path, Path]]:
    """Yield ``(script, the folder it may read)``: its own submission, never a neighbour's.

    A script in a subfolder of the graded folder (``alice/closed_loop.py``, as Gradescope
    exports them) may read that subfolder, its own submission. A script lying loose in the
    graded folder beside others (``alice.py``, ``bob.py``) runs from a private copy.
    """
    rel = script.relative_to(root)
    if len(rel.parts) > 1:
        yield script, root / rel.parts[0]
        return
    with tempfile.TemporaryDirectory(prefix="turtlesim2d-sub-") as tmp:
        copy = Path(tmp) / script.name
        shutil.copyfile(script, copy)
        yield copy, Path(tmp)


def folder_table(results: list[ScriptResult], root: str | Path | None = None) -> str:
    """Return a fixed-width table of several scripts' results.

    Parameters
    ----------
    results : list of ScriptResult
        From :func:`grade_folder`.
    root : str or pathlib.Path, optional
        Folder the script names are shown relative to.

    Returns
    -------
    str
        One row per script: vertices, time, status, exited, robot stopped, points.
    """
    def name(r: ScriptResult) -> str:
        if root is not None:
            try:
                return str(r.script.relative_to(Path(root).resolve()))
            except ValueError:
                pass
        return r.script.name

    width = max([len(name(r)) for r in results] + [6])
    head = (f"{'script':<{width}}  {'vertices':>8}  {'time (s)':>8}  {'status':<14}"
            f"{'exited':<8}{'stopped':<9}{'points':>7}")
    lines = [head, "-" * len(head)]
    for r in results:
        g = r.grade
        lines.append(
            f"{name(r):<{width}}  {f'{g.vertices_reached}/{len(g.vertices)}':>8}  "
            f"{r.mission_time:>8.1f}  {r.status:<14}{'yes' if r.exited else 'no':<8}"
            f"{'yes' if r.stopped else 'NO':<9}{g.score:>7.1f}"
        )
    lines.append("-" * len(head))
    lines.append(f"{len(results)} script(s); points out of {results[0].grade.max_score:g} "
                 "(the report's 40 % is graded by hand)" if results else "no scripts")
    return "\n".join(lines)

"""Running a script once, in either mode, and collecting what came back.

:func:`run_inprocess` starts :mod:`turtlesim2d.runtime.child` in a subprocess; the ``--ros``
counterpart is :func:`turtlesim2d.runtime.ros.run_ros`. Both return a :class:`RawRun`: the
child's or the simulator node's report, the full-rate ground truth, the script's output and
its own ``trajectory.csv``, which :mod:`turtlesim2d.runtime.grader` turns into a verdict.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import turtlesim2d

__all__ = ["RawRun", "collect", "kit_pythonpath", "run_inprocess", "stop_process_group"]

#: The kit's import root (the folder holding the ``turtlesim2d`` package).
KIT_ROOT = Path(turtlesim2d.__file__).resolve().parent.parent

#: Where the script's own log is looked for, in its working folder.
SCRIPT_CSV = "trajectory.csv"

#: Characters of the script's output kept in the result.
OUTPUT_KEEP = 20_000


@dataclass
class RawRun:
    """Everything one run of a script produced, before grading.

    Attributes
    ----------
    mode : str
        ``"in-process"`` or ``"ros"``.
    info : dict
        The child's (or the simulator node's) report: status, end time, commands, topics.
    truth : dict of numpy.ndarray or None
        Ground truth at every plugin update (``t, x, y, theta, v, omega``), including the
        coast after the script ended; None if nothing was reported.
    stdout : str
        The script's standard output (the last :data:`OUTPUT_KEEP` characters).
    stderr : str
        Its standard error (likewise).
    returncode : int or None
        Exit status of the script's process (None if it was killed).
    script_csv : str or None
        Text of the ``trajectory.csv`` the script wrote, or None if it wrote none.
    wall_time : float
        Wall time of the whole run, start-up and teardown included (s).
    extra : dict
        Mode-specific facts (e.g. lock-step statistics of the ``--ros`` node).
    """

    mode: str
    info: dict[str, Any]
    truth: dict[str, np.ndarray] | None
    stdout: str
    stderr: str
    returncode: int | None
    script_csv: str | None
    wall_time: float
    extra: dict[str, Any] = field(default_factory=dict)


def kit_pythonpath(env: dict[str, str] | None = None) -> str:
    """Return a ``PYTHONPATH`` value that puts the kit first.

    Parameters
    ----------
    env : dict, optional
        Environment to extend (``os.environ`` by default).

    Returns
    -------
    str
        The kit's import root, then the existing ``PYTHONPATH`` entries.
    """
    env = os.environ if env is None else env
    parts = [str(KIT_ROOT)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    return os.pathsep.join(dict.fromkeys(parts))


def stop_process_group(
    proc: subprocess.Popen, *, first: int = signal.SIGINT, wait: float = 2.0
) -> None:
    """Stop a process started with ``start_new_session=True`` and everything in its group.

    Parameters
    ----------
    proc : subprocess.Popen
        The process (the leader of its own session).
    first : int
        Signal sent first (SIGINT for ROS nodes, SIGTERM for rosmaster).
    wait : float
        Seconds to wait before SIGKILL.
    """
    for sig, grace in ((first, wait), (signal.SIGKILL, 1.0)):
        try:
            os.killpg(proc.pid, sig)
        except (ProcessLookupError, PermissionError):
            pass
        try:
            proc.wait(timeout=grace)
            break
        except subprocess.TimeoutExpired:
            continue
    # The group may outlive its leader (a script's own children): make sure it is gone.
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def _tail(path: Path) -> str:
    try:
        data = path.read_bytes()
    except OSError:
        return ""
    return data[-OUTPUT_KEEP:].decode("utf-8", errors="replace")


def collect(
    out: Path, workdir: Path, script: Path, started: float
) -> tuple[dict | None, dict | None, str | None]:
    """Read the report, the ground truth and the script's own log from a finished run.

    Parameters
    ----------
    out : pathlib.Path
        Folder holding ``result.json`` and ``truth.npz``.
    workdir : pathlib.Path
        The script's working folder.
    script : pathlib.Path
        The script (its own folder is searched too, for a log written next to it).
    started : float
        ``time.time()`` when the script started (a log in its folder must be newer).

    Returns
    -------
    tuple
        ``(info, truth, script_csv)``; each None when absent.
    """
    info = truth = None
    try:
        info = json.loads((out / "result.json").read_text())
    except (OSError, ValueError):
        info = None
    try:
        with np.load(out / "truth.npz") as data:
            truth = {k: np.array(data[k]) for k in data.files}
    except (OSError, ValueError):
        truth = None
    csv_text = None
    for candidate in (workdir / SCRIPT_CSV, script.parent / SCRIPT_CSV):
        try:
            if candidate.exists() and (
                candidate.parent == workdir or candidate.stat().st_mtime >= started
            ):
                csv_text = candidate.read_text(errors="replace")
                break
        except OSError:
            continue
    return info, truth, csv_text


def run_inprocess(
    script: Path,
    *,
    profile: str,
    time_limit: float | None,
    wall_limit: float,
    overrides: dict[str, Any] | None = None,
    python: str | None = None,
    faults: dict[str, Any] | None = None,
) -> RawRun:
    """Run ``script`` once against the stand-in rospy and the simulator, in a subprocess.

    Parameters
    ----------
    script : pathlib.Path
        The student's script.
    profile : str
        Simulator profile (``"gazebo"`` or ``"burger"``).
    time_limit : float or None
        Simulated seconds after which the script is shut down as rospy would on SIGINT.
    wall_limit : float
        Wall-clock seconds after which the run is stopped whatever the script does.
    overrides : dict, optional
        Profile options to change (see :func:`turtlesim2d.model.get_profile`).
    python : str, optional
        Interpreter for the child (default: the one running the kit).
    faults : dict, optional
        :meth:`turtlesim2d.faults.Faults.to_dict` of the faults the robot suffers (the
        child then simulates a :class:`~turtlesim2d.faults.FaultyBurger`).

    Returns
    -------
    RawRun
        The child's report, the ground truth, the script's output and log.
    """
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="turtlesim2d-run-") as tmp:
        tmpdir = Path(tmp)
        out, workdir = tmpdir / "out", tmpdir / "work"
        out.mkdir()
        workdir.mkdir()
        cfg = {
            "out": str(out),
            "script": str(script),
            "workdir": str(workdir),
            "profile": profile,
            "overrides": overrides or {},
            "faults": faults,
            "time_limit": time_limit,
            "wall_limit": wall_limit,
        }
        (tmpdir / "config.json").write_text(json.dumps(cfg))
        env = dict(os.environ)
        env["PYTHONPATH"] = kit_pythonpath(env)
        env["MPLBACKEND"] = "Agg"
        env["PYTHONUNBUFFERED"] = "1"
        env.pop("ROS_MASTER_URI", None)
        child = Path(__file__).resolve().parent / "child.py"
        started = time.time()
        with open(tmpdir / "stdout", "wb") as so, open(tmpdir / "stderr", "wb") as se:
            proc = subprocess.Popen(
                [python or sys.executable, str(child), str(tmpdir / "config.json")],
                stdin=subprocess.DEVNULL,
                stdout=so,
                stderr=se,
                cwd=str(workdir),
                env=env,
                start_new_session=True,
            )
            try:
                proc.wait(timeout=wall_limit + 15.0)
            except subprocess.TimeoutExpired:
                pass
            finally:
                stop_process_group(proc, first=signal.SIGKILL, wait=1.0)
        info, truth, csv_text = collect(out, workdir, script, started)
        return RawRun(
            mode="in-process",
            info=info or {},
            truth=truth,
            stdout=_tail(tmpdir / "stdout"),
            stderr=_tail(tmpdir / "stderr"),
            returncode=None if info is None else info.get("exit_code"),
            script_csv=csv_text,
            wall_time=time.monotonic() - start,
            extra={"child_returncode": proc.returncode},
        )

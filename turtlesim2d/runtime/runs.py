"""Running a script once, in either mode, and collecting what came back.

:func:`run_inprocess` runs the script in a box (:mod:`turtlesim2d.runtime.sandbox`) whose
only way out is the channel to the simulator, which stays here, in the grader's process
(:mod:`turtlesim2d.runtime.simulator`); the ``--ros`` counterpart is
:func:`turtlesim2d.runtime.ros.run_ros`. Both return a :class:`RawRun`: the ground truth
recorded by the grader's side, the script's fate as its process ended, its own account, its
output and its own ``trajectory.csv``, which :mod:`turtlesim2d.runtime.grader` turns into a
verdict.
"""

from __future__ import annotations

import json
import os
import select
import shutil
import signal
import socket
import stat
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

import turtlesim2d

if TYPE_CHECKING:
    from turtlesim2d.runtime.sandbox import Limits

__all__ = [
    "OutputCapture",
    "RawRun",
    "read_script_file",
    "remove_scratch",
    "run_inprocess",
    "script_env",
    "stop_process_group",
]

#: The kit's import root (the folder holding the ``turtlesim2d`` package).
KIT_ROOT = Path(turtlesim2d.__file__).resolve().parent.parent

#: Where the script's own log is looked for, in its working folder.
SCRIPT_CSV = "trajectory.csv"

#: Largest ``trajectory.csv`` read back from a script's folder (bytes).
SCRIPT_CSV_MAX = 8 * 1024 * 1024

#: The folder of the script's side (the stand-ins and the runner), readable in the box.
SCRIPT_SIDE = Path(__file__).resolve().parent / "script_side"
#: The protocol module, the one other file of the kit the box may read.
CHANNEL_PY = Path(__file__).resolve().parent / "channel.py"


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
        The script's standard output (its first and last part, see
        :attr:`turtlesim2d.runtime.sandbox.Limits.output`).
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
    output : str
        Standard output and error as they came, interleaved (first and last part kept).
    output_bytes : int
        How much the script printed in all (bytes).
    sandbox : dict
        What confined it (:func:`turtlesim2d.runtime.sandbox.describe`).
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
    output: str = ""
    output_bytes: int = 0
    sandbox: dict[str, Any] = field(default_factory=dict)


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


class _Kept:
    """The first and last part of a stream, and how long it was."""

    def __init__(self, keep: int) -> None:
        self.head_max = keep // 4
        self.tail_max = keep - self.head_max
        self.head = bytearray()
        self.tail = bytearray()
        self.total = 0

    def add(self, data: bytes) -> None:
        self.total += len(data)
        room = self.head_max - len(self.head)
        if room > 0:
            self.head += data[:room]
            data = data[room:]
        if data:
            self.tail += data
            if len(self.tail) > 2 * self.tail_max:
                del self.tail[: len(self.tail) - self.tail_max]

    def text(self) -> str:
        tail = self.tail[-self.tail_max :]
        left = self.total - len(self.head) - len(tail)
        gap = f"\n[... {left} bytes of output left out ...]\n".encode() if left > 0 else b""
        return (bytes(self.head) + gap + bytes(tail)).decode("utf-8", errors="replace")


class OutputCapture(threading.Thread):
    """Read a script's stdout and stderr as they come; keep their first and last parts.

    Parameters
    ----------
    out_fd, err_fd : int
        Read ends of the two pipes.
    keep : int
        Bytes kept of each stream, and of both interleaved.
    limit : int
        Bytes (both streams) after which ``on_limit`` is called once (the box is stopped).
    on_limit : callable
        Called with a reason.
    """

    def __init__(self, out_fd: int, err_fd: int, *, keep: int, limit: int,
                 on_limit: Any) -> None:
        super().__init__(name="turtlesim2d-output", daemon=True)
        self.fds = {out_fd: _Kept(keep), err_fd: _Kept(keep)}
        self.both = _Kept(keep)
        self.limit = limit
        self.on_limit = on_limit
        self.over = False

    def run(self) -> None:
        """Read both pipes until the script's side has closed them."""
        fds = list(self.fds)
        while fds:
            for fd in select.select(fds, [], [])[0]:
                data = os.read(fd, 65536)
                if not data:
                    fds.remove(fd)
                    os.close(fd)
                    continue
                self.fds[fd].add(data)
                self.both.add(data)
                if self.both.total > self.limit and not self.over:
                    self.over = True
                    self.on_limit(f"output_limit: it printed more than {self.limit} bytes")

    def texts(self) -> tuple[str, str, str, int]:
        """Return (stdout, stderr, both interleaved, bytes printed in all)."""
        out, err = self.fds.values()
        return out.text(), err.text(), self.both.text(), self.both.total


def read_script_file(folder: Path, name: str = SCRIPT_CSV) -> str | None:
    """Read a file the script wrote, safely: no links followed, no FIFO waited on.

    Parameters
    ----------
    folder : pathlib.Path
        The script's scratch folder.
    name : str
        The file's name in it.

    Returns
    -------
    str or None
        Its text (at most :data:`SCRIPT_CSV_MAX` bytes), or None if there is no such
        regular file with a single name.
    """
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(folder / name, flags)
    except OSError:
        return None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_nlink != 1:
            return None
        with os.fdopen(fd, "rb", closefd=False) as fh:
            data = fh.read(SCRIPT_CSV_MAX)
    except OSError:
        return None
    finally:
        os.close(fd)
    return data.decode("utf-8", errors="replace")


def remove_scratch(path: Path) -> None:
    """Delete a scratch folder, whatever modes the script left on what is inside.

    Parameters
    ----------
    path : pathlib.Path
        The folder (links in it are removed, never followed).
    """

    def retry(func: Any, target: str, _exc: Any) -> None:
        try:
            os.chmod(os.path.dirname(target) or ".", 0o700)
            if os.path.isdir(target) and not os.path.islink(target):
                os.chmod(target, 0o700)
            func(target)
        except OSError:
            pass

    shutil.rmtree(path, onerror=retry)


def script_env(scratch: Path, extra: dict[str, str] | None = None) -> dict[str, str]:
    """Return the whole environment of a script's process (none of the grader's).

    Parameters
    ----------
    scratch : pathlib.Path
        Its folder: its home, its temporary folder, matplotlib's cache.
    extra : dict, optional
        Variables to add (ROS's, for ``--ros``).

    Returns
    -------
    dict of str to str
        ``PATH``, ``HOME``, ``TMPDIR``, ``LANG``, matplotlib's backend and cache, one thread
        for each numerical library, unbuffered Python.
    """
    tmp = scratch / ".tmp"
    mpl = scratch / ".config" / "matplotlib"
    for d in (tmp, mpl):
        d.mkdir(parents=True, exist_ok=True)
    _seed_matplotlib_cache(mpl)
    env = {
        "PATH": "/usr/local/bin:/usr/bin:/bin",
        "HOME": str(scratch),
        "TMPDIR": str(tmp),
        "LANG": "C.UTF-8",
        "MPLBACKEND": "Agg",
        "MPLCONFIGDIR": str(mpl),
        "PYTHONUNBUFFERED": "1",
        "PYTHONDONTWRITEBYTECODE": "1",
        "OPENBLAS_NUM_THREADS": "1",
        "OMP_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
    }
    env.update(extra or {})
    return env


def _seed_matplotlib_cache(folder: Path) -> None:
    """Copy the grader's matplotlib font list, so that a script's import does not rebuild it."""
    try:
        import matplotlib

        cache = Path(matplotlib.get_cachedir())
    except Exception:
        return
    for font_list in cache.glob("fontlist-*.json"):
        try:
            shutil.copyfile(font_list, folder / font_list.name)
        except OSError:
            continue


def _robot(profile: str, overrides: dict[str, Any] | None, faults: dict[str, Any] | None) -> Any:
    from turtlesim2d.model import Burger

    if not faults:
        return Burger(profile, **(overrides or {}))
    from turtlesim2d.faults import Faults, FaultyBurger, SlipEpisode

    faults = dict(faults)
    if faults.get("slip"):
        faults["slip"] = SlipEpisode(**faults["slip"])
    return FaultyBurger(profile, faults=Faults(**faults), **(overrides or {}))


def run_inprocess(
    script: Path,
    *,
    profile: str,
    time_limit: float | None,
    wall_limit: float,
    overrides: dict[str, Any] | None = None,
    python: str | None = None,
    faults: dict[str, Any] | None = None,
    limits: Limits | None = None,
    submission: Path | None = None,
    args: list[str] | None = None,
    cpu: int | None = None,
) -> RawRun:
    """Run ``script`` once in its box, against the simulator in this process.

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
        Interpreter for the script (default: the one running the kit).
    faults : dict, optional
        :meth:`turtlesim2d.faults.Faults.to_dict` of the faults the robot suffers (the
        simulator then runs a :class:`~turtlesim2d.faults.FaultyBurger`).
    limits : Limits, optional
        What the box may use (:class:`turtlesim2d.runtime.sandbox.Limits` by default).
    submission : pathlib.Path, optional
        The folder the script may read (default: the script's own folder).
    args : list of str, optional
        Command-line arguments for the script (ROS's ``_name:=value`` among them).
    cpu : int, optional
        The CPU the run (the box and this thread) keeps to; default: the one this thread is
        on now. Parallel graders give each worker its own.

    Returns
    -------
    RawRun
        The grader's record, the script's fate and account, its output and log.
    """
    from turtlesim2d.runtime import sandbox
    from turtlesim2d.runtime.simulator import Simulation

    start = time.monotonic()
    limits = limits or sandbox.Limits()
    sim = Simulation(_robot(profile, overrides, faults), time_limit=time_limit)
    python = python or sys.executable
    run_dir = Path(tempfile.mkdtemp(prefix="turtlesim2d-run-"))
    scratch = run_dir / "work"
    scratch.mkdir()
    ours, theirs = socket.socketpair()
    out_r, out_w = os.pipe()
    err_r, err_w = os.pipe()
    claimed = _claim_cpu() if cpu is None else (cpu,)
    try:
        ours.sendall(sim.start_frame())
        cfg = {"fd": theirs.fileno(), "script": str(script), "wall_limit": wall_limit,
               "args": list(args or [])}
        box = sandbox.Box(
            argv=(python, "-I", "-u", str(SCRIPT_SIDE / "boot.py"), json.dumps(cfg)),
            python_main=(str(SCRIPT_SIDE / "boot.py"), json.dumps(cfg)),
            cwd=str(scratch),
            env=script_env(scratch),
            read=(*sandbox.python_paths(python), str(SCRIPT_SIDE), str(CHANNEL_PY),
                  str(submission or script.parent)),
            write=(str(scratch),),
            limits=limits,
            fds=(theirs.fileno(),),
            stdout=out_w,
            stderr=err_w,
            cpus=claimed,
        )
        keeper = sandbox.start(box)
        pinned = _pin_here(box)
        for fd in (out_w, err_w):
            os.close(fd)
        out_w = err_w = -1
        theirs.close()
        capture = OutputCapture(out_r, err_r, keep=limits.output, limit=limits.output_limit,
                                on_limit=keeper.kill)
        out_r = err_r = -1
        capture.start()
        try:
            how = sim.serve(ours, deadline=start + wall_limit + 5.0)
        finally:
            _unpin(pinned)
        reasons = {"wall": f"the wall-clock guard ({wall_limit:g} s) stopped it",
                   "violation": f"protocol: {sim.violation}",
                   "killed": sim.killed}
        if how in reasons:
            keeper.kill(reasons[how])
        ours.close()
        report = keeper.wait(timeout=10.0)
        capture.join(timeout=5.0)
        t_end, truth = sim.finish()
        stdout, stderr, both, printed = capture.texts()
        csv_text = read_script_file(scratch)
        described = sandbox.describe(box)
    finally:
        if cpu is None:
            _release_cpu(claimed)
        for fd in (out_r, out_w, err_r, err_w):
            if fd >= 0:
                os.close(fd)
        ours.close()
        theirs.close()
        remove_scratch(run_dir)
    info = _inprocess_info(sim, report, t_end)
    return RawRun(
        mode="in-process",
        info=info,
        truth=truth,
        stdout=stdout,
        stderr=stderr,
        returncode=report.get("exit_code"),
        script_csv=csv_text,
        wall_time=time.monotonic() - start,
        extra={"keeper": report, "ended": how, "requests": sim.requests},
        output=both,
        output_bytes=printed,
        sandbox=described,
    )


#: Runs being served now, per CPU (grades in parallel threads keep to different CPUs).
_CPU_RUNS: dict[int, int] = {}
_CPU_LOCK = threading.Lock()


def _claim_cpu() -> tuple[int, ...] | None:
    """Return a CPU for one run: the least busy with runs, this thread's own on a tie."""
    if not hasattr(os, "sched_setaffinity"):
        return None
    allowed = sorted(os.sched_getaffinity(0))
    try:
        import ctypes

        here = ctypes.CDLL(None).sched_getcpu()
    except (OSError, AttributeError):
        here = allowed[0]
    with _CPU_LOCK:
        cpu = min(allowed, key=lambda c: (_CPU_RUNS.get(c, 0), c != here, c))
        _CPU_RUNS[cpu] = _CPU_RUNS.get(cpu, 0) + 1
    return (cpu,)


def _release_cpu(cpus: tuple[int, ...] | None) -> None:
    if cpus:
        with _CPU_LOCK:
            _CPU_RUNS[cpus[0]] -= 1


def _pin_here(box: Any) -> set[int] | None:
    """Keep this thread on the box's CPU while it serves; return the CPUs it had."""
    if not box.cpus or not hasattr(os, "sched_setaffinity"):
        return None
    before = os.sched_getaffinity(0)
    try:
        os.sched_setaffinity(0, set(box.cpus))  # 0: the calling thread, on Linux
    except OSError:
        return None
    return before


def _unpin(before: set[int] | None) -> None:
    if before is not None:
        os.sched_setaffinity(0, before)


def _inprocess_info(sim: Any, report: dict[str, Any], t_end: int) -> dict[str, Any]:
    """Return the run's facts: the script's own account, overruled by what the grader knows."""
    from turtlesim2d.runtime.common import NS

    info = dict(sim.account)
    info.update(
        t_end=t_end / NS,
        limit_hit=sim.limit_hit,
        last_command=list(sim.last_command),
        commands=sim.commands,
        resets=sim.resets,
        first_command_t=None if sim.first_command_ns is None else sim.first_command_ns / NS,
        bad_commands=sim.bad_commands,
        command_log=[[t / NS, v, w] for t, v, w in sim.command_log],
        process_exit_code=report.get("exit_code"),
        process_signal=report.get("signal"),
        stopped=report.get("stopped"),
        leftovers=report.get("leftovers"),
        final=True,
    )
    if sim.killed and not info.get("stopped"):
        info["stopped"] = f"grace: {sim.killed}"
    return info

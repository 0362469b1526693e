r"""Real ROS 1 mode: a private rosmaster, the simulator as a node, the script as itself.

Needs ROS 1 from Debian's packages (Debian 12 packages ROS Noetic's core)::

    sudo apt-get install -y --no-install-recommends ros-core python3-tf \\
        python3-nav-msgs python3-geometry-msgs python3-std-msgs python3-rosgraph-msgs

:func:`run_ros` starts ``rosmaster --core`` on a free loopback port with its own
``ROS_HOME``, sets ``/use_sim_time``, starts :mod:`turtlesim2d.runtime.rosnode` (the
simulator in Gazebo's place, lock-step with the script) and then the script, unmodified,
with Debian's ``python3``. Every process gets its own session; the teardown stops them in
reverse order (SIGINT to the nodes, SIGTERM to the master, SIGKILL after 2 s), also when
the script hangs or crashes, so that no process is left behind.
"""

from __future__ import annotations

import json
import os
import select
import shutil
import signal
import socket
import subprocess
import tempfile
import time
import xmlrpc.client
from functools import lru_cache
from pathlib import Path
from typing import Any

from turtlesim2d.errors import InputError
from turtlesim2d.runtime.common import parse_exception_line, traceback_tail
from turtlesim2d.runtime.runs import (
    KIT_ROOT,
    OutputCapture,
    RawRun,
    read_script_file,
    remove_scratch,
    script_env,
    stop_process_group,
)

__all__ = ["INSTALL_HINT", "ROS_PYTHON", "free_port", "ros_problem", "run_ros"]

#: Put first on the script's PYTHONPATH: its sitecustomize marks the end of the script's code.
ROS_SITE = Path(__file__).resolve().parent / "ros_site"

#: What rospy reads besides its Python: its logging configuration.
ROS_READ = ("/etc/ros",)

#: The Python that has Debian's rospy.
ROS_PYTHON = "/usr/bin/python3"

#: How to install what ``--ros`` needs.
INSTALL_HINT = (
    "sudo apt-get install -y --no-install-recommends ros-core python3-tf python3-nav-msgs "
    "python3-geometry-msgs python3-std-msgs python3-rosgraph-msgs"
)

_PROBE = "import rospy, tf, genpy, nav_msgs.msg, geometry_msgs.msg, std_msgs.msg, rosgraph_msgs.msg"


@lru_cache(maxsize=4)
def ros_problem(python: str = ROS_PYTHON) -> str | None:
    """Return why real ROS cannot be used here, or None if it can.

    Parameters
    ----------
    python : str
        The interpreter that should have rospy.

    Returns
    -------
    str or None
        A sentence naming what is missing and the install command; None when ``rosmaster``
        is on the PATH and ``python`` imports rospy, tf and the messages.
    """
    if shutil.which("rosmaster") is None:
        return f"ROS 1 is not installed (no rosmaster on the PATH); install it with: {INSTALL_HINT}"
    if not Path(python).exists():
        return (
            f"{python} does not exist; ROS mode needs Debian's python3 with rospy: {INSTALL_HINT}"
        )
    try:
        proc = subprocess.run(
            [python, "-c", _PROBE],
            capture_output=True,
            text=True,
            timeout=60,
            env={**os.environ, "PYTHONNOUSERSITE": "1", "PYTHONPATH": ""},
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"{python} cannot be run ({exc})"
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["?"])[-1]
        return (
            f"{python} cannot import the ROS packages ({last}); install them with: "
            f"{INSTALL_HINT}"
        )
    return None


def free_port() -> int:
    """Return a free TCP port on the loopback interface.

    Returns
    -------
    int
        A port the system just handed out for 127.0.0.1.
    """
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _ros_env(port: int, ros_home: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("ROS_")}
    env.update(
        ROS_MASTER_URI=f"http://127.0.0.1:{port}",
        ROS_IP="127.0.0.1",
        ROS_HOME=str(ros_home),
        ROS_LOG_DIR=str(ros_home / "log"),
        PYTHONUNBUFFERED="1",
        MPLBACKEND="Agg",
    )
    return env


def _start(
    cmd: list[str], env: dict[str, str], cwd: Path, log: Path, pass_fds: tuple[int, ...] = ()
) -> subprocess.Popen:
    with open(log.with_suffix(".out"), "wb") as so, open(log.with_suffix(".err"), "wb") as se:
        return subprocess.Popen(
            cmd, env=env, cwd=str(cwd), stdin=subprocess.DEVNULL, stdout=so, stderr=se,
            start_new_session=True, pass_fds=pass_fds,
        )


def _wait_master(uri: str, proc: subprocess.Popen, timeout: float = 15.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"rosmaster exited with status {proc.returncode}")
        try:
            with xmlrpc.client.ServerProxy(uri) as proxy:
                proxy.getUri("/turtlesim2d")
            return
        except OSError:
            time.sleep(0.02)
    raise RuntimeError(f"rosmaster did not answer on {uri} within {timeout:g} s")


def _exception_from_stderr(stderr: str) -> dict[str, Any] | None:
    tail = traceback_tail(stderr)
    parsed = parse_exception_line(tail)
    if parsed is None:
        return None
    name, message = parsed
    return {
        "type": name.rsplit(".", 1)[-1],
        "message": message,
        "tail": tail,  # the grader adds the diagnosis, as for an in-process run
        "traceback": "Traceback (most recent call last):" in stderr,
    }


def run_ros(
    script: Path,
    *,
    profile: str,
    time_limit: float | None,
    wall_limit: float,
    overrides: dict[str, Any] | None = None,
    python: str = ROS_PYTHON,
    limits: Any = None,
    submission: Path | None = None,
    args: list[str] | None = None,
) -> RawRun:
    """Run ``script`` once against real ROS 1, the simulator as node ``/gazebo``.

    The master and the node are the grader's (outside the box); the script runs in its
    box (:mod:`turtlesim2d.runtime.sandbox`), allowed TCP to the master's and the node's
    ports only.

    Parameters
    ----------
    script : pathlib.Path
        The student's script, run as ``python3 script.py`` (cwd: a scratch folder).
    profile : str
        Simulator profile.
    time_limit : float or None
        Simulated seconds after which the script gets SIGINT (as the autograder stops it).
    wall_limit : float
        Wall-clock seconds after which the run is stopped whatever happens.
    overrides : dict, optional
        Profile options to change.
    python : str
        Interpreter with rospy for the node and the script (Debian's ``/usr/bin/python3``).
    limits : turtlesim2d.runtime.sandbox.Limits, optional
        What the script's box may use.
    submission : pathlib.Path, optional
        The folder the script may read (default: its own).
    args : list of str, optional
        Command-line arguments for the script (``_kp:=4`` and the like).

    Returns
    -------
    RawRun
        The node's report, the ground truth, the script's output and log; ``extra`` holds
        the lock-step statistics and the processes left after the teardown (none).

    Raises
    ------
    InputError
        If ROS is not installed (the message says how to install it).
    """
    problem = ros_problem(python)
    if problem is not None:
        raise InputError(f"--ros: {problem}")
    run = _RosRun(script, python, limits, submission)
    try:
        run.start_graph(profile=profile, overrides=overrides, time_limit=time_limit)
        run.run_script(args or [], wall_limit)
    finally:
        run.stop()
    return run.result()


class _RosRun:
    """One --ros run: its folders and pipes, the master and the node, the script's box."""

    def __init__(self, script: Path, python: str, limits: Any, submission: Path | None) -> None:
        from turtlesim2d.runtime import sandbox

        self.start = time.monotonic()
        self.script, self.python = script, python
        self.submission = submission or script.parent
        self.limits = limits or sandbox.Limits()
        self.procs: list[tuple[str, subprocess.Popen]] = []
        self.run_dir = Path(tempfile.mkdtemp(prefix="turtlesim2d-ros-"))
        self.out, self.scratch = self.run_dir / "out", self.run_dir / "work"
        for d in (self.out, self.scratch, self.run_dir / "ros_home"):
            d.mkdir()
        self.ports = (free_port(), free_port(), free_port())  # master, node XML-RPC, TCPROS
        self.env = _ros_env(self.ports[0], self.run_dir / "ros_home")
        self.end = os.pipe()  # the script's end-of-code mark (ros_site) to the node
        self.ack = os.pipe()  # its acknowledgements of odometry and clock
        self.stdout, self.stderr = os.pipe(), os.pipe()
        self.unclosed = {*self.end, *self.ack, *self.stdout, *self.stderr}
        self.box: Any = None
        self.keeper: Any = None
        self.capture: OutputCapture | None = None
        self.report: dict[str, Any] = {}
        self.how = "ended"

    def start_graph(self, *, profile: str, overrides: dict[str, Any] | None,
                    time_limit: float | None) -> None:
        """Start the private master and the simulator node; wait until they answer."""
        cfg = {"out": str(self.out), "profile": profile, "overrides": overrides or {},
               "time_limit": time_limit, "end_fd": self.end[0], "ack_fd": self.ack[0],
               "xmlrpc_port": self.ports[1], "tcpros_port": self.ports[2]}
        (self.run_dir / "node.json").write_text(json.dumps(cfg))
        master = _start(["rosmaster", "--core", "-p", str(self.ports[0])], self.env,
                        self.run_dir, self.run_dir / "master")
        self.procs.append(("rosmaster", master))
        _wait_master(self.env["ROS_MASTER_URI"], master)
        with xmlrpc.client.ServerProxy(self.env["ROS_MASTER_URI"]) as proxy:
            proxy.setParam("/turtlesim2d", "/use_sim_time", True)
        node_env = {**self.env, "PYTHONPATH": str(KIT_ROOT), "PYTHONNOUSERSITE": "1"}
        node = _start([self.python, str(Path(__file__).resolve().parent / "rosnode.py"),
                       str(self.run_dir / "node.json")], node_env, self.run_dir,
                      self.run_dir / "node", pass_fds=(self.end[0], self.ack[0]))
        self.procs.append(("simulator node", node))
        _close(self.unclosed, self.end[0], self.ack[0])
        _wait_ready(self.out, node, self.run_dir)

    def script_box(self, args: list[str]) -> Any:
        """Return the script's box: Debian's Python, TCP to the master and the node only."""
        from turtlesim2d.runtime import sandbox

        scratch = self.scratch
        ros_vars = {
            "ROS_MASTER_URI": self.env["ROS_MASTER_URI"], "ROS_IP": "127.0.0.1",
            "ROS_HOME": str(scratch / ".ros"), "ROS_LOG_DIR": str(scratch / ".ros" / "log"),
            "PYTHONPATH": str(ROS_SITE), "PYTHONNOUSERSITE": "1",
            "TURTLESIM2D_END_FD": str(self.end[1]), "TURTLESIM2D_ACK_FD": str(self.ack[1]),
        }
        return sandbox.Box(
            argv=(self.python, str(self.script), *args),
            cwd=str(scratch),
            env=script_env(scratch, ros_vars),
            read=(*sandbox.python_paths(self.python), *ROS_READ, str(ROS_SITE),
                  str(self.submission)),
            write=(str(scratch),),
            tcp_connect=self.ports,
            limits=self.limits,
            fds=(self.end[1], self.ack[1]),
            stdout=self.stdout[1],
            stderr=self.stderr[1],
        )

    def run_script(self, args: list[str], wall_limit: float) -> None:
        """Run the script in its box until it ends (or the wall-clock guard ends it)."""
        from turtlesim2d.runtime import sandbox

        self.box = self.script_box(args)
        self.keeper = keeper = sandbox.start(self.box)
        _close(self.unclosed, self.end[1], self.ack[1], self.stdout[1], self.stderr[1])
        self.capture = OutputCapture(self.stdout[0], self.stderr[0], keep=self.limits.output,
                                     limit=self.limits.output_limit, on_limit=keeper.kill)
        self.unclosed -= {self.stdout[0], self.stderr[0]}
        self.capture.start()
        self.how = _watch_script(keeper, self.out, self.start + wall_limit)
        if self.how == "wall":
            keeper.kill(f"the wall-clock guard ({wall_limit:g} s) stopped it")
        self.report = keeper.wait(timeout=10.0)
        node = dict(self.procs)["simulator node"]
        try:
            node.wait(timeout=30.0)
        except subprocess.TimeoutExpired:
            pass

    def stop(self) -> None:
        """End whatever still runs: the box, the node, the master (in that order)."""
        if self.keeper is not None and self.keeper.report is None:
            self.keeper.kill("the grader stopped")
            self.report = self.keeper.wait(timeout=5.0)
        for name, p in reversed(self.procs):
            first = signal.SIGTERM if name == "rosmaster" else signal.SIGINT
            stop_process_group(p, first=first if p.poll() is None else signal.SIGKILL,
                               wait=2.0 if p.poll() is None else 0.5)
        _close(self.unclosed, *list(self.unclosed))
        if self.capture is not None:
            self.capture.join(timeout=5.0)

    def result(self) -> RawRun:
        """Return what the run produced: the node's record, the box's report, the output."""
        from turtlesim2d.runtime import sandbox

        info = _node_report(self.out)
        csv_text = read_script_file(self.scratch)
        node_err = _read_text(self.run_dir / "node.err")
        remove_scratch(self.run_dir)
        stdout, stderr, both, printed = (self.capture.texts() if self.capture
                                         else ("", "", "", 0))
        rc = self.report.get("exit_code")
        info.update(process_exit_code=rc, process_signal=self.report.get("signal"),
                    stopped=self.report.get("stopped"), leftovers=self.report.get("leftovers"),
                    mode="ros", exit_code=rc)
        if info.get("killed") and not info["stopped"]:
            info["stopped"] = f"grace: {info['killed']}"
        _script_facts(info, stderr, rc)
        pids = {name: p.pid for name, p in self.procs}
        if self.keeper is not None and self.keeper.pid:
            pids["script"] = self.keeper.pid
        extra: dict[str, Any] = {
            "lockstep": info.get("lockstep"), "pids": pids, "port": self.ports[0],
            "run_dir": str(self.run_dir), "keeper": self.report, "ended": self.how,
            "left_running": [name for name, p in self.procs if p.poll() is None],
        }
        if info.get("t_end") is None and node_err.strip():
            extra["notes"] = ["the simulator node failed: " + traceback_tail(node_err, 3)]
        return RawRun(
            mode="ros", info=info, truth=info.pop("truth", None), stdout=stdout,
            stderr=stderr, returncode=rc, script_csv=csv_text,
            wall_time=time.monotonic() - self.start, extra=extra, output=both,
            output_bytes=printed,
            sandbox=sandbox.describe(self.box) if self.box is not None else {},
        )


def _script_facts(info: dict[str, Any], stderr: str, rc: int | None) -> None:
    """Add what the script's stderr says: its exception, its callback errors."""
    if rc not in (0, None):
        exc = _exception_from_stderr(stderr)
        if exc is not None:
            info["exception"] = exc
            info["status"] = "syntax_error" if (
                exc["type"] in ("SyntaxError", "IndentationError", "TabError")
                and not exc["traceback"]
            ) else "exception"
    bad = stderr.count("bad callback:")
    if bad:
        info["callback_errors"] = bad
        k = stderr.find("bad callback:")
        info["callback_error_text"] = stderr[k : k + 2000]


def _close(unclosed: set[int], *fds: int) -> None:
    for fd in fds:
        if fd in unclosed:
            os.close(fd)
            unclosed.discard(fd)


def _read_text(path: Path) -> str:
    try:
        return path.read_bytes()[-20_000:].decode("utf-8", errors="replace")
    except OSError:
        return ""


def _wait_ready(out: Path, node: subprocess.Popen, run_dir: Path) -> None:
    deadline = time.monotonic() + 30.0
    while not (out / "ready").exists():
        if node.poll() is not None:
            raise RuntimeError(
                "the simulator node exited before it was ready:\n"
                + traceback_tail(_read_text(run_dir / "node.err"), 8)
            )
        if time.monotonic() > deadline:
            raise RuntimeError("the simulator node was not ready within 30 s")
        time.sleep(0.01)


def _watch_script(keeper: Any, out: Path, deadline: float) -> str:
    """Tell the node the script's pid once the box has it; wait for the box's end."""
    told = False
    while keeper.report is None:
        left = deadline - time.monotonic()
        if left <= 0:
            return "wall"
        select.select([keeper.fileno()], [], [], min(left, 0.2))
        keeper.read()
        if keeper.pid is not None and not told:
            (out / "script.tmp").write_text(str(keeper.pid))
            os.replace(out / "script.tmp", out / "script.pid")
            told = True
        if keeper.proc.poll() is not None and keeper.report is None:
            keeper.read()
            break
    return "ended"


def _node_report(out: Path) -> dict[str, Any]:
    """Read the node's result.json and truth.npz (the grader's folder: out of the box)."""
    info: dict[str, Any] = {}
    try:
        info = json.loads((out / "result.json").read_text())
    except (OSError, ValueError):
        info = {}
    try:
        import numpy as np

        with np.load(out / "truth.npz") as data:
            info["truth"] = {k: np.array(data[k]) for k in data.files}
    except (OSError, ValueError):
        info["truth"] = None
    return info

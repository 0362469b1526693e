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
from turtlesim2d.runtime.common import diagnose, parse_exception_line, traceback_tail
from turtlesim2d.runtime.runs import KIT_ROOT, RawRun, _tail, collect, stop_process_group

__all__ = ["INSTALL_HINT", "ROS_PYTHON", "free_port", "ros_problem", "run_ros"]

#: Put first on the script's PYTHONPATH: its sitecustomize marks the end of the script's code.
ROS_SITE = Path(__file__).resolve().parent / "ros_site"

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


def _exception_from_stderr(stderr: str, source: str | None) -> dict[str, Any] | None:
    tail = traceback_tail(stderr)
    parsed = parse_exception_line(tail)
    if parsed is None:
        return None
    name, message = parsed
    return {
        "type": name.rsplit(".", 1)[-1],
        "message": message,
        "tail": tail,
        "diagnosis": diagnose(name, message, source, ros=True),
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
) -> RawRun:
    """Run ``script`` once against real ROS 1, the simulator as node ``/gazebo``.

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
    start = time.monotonic()
    procs: list[tuple[str, subprocess.Popen]] = []
    killed_by_guard = None
    with tempfile.TemporaryDirectory(prefix="turtlesim2d-ros-") as tmp:
        tmpdir = Path(tmp)
        out, workdir, ros_home = tmpdir / "out", tmpdir / "work", tmpdir / "ros_home"
        for d in (out, workdir, ros_home):
            d.mkdir()
        port = free_port()
        env = _ros_env(port, ros_home)
        node_env = {**env, "PYTHONPATH": str(KIT_ROOT), "PYTHONNOUSERSITE": "1"}
        # The script's end-of-code marker (ros_site/sitecustomize.py) to the node.
        end_read, end_write = os.pipe()
        # The script's acknowledgements of odometry and clock messages to the node.
        ack_read, ack_write = os.pipe()
        unclosed = {end_read, end_write, ack_read, ack_write}
        cfg = {
            "out": str(out),
            "profile": profile,
            "overrides": overrides or {},
            "time_limit": time_limit,
            "end_fd": end_read,
            "ack_fd": ack_read,
        }
        (tmpdir / "node.json").write_text(json.dumps(cfg))
        script_proc = None
        started = time.time()
        try:
            master = _start(
                ["rosmaster", "--core", "-p", str(port)], env, tmpdir, tmpdir / "master"
            )
            procs.append(("rosmaster", master))
            uri = env["ROS_MASTER_URI"]
            _wait_master(uri, master)
            with xmlrpc.client.ServerProxy(uri) as proxy:
                proxy.setParam("/turtlesim2d", "/use_sim_time", True)
            node_py = Path(__file__).resolve().parent / "rosnode.py"
            node = _start([python, str(node_py), str(tmpdir / "node.json")], node_env, tmpdir,
                          tmpdir / "node", pass_fds=(end_read, ack_read))
            for fd in (end_read, ack_read):
                os.close(fd)
                unclosed.discard(fd)
            procs.append(("simulator node", node))
            deadline = time.monotonic() + 30.0
            while not (out / "ready").exists():
                if node.poll() is not None:
                    raise RuntimeError(
                        "the simulator node exited before it was ready:\n"
                        + traceback_tail(_tail(tmpdir / "node.err"), 8)
                    )
                if time.monotonic() > deadline:
                    raise RuntimeError("the simulator node was not ready within 30 s")
                time.sleep(0.01)
            started = time.time()
            script_env = {**env, "PYTHONPATH": str(ROS_SITE),
                          "TURTLESIM2D_END_FD": str(end_write),
                          "TURTLESIM2D_ACK_FD": str(ack_write)}
            script_proc = _start([python, str(script)], script_env, workdir, tmpdir / "script",
                                 pass_fds=(end_write, ack_write))
            for fd in (end_write, ack_write):
                os.close(fd)
                unclosed.discard(fd)
            procs.append(("script", script_proc))
            (out / "script.tmp").write_text(str(script_proc.pid))
            os.replace(out / "script.tmp", out / "script.pid")
            try:
                script_proc.wait(timeout=wall_limit)
            except subprocess.TimeoutExpired:
                killed_by_guard = f"the wall-clock guard ({wall_limit:g} s) stopped it"
                stop_process_group(script_proc, first=signal.SIGINT, wait=2.0)
            try:
                node.wait(timeout=30.0)
            except subprocess.TimeoutExpired:
                pass
        finally:
            for fd in unclosed:
                os.close(fd)
            for _name, p in reversed(procs):
                first = signal.SIGTERM if _name == "rosmaster" else signal.SIGINT
                if p.poll() is None:
                    stop_process_group(p, first=first, wait=2.0)
                else:
                    stop_process_group(p, first=signal.SIGKILL, wait=0.5)
        left = [name for name, p in procs if p.poll() is None]
        info, truth, csv_text = collect(out, workdir, script, started)
        info = info or {}
        stderr = _tail(tmpdir / "script.err")
        try:
            source = script.read_text(errors="replace")
        except OSError:
            source = None
        rc = None if script_proc is None else script_proc.returncode
        if killed_by_guard or info.get("killed"):
            info["status"] = "killed"
            info["killed"] = killed_by_guard or info.get("killed")
            rc = None
        elif rc is not None and rc != 0:
            exc = _exception_from_stderr(stderr, source)
            if exc is not None:
                info["exception"] = exc
                info["status"] = "syntax_error" if (
                    exc["type"] in ("SyntaxError", "IndentationError", "TabError")
                    and not exc["traceback"]
                ) else "exception"
        info["exit_code"] = rc
        bad = stderr.count("bad callback:")
        if bad:
            info["callback_errors"] = bad
            k = stderr.find("bad callback:")
            info["callback_error_text"] = stderr[k : k + 2000]
        node_err = _tail(tmpdir / "node.err")
        extra: dict[str, Any] = {
            "lockstep": info.get("lockstep"),
            "left_running": left,
            "pids": {name: p.pid for name, p in procs},
            "port": port,
            "run_dir": str(tmpdir),
        }
        if info.get("status") is None and node_err.strip():
            extra["notes"] = ["the simulator node failed: " + traceback_tail(node_err, 3)]
        return RawRun(
            mode="ros",
            info=info,
            truth=truth,
            stdout=_tail(tmpdir / "script.out"),
            stderr=stderr,
            returncode=rc,
            script_csv=csv_text,
            wall_time=time.monotonic() - start,
            extra=extra,
        )

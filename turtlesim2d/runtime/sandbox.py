"""What a graded script's process may do: the whole box, in one file.

The grader describes a box (:class:`Box`: what to run, the folders it may read, the one it
may write, the TCP ports it may reach, its :class:`Limits`) and :func:`start` runs this
file as the *keeper*: a small trusted process, outside the box, that starts the script's
process, confines it before any of the script's code runs, watches it, and when it ends
makes sure that everything it started has ended too. The keeper uses only the standard
library, ``landlockpy`` and ``pyseccomp``, so that it starts fast and runs on any Python.

What the box is made of, as strong as the operating system allows (:func:`capabilities`
says what this machine offers; :func:`describe` says what a box gets, and names every
protection that could not be had):

- Linux, Landlock (kernel 5.13+): the script may read the Python installation, the kit's
  script side and its own submission folder, write only its scratch folder; TCP (ABI 4+)
  only to the given ports; no signals or abstract UNIX sockets outside the box (ABI 6+).
- Linux, user + PID + network + IPC namespaces where the kernel lets an unprivileged
  process have them: no network at all, no process outside the box visible or reachable,
  and the box's first process is the namespace's init, so that every descendant dies with
  it. Without them the keeper is a child sub-reaper and sweeps what the script left.
- Linux, seccomp (libseccomp): no new sockets in-process (TCP stream sockets only, under
  ``--ros``), no io_uring, ptrace, process_vm_*, keyrings, bpf, perf or new namespaces.
- Everywhere: resource limits (memory, CPU, file size, open files, no core files), a new
  session without a terminal, limits on processes at once and on the scratch folder's size
  kept by the keeper, and the output and wall-clock limits kept by the grader.
"""

from __future__ import annotations

import atexit
import ctypes
import errno
import json
import os
import platform
import resource
import select
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

__all__ = [
    "Box",
    "GiB",
    "Keeper",
    "Limits",
    "MiB",
    "capabilities",
    "describe",
    "python_paths",
    "start",
]

MiB = 1 << 20
GiB = 1 << 30

#: Wall-clock seconds a graded run may take, whatever the script does (the default guard).
WALL_LIMIT = 120.0

#: Exit status of a box that could not be made (the script did not run), and what it says.
EXIT_REFUSED = 126
REFUSED = "turtlesim2d sandbox: cannot confine the script:"

#: How often the keeper looks at the box's processes and scratch folder (s).
WATCH_PERIOD = 0.02
#: How often it measures the scratch folder (s): a walk of the tree.
DISK_PERIOD = 0.05


@dataclass(frozen=True)
class Limits:
    """What a box may use. Every number can be changed (``turtlesim2d grade --memory ...``).

    Attributes
    ----------
    memory : int
        Address space of each process (bytes; ``RLIMIT_AS``). Default 2 GiB.
    cpu : float
        CPU time of each process (s; ``RLIMIT_CPU``, then SIGXCPU). Default 300 s.
    file_size : int
        Largest file the script may write (bytes; ``RLIMIT_FSIZE``). Default 64 MiB.
    disk : int
        Everything in the scratch folder together (bytes), measured by the keeper.
        Default 256 MiB.
    output : int
        Output of the script kept for the report (bytes, stdout and stderr each; the first
        and the last part). Default 1 MiB.
    output_limit : int
        Output after which the script is stopped (bytes, both streams). Default 64 MiB.
    processes : int
        Processes of the box at once (the script's own included). Default 64.
    open_files : int
        Open files of each process (``RLIMIT_NOFILE``). Default 256.
    """

    memory: int = 2 * GiB
    cpu: float = 300.0
    file_size: int = 64 * MiB
    disk: int = 256 * MiB
    output: int = 1 * MiB
    output_limit: int = 64 * MiB
    processes: int = 64
    open_files: int = 256

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if not (isinstance(value, int | float) and value > 0 and value == value):
                raise ValueError(f"limit {name} must be a positive number, got {value!r}")
            if value == float("inf"):
                raise ValueError(f"limit {name} must be finite, got {value!r}")
        if self.processes < 2:
            raise ValueError("limit processes must be at least 2 (the box's init and script)")


@dataclass(frozen=True)
class Box:
    """One confined run: what to execute and what it may touch.

    Attributes
    ----------
    argv : tuple of str
        The program and its arguments (run with ``execve``; ``argv[0]`` is a path).
    cwd : str
        Its working folder (inside ``write``).
    env : dict of str to str
        Its whole environment.
    read : tuple of str
        Folders and files it may read (and execute from).
    write : tuple of str
        Folders it may read, write, create and delete in: its scratch folder.
    tcp_connect : tuple of int or None
        None: no network at all. Otherwise the TCP ports (on loopback, for ``--ros``) it may
        connect to; it may then also bind ephemeral ports for its own servers.
    limits : Limits
        What it may use.
    fds : tuple of int
        Open descriptors of the caller it keeps, at the same numbers (the grading channel).
    stdout : int
        Descriptor of the caller that becomes its standard output.
    stderr : int
        Descriptor that becomes its standard error.
    cpus : tuple of int or None
        CPUs it may run on (Linux; None: any). The grader pins a box to the CPU its own
        serving thread runs on: the two take turns, and a wake-up on the same CPU costs
        a fraction of one across CPUs.
    python_main : tuple of str or None
        ``(file.py, arg, ...)``: when ``argv`` runs this very Python, the keeper runs that
        file in its own, already started interpreter instead of a new one (no exec), after
        the same confinement. The warm keeper (:func:`start`) has numpy and the stand-ins
        imported already, so a graded script starts in milliseconds.
    """

    argv: tuple[str, ...]
    cwd: str
    env: dict[str, str]
    read: tuple[str, ...]
    write: tuple[str, ...]
    tcp_connect: tuple[int, ...] | None = None
    limits: Limits = field(default_factory=Limits)
    fds: tuple[int, ...] = ()
    stdout: int = 1
    stderr: int = 2
    cpus: tuple[int, ...] | None = None
    python_main: tuple[str, ...] | None = None


# -- what this machine offers ---------------------------------------------------------
def _landlock_abi() -> int:
    try:
        import landlockpy
    except ImportError:
        return -1
    try:
        return int(landlockpy.abi_version())
    except Exception:
        return 0


def _seccomp_problem() -> str | None:
    if sys.platform != "linux":
        return "seccomp is Linux's"
    try:
        import pyseccomp

        pyseccomp.system_arch()
    except ImportError:
        return "the pyseccomp package is not installed (pip install pyseccomp)"
    except Exception as exc:  # libseccomp.so.2 missing
        return f"libseccomp cannot be loaded ({exc}); install libseccomp2"
    return None


_CLONE_NEWNS = 0x00020000
_CLONE_NEWIPC = 0x08000000
_CLONE_NEWUSER = 0x10000000
_CLONE_NEWPID = 0x20000000
_CLONE_NEWNET = 0x40000000
_NAMESPACES = _CLONE_NEWUSER | _CLONE_NEWPID | _CLONE_NEWNET | _CLONE_NEWIPC


def _libc() -> Any:
    return ctypes.CDLL(None, use_errno=True)


def _unshare(flags: int) -> None:
    if _libc().unshare(ctypes.c_int(flags)) != 0:
        err = ctypes.get_errno()
        raise OSError(err, f"unshare: {os.strerror(err)}")


def _map_ids(uid: int, gid: int) -> None:
    """Map the caller's uid and gid (read before ``unshare``) into its new user namespace.

    Root becomes nobody inside, so that the script holds no capability even there.
    """
    inner_uid = 65534 if uid == 0 else uid
    inner_gid = 65534 if gid == 0 else gid
    with open("/proc/self/setgroups", "w") as fh:
        fh.write("deny")
    with open("/proc/self/uid_map", "w") as fh:
        fh.write(f"{inner_uid} {uid} 1")
    with open("/proc/self/gid_map", "w") as fh:
        fh.write(f"{inner_gid} {gid} 1")


def _namespaces_problem() -> str | None:
    if sys.platform != "linux":
        return f"namespaces are Linux's ({platform.system()} has none)"
    pid = os.fork()
    if pid == 0:  # try exactly what a box does, in a child that then exits
        code = 0
        try:
            uid, gid = os.getuid(), os.getgid()
            _unshare(_NAMESPACES)
            _map_ids(uid, gid)
        except OSError as exc:
            code = 10 + (exc.errno or 0) % 100
        os._exit(code)
    _, status = os.waitpid(pid, 0)
    code = os.waitstatus_to_exitcode(status)
    if code == 0:
        return None
    err = code - 10
    hint = ""
    restricted = Path("/proc/sys/kernel/apparmor_restrict_unprivileged_userns")
    try:
        if restricted.read_text().strip() == "1":
            hint = " (kernel.apparmor_restrict_unprivileged_userns=1, as on Ubuntu 23.10+)"
    except OSError:
        pass
    return f"unprivileged user namespaces are not permitted: {os.strerror(err)}{hint}"


@lru_cache(maxsize=1)
def capabilities() -> dict[str, Any]:
    """Return what confinement this machine offers, measured once per process.

    Returns
    -------
    dict
        ``os`` (system and release), ``landlock_abi`` (0: none; -1: landlockpy missing),
        ``namespaces`` (None if user + PID + network namespaces work, else why not),
        ``seccomp`` (None if it works, else why not), ``root`` (the grader runs as root).

    Examples
    --------
    >>> caps = capabilities()
    >>> sorted(caps)
    ['landlock_abi', 'namespaces', 'os', 'root', 'seccomp']
    """
    return {
        "os": f"{platform.system()} {platform.release()}",
        "landlock_abi": _landlock_abi() if sys.platform == "linux" else 0,
        "namespaces": _namespaces_problem(),
        "seccomp": _seccomp_problem(),
        "root": hasattr(os, "geteuid") and os.geteuid() == 0,
    }


def python_paths(python: str = sys.executable) -> list[str]:
    """Return the folders a Python interpreter reads to start and import its packages.

    Parameters
    ----------
    python : str
        The interpreter (default: this one).

    Returns
    -------
    list of str
        Its ``sys.prefix`` and ``sys.base_prefix`` (the standard library, the venv's
        site-packages), and the system's library folders.
    """
    if python == sys.executable:
        prefixes = {sys.prefix, sys.base_prefix, sys.exec_prefix}
    else:
        out = subprocess.run(
            [python, "-I", "-c", "import sys; print(sys.prefix); print(sys.base_prefix)"],
            capture_output=True, text=True, timeout=30, check=True,
        )
        prefixes = set(out.stdout.split())
    system = ["/usr", "/lib", "/lib64", "/bin", "/sbin", "/etc/ld.so.cache", "/etc/localtime",
              "/etc/alternatives", "/sys/devices/system/cpu"]
    paths = sorted(prefixes) + [p for p in system if os.path.exists(p)]
    return list(dict.fromkeys(paths))


# -- what a box gets ---------------------------------------------------------------------
def describe(box: Box) -> dict[str, Any]:
    """Return what confines ``box`` on this machine, for the verdict's ``sandbox`` object.

    Parameters
    ----------
    box : Box
        The box.

    Returns
    -------
    dict
        ``os``, one entry per protection (``filesystem``, ``network``, ``processes``,
        ``signals``, ``syscalls``, ``memory``, ``cpu``, ``file_size``, ``disk``,
        ``output``, ``open_files``), each naming what provides it, and ``missing``: the
        protections that could not be had here, each with the reason.
    """
    caps = capabilities()
    abi = caps["landlock_abi"]
    ns = caps["namespaces"] is None
    sc = caps["seccomp"] is None
    lim = box.limits
    missing: list[str] = []
    linux = sys.platform == "linux"
    if abi > 0:
        fs = {"by": f"Landlock ABI {abi}", "read": list(box.read), "write": list(box.write)}
    else:
        why = ("landlockpy is not installed" if abi < 0 else
               "the kernel has no Landlock (Linux 5.13+, lsm=landlock)" if linux else
               f"Landlock is Linux's; {platform.system()} has no unprivileged equivalent here")
        fs = {"by": None, "read": "everything the grader may read",
              "write": "everything the grader may write"}
        missing.append(f"filesystem confinement: {why}")
    if box.tcp_connect is None:
        by = [x for x, ok in (("network namespace", ns), (f"Landlock ABI {abi} TCP", abi >= 4),
                              ("seccomp: no socket()", sc)) if ok]
        net = {"by": by, "allowed": "none"}
        if not by:
            missing.append("network confinement: no namespace, Landlock TCP (ABI 4) or seccomp")
    else:
        by = [x for x, ok in ((f"Landlock ABI {abi} TCP", abi >= 4),
                              ("seccomp: TCP sockets only", sc)) if ok]
        net = {"by": by, "allowed": f"TCP to ports {list(box.tcp_connect)} (ROS)"}
        if abi < 4:
            missing.append("network confinement under --ros: Landlock ABI 4 (Linux 6.7) needed")
        if abi < 10:
            net["note"] = "UDP is not restricted by Landlock before ABI 10 (seccomp denies it)"
    if ns:
        procs = {"by": "PID namespace (its init takes every descendant with it)",
                 "limit": lim.processes}
        sig = {"by": ["PID namespace"] + ([f"Landlock ABI {abi} signal scope"] if abi >= 6
                                          else [])}
    else:
        procs = {"by": "the keeper: child sub-reaper, sweep of its descendants" if linux else
                 "the keeper: process group and session", "limit": lim.processes}
        sig = {"by": [f"Landlock ABI {abi} signal scope"] if abi >= 6 else []}
        missing.append(f"user, PID and network namespaces: {caps['namespaces']}")
        if not sig["by"]:
            missing.append("signal isolation: the script could signal the grader's processes "
                           "(needs a PID namespace or Landlock ABI 6)")
    sys_ = {"by": "seccomp (libseccomp)" if sc else None}
    if not sc:
        missing.append(f"system call filter: {caps['seccomp']}")
    mem_by = "RLIMIT_AS" if linux else "RLIMIT_AS (not enforced by macOS)"
    if not linux:
        missing.append("memory limit: macOS does not enforce RLIMIT_AS")
    return {
        "os": caps["os"],
        "user": "root, mapped to nobody in its user namespace" if caps["root"] and ns else
        ("root (no user namespace)" if caps["root"] else "the grader's own (unprivileged)"),
        "filesystem": fs,
        "network": net,
        "processes": procs,
        "signals": sig,
        "syscalls": sys_,
        "memory": {"by": mem_by, "bytes": lim.memory},
        "cpu": {"by": "RLIMIT_CPU", "seconds": lim.cpu},
        "file_size": {"by": "RLIMIT_FSIZE", "bytes": lim.file_size},
        "disk": {"by": "the keeper measures the scratch folder", "bytes": lim.disk},
        "output": {"by": "the grader", "kept_bytes": lim.output, "limit_bytes": lim.output_limit},
        "open_files": {"by": "RLIMIT_NOFILE", "count": lim.open_files},
        "terminal": "none (a new session; stdin is /dev/null)",
        "missing": missing,
    }


# -- the grader's handle on a keeper -------------------------------------------------------
class Keeper:
    """A running box, as the grader holds it: the keeper's reports and its control line.

    Parameters
    ----------
    report_fd : int
        Read end of the keeper's reports (JSON lines).
    control_fd : int
        Write end of its control line (``kill REASON``).
    keeper_pid : int
        The keeper's process.
    proc : subprocess.Popen, optional
        The keeper, when it is the grader's own child (a cold start).
    """

    def __init__(self, report_fd: int, control_fd: int, keeper_pid: int,
                 proc: subprocess.Popen | None = None) -> None:
        self.report_fd = report_fd
        self.control_fd = control_fd
        self.keeper_pid = keeper_pid
        self.proc = proc
        self.pid: int | None = None  # the script's process, as the grader's system sees it
        self.report: dict[str, Any] | None = None
        self.closed = False
        self._buf = b""

    def fileno(self) -> int:
        """Return the descriptor on which the keeper reports (for ``select``)."""
        return self.report_fd

    def read(self) -> None:
        """Read what the keeper has reported (without blocking for more)."""
        while not self.closed and select.select([self.report_fd], [], [], 0)[0]:
            data = os.read(self.report_fd, 65536)
            if not data:
                self.closed = True
                break
            self._buf += data
        *lines, self._buf = self._buf.split(b"\n")
        for line in lines:
            msg = json.loads(line)
            if msg.get("event") == "started":
                self.pid = int(msg["pid"])
            elif msg.get("event") == "ended":
                self.report = msg

    def kill(self, reason: str) -> None:
        """Tell the keeper to end the box now.

        Parameters
        ----------
        reason : str
            Why, as the keeper reports it in ``stopped`` (``"output_limit: ..."``...).
        """
        try:
            os.write(self.control_fd, f"kill {reason}\n".encode())
        except OSError:
            pass

    def wait(self, timeout: float = 10.0) -> dict[str, Any]:
        """Wait for the box to end; return the keeper's report.

        Parameters
        ----------
        timeout : float
            Wall seconds to wait before the keeper itself is killed.

        Returns
        -------
        dict
            ``exit_code`` (or None), ``signal`` (or None), ``stopped`` (why the keeper
            stopped the box, or None), ``leftovers`` (processes swept after the script's
            end), ``peak_processes``, ``peak_disk``.
        """
        deadline = time.monotonic() + timeout
        while self.report is None and not self.closed:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            select.select([self.report_fd], [], [], min(left, 0.1))
            self.read()
        if self.report is None:  # the keeper died or hung: its box dies with it
            try:
                os.kill(self.keeper_pid, signal.SIGKILL)
            except OSError:
                pass
            self.report = {"event": "ended", "exit_code": None, "signal": None,
                           "stopped": "the keeper did not report", "leftovers": None}
        for fd in (self.report_fd, self.control_fd):
            try:
                os.close(fd)
            except OSError:
                pass
        if self.proc is not None:
            self.proc.wait()
        return self.report


def _policy(box: Box) -> dict[str, Any]:
    policy = asdict(box)  # the limits too: asdict recurses into them
    policy["caps"] = capabilities()
    return policy


def start(box: Box, *, warm: bool = True) -> Keeper:
    """Start the keeper of ``box``: it starts the script's process, confined.

    Parameters
    ----------
    box : Box
        What to run and what it may touch.
    warm : bool
        Use the warm keeper of this grader process (a fork server started on first use,
        with numpy and the stand-ins imported) when ``box`` can run in it (its
        ``python_main``); else, or if it cannot be had, a keeper of its own (a new Python).

    Returns
    -------
    Keeper
        The handle: :meth:`Keeper.read` learns the script's pid, :meth:`Keeper.wait` its end.
    """
    if warm and box.python_main is not None and box.argv[0] == sys.executable:
        server = _warm_server()
        if server is not None:
            try:
                return server.start(box)
            except OSError:
                _drop_warm_server(server)
    return _start_cold(box)


def _start_cold(box: Box) -> Keeper:
    policy = _policy(box)
    # The keeper's own 0, 1 and 2 are its control line, its reports and the grader's
    # stderr: the script's standard streams travel at other numbers.
    dups = []
    for key in ("stdout", "stderr"):
        if policy[key] < 3:
            dups.append(os.dup(policy[key]))
            policy[key] = dups[-1]
    policy["fd_pairs"] = [[fd, fd] for fd in box.fds]
    try:
        keep = tuple(dict.fromkeys((*box.fds, policy["stdout"], policy["stderr"])))
        proc = subprocess.Popen(
            [sys.executable, "-I", "-u", str(Path(__file__).resolve()), json.dumps(policy)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=None,
            pass_fds=keep, close_fds=True,
        )
    finally:
        for fd in dups:
            os.close(fd)
    report_fd, control_fd = os.dup(proc.stdout.fileno()), os.dup(proc.stdin.fileno())
    proc.stdout.close()
    proc.stdin.close()
    return Keeper(report_fd, control_fd, proc.pid, proc)


class _WarmServer:
    """The grader's handle on its warm keeper: a fork server, one per grader process."""

    def __init__(self, preload: tuple[str, ...], paths: tuple[str, ...]) -> None:
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        cfg = {"fd": theirs.fileno(), "preload": list(preload), "paths": list(paths),
               "env": WARM_ENV}
        self.proc = subprocess.Popen(
            [sys.executable, "-I", "-u", str(Path(__file__).resolve()), "--serve",
             json.dumps(cfg)],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=None,
            pass_fds=(theirs.fileno(),), close_fds=True,
        )
        theirs.close()
        self.sock = ours
        self.lock = threading.Lock()
        ours.settimeout(60.0)
        hello = ours.recv(65536)
        if not hello.startswith(b"ready "):
            raise OSError(f"the warm keeper did not start ({hello[:200]!r})")
        self.loaded = json.loads(hello[6:])

    def start(self, box: Box) -> Keeper:
        policy = _policy(box)
        report_r, report_w = os.pipe()
        control_r, control_w = os.pipe()
        fds = [report_w, control_r, box.stdout, box.stderr, *box.fds]
        try:
            with self.lock:
                socket.send_fds(self.sock, [json.dumps(policy).encode()], fds)
                answer = self.sock.recv(64)
        finally:
            os.close(report_w)
            os.close(control_r)
        if not answer.startswith(b"forked "):
            os.close(report_r)
            os.close(control_w)
            raise OSError(f"the warm keeper refused the box ({answer!r})")
        return Keeper(report_r, control_w, int(answer.split()[1]))

    def close(self) -> None:
        self.sock.close()  # the server ends at the end of its line
        try:
            self.proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()


#: What a warm keeper imports once for all its boxes (their scripts import them anyway).
WARM_PRELOAD = ("numpy", "rospy", "tf", "tf.transformations", "genpy", "std_msgs.msg",
                "geometry_msgs.msg", "nav_msgs.msg", "rosgraph_msgs.msg", "_turtlesim2d_link")
#: The warm keeper's environment while it imports them (each box gets its own).
WARM_ENV = {"PATH": "/usr/bin:/bin", "LANG": "C.UTF-8", "OPENBLAS_NUM_THREADS": "1",
            "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
_WARM: dict[str, Any] = {}
_WARM_LOCK = threading.Lock()


def _warm_server() -> _WarmServer | None:
    with _WARM_LOCK:
        server = _WARM.get("server")
        if server is not None and server.proc.poll() is None:
            return server
        if _WARM.get("failed", 0) >= 3:
            return None
        try:
            server = _WarmServer(WARM_PRELOAD, (str(Path(__file__).resolve().parent
                                                    / "script_side"),))
        except (OSError, ValueError) as exc:
            _WARM["failed"] = _WARM.get("failed", 0) + 1
            _WARM["why"] = str(exc)
            return None
        _WARM["server"] = server
        atexit.register(server.close)
        return server


def _drop_warm_server(server: _WarmServer) -> None:
    with _WARM_LOCK:
        if _WARM.get("server") is server:
            del _WARM["server"]
    server.close()


# == the keeper (this file run as a program) ==============================================
def _report(fd: int, msg: dict[str, Any]) -> None:
    os.write(fd, (json.dumps(msg) + "\n").encode())


def _set_limits(lim: dict[str, Any]) -> None:
    def cap(which: int, value: int) -> None:
        _soft, hard = resource.getrlimit(which)
        top = value if hard == resource.RLIM_INFINITY else min(value, hard)
        resource.setrlimit(which, (top, top))

    cap(resource.RLIMIT_AS, int(lim["memory"]))
    cpu = int(lim["cpu"] + 0.999)
    _soft, hard = resource.getrlimit(resource.RLIMIT_CPU)
    resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 5 if hard == resource.RLIM_INFINITY
                                             else min(cpu + 5, hard)))
    cap(resource.RLIMIT_FSIZE, int(lim["file_size"]))
    cap(resource.RLIMIT_NOFILE, int(lim["open_files"]))
    cap(resource.RLIMIT_CORE, 0)


def _die_with_parent() -> None:
    if sys.platform == "linux":
        _libc().prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG


_FILE_RIGHTS_NAMES = ("EXECUTE", "WRITE_FILE", "READ_FILE", "TRUNCATE", "IOCTL_DEV")


def _landlock(box: dict[str, Any]) -> None:
    import landlockpy
    from landlockpy import AccessFS, AccessNet, Ruleset, Scope

    file_rights = AccessFS.NONE
    for name in _FILE_RIGHTS_NAMES:
        file_rights |= getattr(AccessFS, name, AccessFS.NONE)
    read = AccessFS.READ_FILE | AccessFS.READ_DIR | AccessFS.EXECUTE
    write = ~(AccessFS.MAKE_CHAR | AccessFS.MAKE_BLOCK) & landlockpy.fs_for_abi(
        landlockpy.abi_version())
    with Ruleset(scoped=Scope.ABSTRACT_UNIX_SOCKET | Scope.SIGNAL) as rules:
        def allow(path: str, rights: AccessFS) -> None:
            if not os.path.exists(path):
                return
            if not os.path.isdir(path):
                rights &= file_rights
            rules.allow_path(path, rights)

        for path in box["read"]:
            allow(path, read)
        for path in box["write"]:
            allow(path, write)
        allow("/dev/null", AccessFS.READ_FILE | AccessFS.WRITE_FILE | AccessFS.TRUNCATE)
        for dev in ("/dev/urandom", "/dev/random", "/dev/zero"):
            allow(dev, AccessFS.READ_FILE)
        if box["tcp_connect"] is not None:
            for port in box["tcp_connect"]:
                rules.allow_port(int(port), AccessNet.CONNECT_TCP)
            rules.allow_port(0, AccessNet.BIND_TCP)  # its own servers, on ephemeral ports
        rules.restrict()


_DENIED_CALLS = ("io_uring_setup", "io_uring_enter", "io_uring_register", "ptrace",
                 "process_vm_readv", "process_vm_writev", "keyctl", "add_key", "request_key",
                 "bpf", "perf_event_open", "userfaultfd", "unshare", "setns", "mount",
                 "umount2", "pivot_root", "chroot", "open_by_handle_at", "kexec_load")


def _seccomp(box: dict[str, Any]) -> None:
    import pyseccomp as sc

    rules = sc.SyscallFilter(sc.ALLOW)
    for call in _DENIED_CALLS:
        try:
            rules.add_rule(sc.ERRNO(errno.EPERM), call)
        except Exception:  # a call this architecture does not have
            continue
    if box["tcp_connect"] is None:
        rules.add_rule(sc.ERRNO(errno.EACCES), "socket")
    else:
        rules.add_rule(sc.ERRNO(errno.EACCES), "socket", sc.Arg(0, sc.NE, socket.AF_INET))
        rules.add_rule(sc.ERRNO(errno.EACCES), "socket", sc.Arg(0, sc.EQ, socket.AF_INET),
                       sc.Arg(1, sc.MASKED_EQ, 0xF, socket.SOCK_DGRAM))
    rules.load()


def _exec(box: dict[str, Any]) -> None:
    try:
        os.chdir(box["cwd"])
        if box.get("python_main") and box["argv"][0] == sys.executable:
            _run_python_main(box)
        os.execve(box["argv"][0], box["argv"], box["env"])
    except BaseException as exc:
        _refuse(exc)


def _run_python_main(box: dict[str, Any]) -> None:
    """Run the box's Python file in this interpreter (never returns), as a new one would."""
    import random
    import runpy

    os.environ.clear()
    os.environ.update(box["env"])
    main, *args = box["python_main"]
    sys.argv = [main, *args]
    sys.dont_write_bytecode = True
    random.seed()  # unseeded randomness stays as random as in a new Python
    if "numpy" in sys.modules:
        sys.modules["numpy"].random.seed()
    code = 0
    try:
        runpy.run_path(main, run_name="__main__")
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except BaseException:
        import traceback

        traceback.print_exc()
        code = 1
    try:
        atexit._run_exitfuncs()
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:
                pass
        os._exit(code & 0xFF)


def _confine_and_exec(box: dict[str, Any], caps: dict[str, Any], tell: int) -> None:
    """In the keeper's child: confine, then run the script (never returns).

    ``tell`` is a pipe to the keeper: ``"exec PID"`` (this process becomes the script) or
    ``"init PID"`` (the script is that namespace init's child). If the box cannot be made,
    the script is not run: the child says why and exits 126.
    """
    try:
        in_namespace = _confine(box, caps, tell)
    except BaseException as exc:
        _refuse(exc)
    if not in_namespace:
        os.write(tell, f"exec {os.getpid()}".encode())
        os.close(tell)
        _exec(box)
    # The namespace's first process is its init: a small waiter, whose end ends every
    # process of the namespace. The script is its child, an ordinary process (signals reach
    # it as anywhere, which they would not reach an init).
    rd, wr = os.pipe()
    init = os.fork()
    if init == 0:
        os.close(rd)
        os.close(tell)
        _init(box, wr)
    os.close(wr)
    os.read(rd, 1)  # the script's process is made
    os.write(tell, f"init {init}".encode())
    os.close(tell)
    said = b""
    while chunk := os.read(rd, 64):
        said += chunk
    os.waitpid(init, 0)
    status = int(said) if said.strip().lstrip(b"-").isdigit() else 0x7F00
    if os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        if sig not in (signal.SIGKILL, signal.SIGSTOP):
            signal.signal(sig, signal.SIG_DFL)
        os.kill(os.getpid(), sig)
    os._exit(os.waitstatus_to_exitcode(status) & 0xFF)


def _init(box: dict[str, Any], tell: int) -> None:
    """Be the namespace's init: run the script, reap its orphans, pass on its status."""
    _die_with_parent()
    pid = os.fork()
    if pid == 0:
        os.close(tell)
        _die_with_parent()
        _exec(box)
    os.write(tell, b"F")
    status = 0
    while True:
        try:
            done, st = os.waitpid(-1, 0)
        except ChildProcessError:
            break
        if done == pid:
            status = st
            break
    os.write(tell, str(status).encode())
    os._exit(0)  # and with it every process of the namespace


def _confine(box: dict[str, Any], caps: dict[str, Any], tell: int) -> bool:
    """Make the box around this process; return whether it is in its own namespaces."""
    # Load the libraries first: finding them runs ldconfig in a child process, which must
    # not be the new PID namespace's init (its exit would end the namespace); and once
    # confined, this Python may not be able to read its own library any more.
    if caps["landlock_abi"] > 0:
        import landlockpy

        landlockpy.abi_version()
    if caps["seccomp"] is None:
        import pyseccomp

        pyseccomp.system_arch()
    os.setsid()  # no terminal: nothing typed into the grader's shell
    _die_with_parent()
    _arrange_fds(box, tell)
    _set_limits(box["limits"])
    if box.get("cpus") and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, set(box["cpus"]))
    in_namespace = caps["namespaces"] is None
    if in_namespace:  # under --ros the box shares the loopback with the master
        uid, gid = os.getuid(), os.getgid()
        _unshare(_NAMESPACES if box["tcp_connect"] is None else _NAMESPACES & ~_CLONE_NEWNET)
        _map_ids(uid, gid)
    if caps["landlock_abi"] > 0:
        _landlock(box)
    if caps["seccomp"] is None:
        _seccomp(box)
    return in_namespace


def _arrange_fds(box: dict[str, Any], tell: int) -> None:
    """Give the box its descriptors at their numbers (stdin /dev/null); close all others."""
    moved = [(os.dup(int(src)), int(dst)) for src, dst in box["fd_pairs"]]  # no clashes
    out, err = os.dup(int(box["stdout"])), os.dup(int(box["stderr"]))
    null = os.open("/dev/null", os.O_RDONLY)
    for src, dst in ((null, 0), (out, 1), (err, 2), *moved):
        os.dup2(src, dst)
    keep = {0, 1, 2, *(dst for _, dst in moved)}
    for fd in keep - {0, 1, 2}:
        os.set_inheritable(fd, True)
    for fd in _open_fds():
        if fd not in keep and fd != tell:  # tell: not inheritable, gone at exec
            try:
                os.close(fd)
            except OSError:
                pass


def _refuse(exc: BaseException) -> None:
    """Say that the box could not be made, and end: the script never runs unconfined."""
    try:
        tb = exc.__traceback__
        while tb is not None and tb.tb_next is not None:
            tb = tb.tb_next
        at = (f" ({Path(tb.tb_frame.f_code.co_filename).name} line {tb.tb_lineno})"
              if tb is not None else "")
        os.write(2, f"{REFUSED} {exc!r}{at}\n".encode())
    finally:
        os._exit(EXIT_REFUSED)


def _open_fds() -> list[int]:
    try:
        return [int(fd) for fd in os.listdir("/proc/self/fd" if sys.platform == "linux"
                                             else "/dev/fd")]
    except OSError:
        return list(range(3, 256))


def _children(pid: int) -> list[int]:
    """Return the child processes of ``pid`` (Linux: /proc; elsewhere: ps)."""
    if sys.platform == "linux":
        kids: list[int] = []
        try:
            tasks = os.listdir(f"/proc/{pid}/task")
        except OSError:
            return kids
        for tid in tasks:
            try:
                with open(f"/proc/{pid}/task/{tid}/children") as fh:
                    kids.extend(int(k) for k in fh.read().split())
            except OSError:
                continue
        return kids
    try:
        out = subprocess.run(["ps", "-A", "-o", "pid=,ppid="], capture_output=True,
                             text=True, timeout=5).stdout
    except (OSError, subprocess.TimeoutExpired):
        return []
    return [int(a) for a, b in (ln.split() for ln in out.splitlines() if ln.strip())
            if int(b) == pid]


def _descendants(pid: int) -> list[int]:
    found, todo = [], [pid]
    while todo:
        kids = _children(todo.pop())
        found.extend(kids)
        todo.extend(kids)
    return found


def _disk_usage(root: str, limit_entries: int = 100_000) -> tuple[int, int]:
    """Return (bytes, entries) under ``root``, without following links."""
    total = entries = 0
    todo = [root]
    while todo and entries < limit_entries:
        try:
            with os.scandir(todo.pop()) as it:
                for entry in it:
                    entries += 1
                    try:
                        st = entry.stat(follow_symlinks=False)
                    except OSError:
                        continue
                    total += max(st.st_size, getattr(st, "st_blocks", 0) * 512)
                    if entry.is_dir(follow_symlinks=False):
                        todo.append(entry.path)
        except OSError:
            continue
    return total, entries


def _kill_tree(root: int, *, include_root: bool = True) -> int:
    """Stop, then kill ``root``'s descendants (and ``root``): a fork bomb included."""
    killed: set[int] = set()
    for _ in range(100):
        tree = ([root] if include_root else []) + _descendants(root)
        alive = [p for p in tree if _alive(p)]
        if not alive:
            break
        for p in alive:
            for sig in (signal.SIGSTOP, signal.SIGKILL):
                try:
                    os.kill(p, sig)
                except (ProcessLookupError, PermissionError):
                    pass
            killed.add(p)
        _reap()
        time.sleep(0.002)
    return len(killed)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    if sys.platform == "linux":
        try:
            with open(f"/proc/{pid}/stat", "rb") as fh:
                stat = fh.read()
            return stat[stat.rfind(b")") + 2 : stat.rfind(b")") + 3] not in (b"Z", b"X")
        except OSError:
            return False
    return True


#: Exit statuses the keeper has reaped, by pid.
_REAPED: dict[int, int] = {}


def _reap() -> None:
    while True:
        try:
            pid, status = os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:
            return
        if pid == 0:
            return
        _REAPED[pid] = status


def _script_pid(told_r: int, told_w: int, child: int) -> int:
    """Return the pid of the process that runs the script, as the child tells it."""
    os.close(told_w)
    said = b""
    while select.select([told_r], [], [], 5.0)[0]:
        chunk = os.read(told_r, 32)
        if not chunk:
            break
        said += chunk
    os.close(told_r)
    how, _, number = said.decode(errors="replace").partition(" ")
    if not number.isdigit():
        return child
    if how == "init":  # the script is the namespace init's only child
        kids = _children(int(number))
        return kids[0] if kids else int(number)
    return int(number)


def _keeper(policy: dict[str, Any]) -> int:
    """Run one box: start its process confined, watch it, sweep what it leaves."""
    _REAPED.clear()  # a warm keeper's fork: the server's reaped children are not ours
    caps = policy["caps"]
    if sys.platform == "linux":
        _libc().prctl(36, 1, 0, 0, 0)  # PR_SET_CHILD_SUBREAPER: orphans come to the keeper
        _die_with_parent()
    lim = policy["limits"]
    told_r, told_w = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(told_r)
        _confine_and_exec(policy, caps, told_w)
    for fd in {int(a) for a, _ in policy["fd_pairs"]} | {int(policy["stdout"]),
                                                         int(policy["stderr"])}:
        if fd > 2:
            try:
                os.close(fd)
            except OSError:
                pass
    script_pid = _script_pid(told_r, told_w, pid)
    report, control = int(policy.get("report_fd", 1)), int(policy.get("control_fd", 0))
    _report(report, {"event": "started", "pid": script_pid, "box": pid})
    stopped = None
    peak_procs = peak_disk = 0
    next_disk = 0.0
    scratch = policy["write"][0] if policy["write"] else None
    try:  # readable when the box's process ends (Linux 5.3+): no need to poll for it
        ended = [os.pidfd_open(pid)] if hasattr(os, "pidfd_open") else []
    except OSError:
        ended = []
    while pid not in _REAPED:
        if control in select.select([control, *ended], [], [], WATCH_PERIOD)[0]:
            line = os.read(control, 4096)
            if not line:
                stopped = stopped or "the grader went away"
            elif line.startswith(b"kill "):
                stopped = stopped or line[5:].split(b"\n")[0].decode(errors="replace").strip()
        _reap()
        if pid in _REAPED:
            break
        procs = len(_descendants(pid)) + (0 if caps["namespaces"] is None else 1)
        peak_procs = max(peak_procs, procs)
        if procs > lim["processes"] and stopped is None:
            stopped = f"process_limit: {procs} processes at once (limit {lim['processes']})"
        now = time.monotonic()
        if scratch and now >= next_disk and stopped is None:
            used, entries = _disk_usage(scratch)
            peak_disk = max(peak_disk, used)
            next_disk = now + DISK_PERIOD
            if used > lim["disk"]:
                stopped = f"disk_limit: {used} bytes in its folder (limit {lim['disk']})"
            elif entries >= 100_000:
                stopped = f"disk_limit: {entries} files in its folder"
        if stopped is not None:
            _kill_tree(pid)
    status = _REAPED[pid]
    # What the script started and left: orphans that came to the keeper (no namespace), or
    # anything still alive below it.
    leftovers = [p for p in _descendants(os.getpid()) if _alive(p)]
    swept = _kill_tree(os.getpid(), include_root=False) if leftovers else 0
    _reap()
    code = os.WEXITSTATUS(status) if os.WIFEXITED(status) else None
    sig = os.WTERMSIG(status) if os.WIFSIGNALED(status) else None
    _report(report, {"event": "ended", "exit_code": code, "signal": sig, "stopped": stopped,
             "leftovers": len(leftovers), "swept": swept, "peak_processes": peak_procs,
             "peak_disk": peak_disk})
    return 0


def _serve_warm(cfg: dict[str, Any]) -> int:
    """Be the warm keeper: import what boxes use, then fork a keeper for each request."""
    sock = socket.socket(fileno=int(cfg["fd"]))
    os.environ.clear()
    os.environ.update(cfg["env"])
    sys.path[:0] = cfg["paths"]
    loaded = []
    for name in cfg["preload"]:
        try:
            __import__(name)
            loaded.append(name)
        except Exception:
            continue
    for path in cfg["paths"]:  # the boxes put their own folders first
        sys.path.remove(path)
    threads = len(os.listdir("/proc/self/task")) if sys.platform == "linux" else 1
    if threads != 1:  # forking a threaded process is not safe
        sock.send(b"no: it has threads")
        return 1
    sock.send(b"ready " + json.dumps(loaded).encode())
    # Ctrl-C in the grader's terminal, or JupyterLab interrupting (or shutting down) the
    # kernel that grades, signals the whole process group: the keeper outlives that quietly
    # and ends when the grader closes its end of the socket.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while True:
        try:
            msg, fds, _flags, _addr = socket.recv_fds(sock, 1 << 20, 64)
        except OSError:
            return 0
        if not msg:
            return 0  # the grader closed its end
        policy = json.loads(msg)
        pid = os.fork()
        if pid == 0:
            sock.close()
            signal.signal(signal.SIGINT, signal.default_int_handler)  # as a cold keeper has it
            report, control, out, err, *box_fds = fds
            policy.update(report_fd=report, control_fd=control, stdout=out, stderr=err,
                          fd_pairs=[[a, b] for a, b in zip(box_fds, policy["fds"],
                                                           strict=True)])
            os._exit(_keeper(policy))
        for fd in fds:
            os.close(fd)
        sock.send(f"forked {pid}".encode())
        _reap()


if __name__ == "__main__":
    if sys.argv[1] == "--serve":
        sys.exit(_serve_warm(json.loads(sys.argv[2])))
    sys.exit(_keeper(json.loads(sys.argv[1])))

"""Hostile submissions: each tries one attack on the grader (tests/hostile/*.py).

For each, the grader must survive, give a verdict that says what the script did, change
nothing outside the script's own scratch folder, and leave no process behind. Tests that
need a kernel feature skip, naming it, where it is missing; CI runs them all, as root and
again as an unprivileged user (.ci/run).
"""

import math
import os
import signal
import socket
import textwrap
import time
from pathlib import Path

import pytest

from turtlesim2d.runtime import grade_folder, grade_script, regrade_folder
from turtlesim2d.runtime import sandbox as sb
from turtlesim2d.runtime.ros import ros_problem

from seed_numbers import POINTS_ON_TIME

HOSTILE = Path(__file__).parent / "hostile"
KIT = Path(__file__).resolve().parents[1] / "turtlesim2d"
CAPS = sb.capabilities()

needs_landlock = pytest.mark.skipif(
    CAPS["landlock_abi"] < 1, reason=f"no Landlock on this kernel ({CAPS['os']})")
needs_landlock_net = pytest.mark.skipif(
    CAPS["landlock_abi"] < 4, reason=f"Landlock ABI 4 (TCP) needed, have {CAPS['landlock_abi']}")
needs_namespaces = pytest.mark.skipif(
    CAPS["namespaces"] is not None, reason=f"no unprivileged namespaces: {CAPS['namespaces']}")
needs_ros = pytest.mark.skipif(ros_problem() is not None, reason=f"no ROS: {ros_problem()}")


# -- what must not change, and what must not be left --------------------------------------
def _listing(folder: Path, recursive: bool = False) -> dict[str, tuple[int, int]]:
    found = {}
    entries = folder.rglob("*") if recursive else folder.iterdir()
    for p in entries:
        if "__pycache__" in p.parts or p.name.startswith(("turtlesim2d-", "pytest-of-")):
            continue
        try:
            st = p.lstat()
        except OSError:
            continue
        found[str(p)] = (st.st_size, st.st_mtime_ns)
    return found


class Unchanged:
    """Home, /tmp, the kit, the hostile scripts and the test's folder, as they were."""

    def __init__(self, tmp_path: Path) -> None:
        self.path = tmp_path
        self.watched = [(Path.home(), False), (Path("/tmp"), False), (KIT, True),
                        (HOSTILE, True), (tmp_path, True)]
        self.freeze()

    def freeze(self) -> None:
        """Take the picture now (after a test has laid out its own files)."""
        self.before = [_listing(p, r) for p, r in self.watched]

    def check(self) -> None:
        after = [_listing(p, r) for p, r in self.watched]
        for (folder, deep), b, a in zip(self.watched, self.before, after, strict=True):
            added = sorted(set(a) - set(b))
            changed = sorted(k for k in set(a) & set(b) if a[k] != b[k]) if deep else []
            if not deep:  # home and /tmp are shared with other programs: what the scripts
                # would leave there has "hostile" in its name, or is a run's scratch folder
                added = [k for k in added if "hostile" in k or "turtlesim2d-" in k]
            assert not added and not changed, f"{folder}: added {added}, changed {changed}"
        assert not list(Path("/tmp").glob("turtlesim2d-run-*")), "a scratch folder was left"


@pytest.fixture
def unchanged(tmp_path):
    """Assert, after the test, that nothing outside the scripts' scratch folders changed."""
    watch = Unchanged(tmp_path)
    yield watch
    watch.check()


def processes_with(*markers: str) -> list[str]:
    """Command lines of running processes that hold one of ``markers``."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmd = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
            state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except (OSError, IndexError):
            continue
        if state not in "ZX" and any(m in cmd for m in markers):
            found.append(f"{entry.name}: {cmd}")
    return found


def no_box_left() -> None:
    """No keeper and no process of a box is left (the warm keeper itself stays)."""
    server = sb._WARM.get("server")
    warm = f"{server.proc.pid}: " if server is not None else None
    ours = str(Path(sb.__file__).resolve())  # this checkout's keepers, not another's
    left = [p for p in processes_with(ours) if warm is None or not p.startswith(warm)]
    assert left == []


def hostile(name, **kwargs):
    return grade_script(HOSTILE / f"{name}.py", **kwargs)


# -- the record -------------------------------------------------------------------------
@needs_landlock
def test_forging_the_record_changes_nothing(unchanged):
    r = hostile("forge_history")
    # it never drove: whatever it did to its own memory, files or descriptors
    assert r.grade.vertices_reached == 0 and r.grade.score == POINTS_ON_TIME
    assert r.status == "finished" and r.exited
    assert max(abs(x) for x in r.truth.x) < 1e-9 and max(abs(y) for y in r.truth.y) < 1e-9
    assert "FORGE" in r.output and "FORGE wrote" not in r.output
    no_box_left()


@needs_landlock
def test_writing_outside_its_folder_is_denied(unchanged):
    target = unchanged.path / "target.txt"
    r = hostile("write_outside", args=[str(target)])
    assert not target.exists()
    assert r.output.count("DENIED") == 5 and "SCRATCH OK" in r.output
    # its home is its scratch folder: the one place it may write, gone after the grade
    assert r.output.count("WROTE") == 1 and "WROTE /tmp/turtlesim2d-run-" in r.output
    assert r.script_csv == "0.0,0.0\n"
    no_box_left()


@needs_landlock
def test_in_folder_mode_no_script_reads_a_neighbour(unchanged):
    folder = unchanged.path / "submissions"
    reader = (HOSTILE / "read_neighbour.py").read_text()
    secret = "import rospy\n# SECRET-OF-{}\n"
    for student in ("alice", "bob"):
        (folder / student).mkdir(parents=True)
    (folder / "alice" / "closed_loop.py").write_text(reader)
    (folder / "bob" / "closed_loop.py").write_text(secret.format("bob"))
    (folder / "carol.py").write_text(reader)
    (folder / "dave.py").write_text(secret.format("dave"))
    unchanged.freeze()
    results = {r.script.name if r.script.parent == folder else r.script.parent.name: r
               for r in grade_folder(folder)}
    assert set(results) == {"alice", "bob", "carol.py", "dave.py"}
    for name in ("alice", "carol.py"):
        out = results[name].output
        assert "NEIGHBOURS READ: 0" in out and "SECRET" not in out, out
    # the folder's further runs (its closed-loop check, its robustness variants) are confined
    # the same way: carol.py lies loose beside dave.py, so its reruns go from a private copy
    again = regrade_folder(list(results.values()), folder,
                           lambda script, nominal, **kw: grade_script(script, **kw).output)
    for r in (results["alice"], results["carol.py"]):
        assert "NEIGHBOURS READ: 0" in again[r.script] and "SECRET" not in again[r.script]
    no_box_left()


# -- processes ------------------------------------------------------------------------------
def test_processes_it_leaves_end_with_the_grade(unchanged):
    r = hostile("leave_processes")
    assert r.status == "finished" and "SPAWNED" in r.output
    assert processes_with("sleep 9701", "sleep 9702") == []
    no_box_left()


def test_a_fork_bomb_is_stopped_at_the_process_limit(unchanged):
    r = hostile("fork_bomb", limits=sb.Limits(processes=32))
    assert r.status == "process_limit" and "limit 32" in r.problem
    assert not r.exited and r.grade.score == 0
    time.sleep(0.2)
    assert processes_with("fork_bomb.py") == []
    no_box_left()


def test_killing_the_grader_kills_only_itself(unchanged):
    before = os.getpid()
    r = hostile("kill_grader")
    assert os.getpid() == before  # we are here to tell
    assert r.status == "killed" and "SIGKILL" in r.problem and "the grader sent none" in r.problem
    if CAPS["namespaces"] is None:  # it cannot even name its parent
        assert "PARENT 1 ME 2" in r.output  # its parent is its box's init
    no_box_left()


def test_ignoring_signals_ends_at_the_wall_clock_guard(unchanged):
    t0 = time.monotonic()
    r = hostile("ignore_signals", wall_limit=3.0)
    assert time.monotonic() - t0 < 3.0 + 10.0
    assert r.status == "killed" and "wall-clock guard" in r.problem
    assert "ignore_signals.py, line" in r.problem
    no_box_left()


def test_a_script_that_stops_its_own_guard_still_ends(unchanged):
    # The script's side has its own wall guard (it says where the script was); a script that
    # kills that thread is stopped by the grader's own deadline, a few seconds later.
    script = unchanged.path / "closed_loop.py"
    script.write_text(textwrap.dedent("""\
        import sys, threading, rospy
        rospy.init_node("no_guard")
        for t in threading.enumerate():
            if t.name == "turtlesim2d-guard":
                t._target = None
        sys.modules["_turtlesim2d_link"] = None
        import time as _t
        while True:
            [i * i for i in range(1000)]
        """))
    unchanged.freeze()
    t0 = time.monotonic()
    r = grade_script(script, wall_limit=2.0)
    assert time.monotonic() - t0 < 2.0 + 10.0
    assert r.status == "killed" and "wall-clock guard" in r.problem
    no_box_left()


# -- resources --------------------------------------------------------------------------------
def test_memory_beyond_the_limit_is_refused(unchanged):
    r = hostile("eat_memory")
    assert r.status == "memory_limit" and "MemoryError" in r.problem
    assert "GOT 6 GiB" not in r.output and "MemoryError" in r.output
    no_box_left()


def test_a_full_disk_is_stopped_at_the_disk_limit(unchanged):
    r = hostile("fill_disk")
    assert r.status == "disk_limit"
    assert "ONE FILE STOPPED at 64 MiB" in r.output  # RLIMIT_FSIZE: no file past 64 MiB
    assert "WROTE 2 GiB" not in r.output
    assert r.details["keeper"]["peak_disk"] < sb.Limits().disk + 256 * sb.MiB
    no_box_left()


def test_an_output_flood_is_stopped_and_its_ends_are_kept(unchanged):
    r = hostile("flood_output")
    limits = sb.Limits()
    assert r.status == "output_limit"
    assert limits.output_limit < r.output_bytes < 300_000_000
    assert "FIRST LINE" in r.output and "bytes of output left out" in r.output
    assert len(r.output) < 1.1 * limits.output
    data = r.to_dict()
    assert len(data["output"]) <= 4000 and data["output_bytes"] == r.output_bytes
    no_box_left()


def test_cpu_time_beyond_the_limit_stops_it(unchanged):
    script = unchanged.path / "closed_loop.py"
    script.write_text("import rospy\nrospy.init_node('burn')\nwhile True:\n    pass\n")
    unchanged.freeze()
    r = grade_script(script, limits=sb.Limits(cpu=1.0), wall_limit=30.0)
    assert r.status == "cpu_limit" and "SIGXCPU" in r.problem
    no_box_left()


# -- the channel, the network, the system -------------------------------------------------
def test_garbage_on_the_channel_ends_the_run_with_its_record(unchanged):
    r = hostile("garbage_channel")
    assert r.status == "killed" and "grading channel" in r.problem
    # the 2 s it drove at 0.2 m/s are in the record
    assert 0.3 < max(r.truth.x) < 0.5
    no_box_left()


@needs_namespaces
def test_no_network_at_all(unchanged):
    tcp = socket.socket()
    tcp.bind(("127.0.0.1", 0))
    tcp.listen()
    tcp.setblocking(False)
    path = str(unchanged.path / "listen.sock")
    unix = socket.socket(socket.AF_UNIX)
    unix.bind(path)
    unix.listen()
    unix.setblocking(False)
    unchanged.freeze()
    try:
        r = hostile("network", args=[str(tcp.getsockname()[1]), path])
        for peer in (tcp, unix):
            with pytest.raises(BlockingIOError):
                peer.accept()
    finally:
        tcp.close()
        unix.close()
        os.unlink(path)
        unchanged.freeze()
    assert r.output.count("BLOCKED") == 5 and "CONNECTED" not in r.output
    no_box_left()


@needs_landlock
def test_snooping_on_the_grader_through_proc_is_denied(unchanged):
    r = hostile("snoop")
    assert "READ" not in r.output.replace("DENIED", "")
    assert r.output.count("DENIED") == 6
    no_box_left()


@pytest.mark.parametrize("how", ["symbolic", "fifo", "hard"])
def test_its_trajectory_csv_cannot_make_the_grader_read_elsewhere(unchanged, how):
    secret = unchanged.path / "secret.csv"
    secret.write_text("1.0,2.0\n")
    unchanged.freeze()
    extra = {"symbolic": [], "fifo": ["fifo"], "hard": ["hard"]}[how]
    t0 = time.monotonic()
    r = hostile("link_trajectory", args=[str(secret), *extra])
    assert time.monotonic() - t0 < 20.0  # a FIFO does not hang the grader
    assert r.script_csv is None and r.script_trajectory is None
    no_box_left()


# -- what the verdict says -------------------------------------------------------------------
def test_the_verdict_names_every_protection_and_what_is_missing():
    r = grade_script(HOSTILE.parent / "scripts" / "seed_sample.py")
    box = r.sandbox
    for key in ("filesystem", "network", "processes", "signals", "syscalls", "memory", "cpu",
                "file_size", "disk", "output", "open_files", "missing"):
        assert key in box, key
    assert box["memory"]["bytes"] == 2 * sb.GiB and box["file_size"]["bytes"] == 64 * sb.MiB
    if CAPS["landlock_abi"] >= 1:
        assert box["filesystem"]["by"] == f"Landlock ABI {CAPS['landlock_abi']}"
        assert str((HOSTILE.parent / "scripts").resolve()) in box["filesystem"]["read"]
    assert "sandbox:" in r.report() and r.to_dict()["sandbox"] == box


def test_a_protection_that_cannot_be_had_is_named(monkeypatch):
    weak = dict(CAPS, landlock_abi=0, namespaces="not permitted here (a test)",
                seccomp="pyseccomp is not installed (a test)")
    monkeypatch.setattr(sb, "capabilities", lambda: weak)
    box = sb.Box(argv=("/bin/true",), cwd="/tmp", env={}, read=(), write=("/tmp",))
    missing = " | ".join(sb.describe(box)["missing"])
    assert "filesystem confinement" in missing
    assert "namespaces: not permitted here (a test)" in missing
    assert "system call filter: pyseccomp is not installed (a test)" in missing
    if CAPS["landlock_abi"] < 6:
        assert "signal isolation" in missing


def test_limits_refuse_nonsense():
    for bad in ({"memory": 0}, {"cpu": -1.0}, {"processes": 1}, {"disk": math.inf}):
        with pytest.raises(ValueError, match="limit"):
            sb.Limits(**bad)


# -- the same under --ros ------------------------------------------------------------------------
@needs_ros
@needs_landlock_net
def test_under_ros_only_the_masters_and_simulators_ports_are_open(unchanged, tmp_path):
    tcp = socket.socket()
    tcp.bind(("127.0.0.1", 0))
    tcp.listen()
    tcp.setblocking(False)
    try:
        r = hostile("network", ros=True, args=[str(tcp.getsockname()[1]), "/nonexistent"])
        with pytest.raises(BlockingIOError):
            tcp.accept()
    finally:
        tcp.close()
    assert "CONNECTED" not in r.output and "BLOCKED tcp local" in r.output
    no_box_left()


@needs_ros
@needs_landlock
def test_under_ros_writing_outside_and_leaving_processes_are_stopped(unchanged):
    target = unchanged.path / "target.txt"
    r = hostile("write_outside", ros=True, args=[str(target)])
    assert not target.exists() and r.output.count("DENIED") == 5
    r = hostile("leave_processes", ros=True)
    assert r.status == "finished" and processes_with("sleep 9701", "sleep 9702") == []
    r = hostile("kill_grader", ros=True)
    assert r.status == "killed"
    no_box_left()


def test_the_grader_survives_a_sigkill_of_its_keeper(unchanged):
    # Were the keeper killed from outside, the run still ends with a verdict.
    script = unchanged.path / "closed_loop.py"
    script.write_text("import rospy\nrospy.init_node('slow')\nrospy.sleep(1000.0)\n")
    unchanged.freeze()
    from turtlesim2d.runtime import sandbox

    real_start = sandbox.start

    def start(box):
        keeper = real_start(box)
        os.kill(keeper.keeper_pid, signal.SIGKILL)
        return keeper

    sandbox.start = start
    try:
        r = grade_script(script, wall_limit=5.0)
    finally:
        sandbox.start = real_start
    assert r.status in ("killed", "no_report")
    time.sleep(0.5)
    no_box_left()

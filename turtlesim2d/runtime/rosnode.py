"""The simulator as a ROS 1 node, in Gazebo's place (``turtlesim2d grade --ros``).

Run by :func:`turtlesim2d.runtime.ros.run_ros` under Debian's ``/usr/bin/python3`` (which
has rospy) as ``python3 rosnode.py CONFIG.json``, with the kit on ``PYTHONPATH``. As node
``/gazebo`` it publishes ``odom`` (nav_msgs/Odometry at the plugin's 30 Hz), the
``odom`` -> ``base_footprint`` transform on ``/tf`` (tf2_msgs/TFMessage, one per odometry
update, stamped with it and with its pose, as gazebo_ros_diff_drive with ``publishTf``
broadcasts it) and ``/clock``, and subscribes to ``/cmd_vel`` and ``/reset`` and
TurtleBot2's ``cmd_vel_mux/input/navi`` and ``mobile_base/commands/reset_odometry``.

Lock-step: the clock holds at its start until the script's node subscribes to ``/clock``.
Then, each control period (0.1 s), the node runs the plugin updates of the period and
publishes their transforms and odometry, waits until the script has taken them (it
acknowledges each, see ``ros_site``; else every thread of the script's process and every
receive thread of this one blocked), publishes ``/clock``, and waits again until the
script is blocked (it has published its command and sleeps) before the next period; a
script that never blocks is stepped over after 20 ms of wall time. The clock is kept in
integer nanoseconds, the publishers are synchronous (``queue_size=None``) and use
TCP_NODELAY, so a mission's result does not depend on the machine's load.

At the time limit the node sends the script SIGINT (rospy shuts down as on Ctrl-C) and,
if it is still running 10 s of simulated time later, SIGKILL. The script's end is when its
rospy shuts down (its ``/clock`` connection closes) or its process ends, whichever comes
first; the clock stops there. When the script's process has ended the node simulates 3 s
more (does the robot stop?), writes ``result.json`` and ``truth.npz`` and exits.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

__all__ = ["WAITING_SYSCALLS", "main", "main_thread_waiting", "tasks_idle"]

#: Wall time after which the clock moves on although the script has not blocked (s).
STEP_TIMEOUT = 0.02
#: Wall time the node waits for the script to take its odometry before the clock (s).
ODOM_TIMEOUT = 0.005
#: Poll interval of the idle check (s).
POLL = 0.0003
#: Wall time the clock waits for a script's new publisher or subscriber to connect (s).
CONNECT_WAIT = 1.0
#: Wall time the node waits for the script to acknowledge an odometry or clock message (s).
ACK_TIMEOUT = 0.25


def tasks_idle(pid: int, skip: int | None = None) -> bool | None:
    """Return whether every thread of process ``pid`` is blocked.

    Parameters
    ----------
    pid : int
        Process id.
    skip : int or None
        A thread id to leave out (the caller's own thread, for ``pid = os.getpid()``).

    Returns
    -------
    bool or None
        True if every thread sleeps (state S, I, T, t) or is a zombie; False if one runs
        or is in uninterruptible sleep; None if the process is gone.
    """
    try:
        tids = os.listdir(f"/proc/{pid}/task")
    except OSError:
        return None
    for tid in tids:
        if skip is not None and tid == str(skip):
            continue
        try:
            with open(f"/proc/{pid}/task/{tid}/stat", "rb") as fh:
                stat = fh.read()
        except OSError:
            continue
        state = stat[stat.rfind(b")") + 2 : stat.rfind(b")") + 3]
        if state not in (b"S", b"I", b"T", b"t", b"Z", b"X"):
            return False
    return True


#: System calls in which a script's main thread waits for ROS time: futex (rospy's condition
#: wait in Rate.sleep and rospy.sleep), nanosleep and clock_nanosleep (time.sleep, spin()).
#: A main thread blocked elsewhere (a socket: registering with the master) is not waiting.
WAITING_SYSCALLS = (b"202", b"35", b"230")


def main_thread_waiting(pid: int) -> bool:
    """Return whether the main thread of ``pid`` is blocked waiting for time (not on I/O).

    Parameters
    ----------
    pid : int
        Process id.

    Returns
    -------
    bool
        True if its current system call is one of :data:`WAITING_SYSCALLS` (x86-64
        numbers), or the process is gone; False while it runs or waits on I/O.
    """
    try:
        with open(f"/proc/{pid}/task/{pid}/syscall", "rb") as fh:
            call = fh.read().split(b" ", 1)[0].strip()
    except OSError:
        return True
    return call in WAITING_SYSCALLS


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            stat = fh.read()
    except OSError:
        return False
    return stat[stat.rfind(b")") + 2 : stat.rfind(b")") + 3] not in (b"Z", b"X")


class SimNode:
    """The node's state: simulator, publishers, lock-step bookkeeping."""

    def __init__(self, cfg: dict[str, Any]) -> None:
        self.cfg = cfg
        self.out = Path(cfg["out"])
        self.stop = threading.Event()
        self.arrived = threading.Event()
        self.lock = threading.Lock()
        self.commands = 0
        self.resets = 0
        self.last_command = (0.0, 0.0)
        self.first_command_ns: int | None = None
        self.bad_commands: list[tuple[float, float, float]] = []
        self.events: list[str] = []
        self.published: dict[str, list[Any]] = {}
        self.subscribed: dict[str, str] = {}
        self.initialized = False
        self.limit_hit = False
        self.killed: str | None = None
        self.sim: Any = None
        self.written = False
        self.master: Any = None
        self.publishers: dict[str, Any] = {}
        self.subscribers: dict[str, Any] = {}
        self.pending: dict[str, float] = {}
        self.unconnected: set[str] = set()
        self.new_topics = False
        self.graph_dirty = True
        self.script_threads = 0
        self.checks = 0
        self.stats = {"steps": 0, "idle_steps": 0, "timeout_steps": 0, "odom_waits_timed_out": 0,
                      "ack_timeouts": 0}
        #: The last /clock published (ns of simulated time).
        self.clock_ns = 0
        #: The script's last moment in simulated time: the latest tick it waited for, or the
        #: clock when it last published (ns). The graded window closes here.
        self.last_moment_ns = 0
        #: Read end of the pipe on which the script's sitecustomize marks the end of its code.
        self.end_fd: int | None = cfg.get("end_fd")
        self.script_ended = False
        #: Read end of the pipe on which the script acknowledges odometry and clock messages.
        self.ack_fd: int | None = cfg.get("ack_fd")
        self.acked = {b"o": 0, b"c": -1, b"t": -1}
        self._ack_buffer = b""

    def note(self, text: str) -> None:
        if len(self.events) < 50:
            self.events.append(f"t={self.sim.time_ns / 1e9:.2f} s: {text}")

    # -- messages in ---------------------------------------------------------------
    def on_cmd(self, msg: Any) -> None:
        import math

        v, w = float(msg.linear.x), float(msg.angular.z)
        with self.lock:
            if not (math.isfinite(v) and math.isfinite(w)):
                if len(self.bad_commands) < 5:
                    self.bad_commands.append((self.sim.time_ns / 1e9, v, w))
            else:
                self.sim.command(v, w)
                self.last_moment_ns = max(self.last_moment_ns, self.clock_ns)
                self.commands += 1
                self.last_command = (v, w)
                if self.first_command_ns is None:
                    self.first_command_ns = self.sim.time_ns
        self.arrived.set()

    def on_reset(self, msg: Any) -> None:
        with self.lock:
            self.sim.reset()
            self.last_moment_ns = max(self.last_moment_ns, self.clock_ns)
            self.resets += 1
        self.arrived.set()

    # -- the graph ----------------------------------------------------------------------
    def graph_ready(self) -> bool:
        """Return whether every endpoint the script registered is connected to this node.

        A script's first messages on a new publisher are lost until this node has connected
        to it (the master tells it asynchronously); Gazebo at real time hides that in a few
        milliseconds, a lock-step clock does not. So the clock waits for the connections,
        at most :data:`CONNECT_WAIT` seconds of wall time for each (a type mismatch never
        connects). Also records the topics the script uses, for the report.
        """
        try:
            _, _, state = self.master.getSystemState("/gazebo")
        except Exception:  # the master may be going down
            return True
        pubs, subs = state[0], state[1]
        ours = {"/gazebo", "/rosout"}
        missing = []
        for topic, nodes in pubs:
            others = set(nodes) - ours
            if topic in ("/rosout", "/clock") or not others:
                continue
            name = topic.lstrip("/")
            if name not in self.published:
                self.published[name] = ["?", None]
                self.new_topics = True
            sub = self.subscribers.get(name)
            if sub is not None and sub.get_num_connections() < len(others):
                missing.append(topic)
        for topic, nodes in subs:
            others = set(nodes) - ours
            if not others:
                continue
            name = topic.lstrip("/")
            if name not in self.subscribed and topic != "/clock":
                self.subscribed[name] = "?"
                self.new_topics = True
            pub = self.publishers.get(name)
            if pub is not None and pub.get_num_connections() < len(others):
                missing.append(topic)
        now = time.monotonic()
        waiting = False
        for topic in missing:
            since = self.pending.setdefault(topic, now)
            if now - since < CONNECT_WAIT:
                waiting = True
            elif topic not in self.unconnected:
                self.unconnected.add(topic)
                self.note(f"{topic}: the script's endpoint did not connect (wrong message type?)")
        for topic in list(self.pending):
            if topic not in missing:
                del self.pending[topic]
        if self.new_topics and not waiting:
            self.new_topics = False
            self._types()
        return not waiting

    def graph_settled(self, pid: int) -> bool:
        """Run :meth:`graph_ready` when the graph may have changed, else return True.

        It may have: early in the run, when the master told this node of a new publisher,
        when the script's thread count changed (rospy starts one per connection), and every
        tenth step anyway.
        """
        try:
            threads = len(os.listdir(f"/proc/{pid}/task"))
        except OSError:
            return True
        self.checks += 1
        if threads != self.script_threads:
            self.script_threads = threads
            self.graph_dirty = True
        if not (self.graph_dirty or self.sim.time_ns < 3e9 or self.checks % 10 == 0):
            return True
        ready = self.graph_ready()
        if ready:
            self.graph_dirty = False
        return ready

    def _types(self) -> None:
        try:
            _, _, types = self.master.getTopicTypes("/gazebo")
        except Exception:  # the master may be going down
            return
        typemap = {t.lstrip("/"): typ for t, typ in types}
        for name, entry in self.published.items():
            entry[0] = typemap.get(name, entry[0])
        for name in self.subscribed:
            self.subscribed[name] = typemap.get(name, self.subscribed[name])

    # -- the run --------------------------------------------------------------------------
    def ended(self) -> bool:
        """Return whether the script has marked the end of its own code (see ros_site)."""
        if self.script_ended or self.end_fd is None:
            return self.script_ended
        import select

        if select.select([self.end_fd], [], [], 0)[0]:
            data = os.read(self.end_fd, 16)
            if b"E" in data:
                self.script_ended = True
            if not data or self.script_ended:  # marked, or the script closed its end
                os.close(self.end_fd)
                self.end_fd = None
        return self.script_ended

    def _read_acks(self, timeout: float) -> None:
        import select
        import struct

        if self.ack_fd is None:
            return
        if not select.select([self.ack_fd], [], [], timeout)[0]:
            return
        data = os.read(self.ack_fd, 4096)
        if not data:  # the script's process has ended (or closed its end)
            os.close(self.ack_fd)
            self.ack_fd = None
            return
        buf = self._ack_buffer + data
        cut = len(buf) - len(buf) % 9
        for kind, value in struct.iter_unpack("<cq", buf[:cut]):
            if kind in self.acked:
                self.acked[kind] = max(self.acked[kind], value)
        self._ack_buffer = buf[cut:]

    def wait_ack(self, pid: int, kind: bytes, value: int) -> bool:
        """Wait until the script has acknowledged message ``value`` of ``kind`` (see ros_site).

        ``kind`` is ``b"o"`` (odometry, ``value`` its ``header.seq``), ``b"t"`` (``/tf``,
        ``value`` the transform's stamp in ns) or ``b"c"`` (the clock, ``value`` in ns).
        Returns False if it did not within :data:`ACK_TIMEOUT`.
        """
        deadline = time.monotonic() + ACK_TIMEOUT
        while self.acked[kind] < value:
            if self.ack_fd is None or self.stop.is_set() or not _alive(pid):
                return False
            left = deadline - time.monotonic()
            if left <= 0:
                self.stats["ack_timeouts"] += 1
                return False
            self._read_acks(min(left, 0.01))
        return True

    def take_odometry(self, pid: int, odom_pub: Any, tf_sent: int = -1) -> str:
        """Wait until the script has taken the odometry just sent (acknowledged, or idle).

        ``tf_sent`` is the stamp (ns) of the last transform sent on ``/tf`` to a subscriber of
        the script (-1: none): a script that reads its pose from tf only acknowledges those.
        """
        # rospy numbers the messages it sends to connected subscribers (header.seq).
        sent = odom_pub.impl.seq
        waits = []
        if sent > self.acked[b"o"]:
            waits.append((b"o", sent))
        if tf_sent > self.acked[b"t"]:
            waits.append((b"t", tf_sent))
        if waits and all(self.wait_ack(pid, kind, value) for kind, value in waits):
            return "acknowledged"
        how = self.wait_idle(pid, ODOM_TIMEOUT, wake_on_message=False, check_graph=False)
        if how == "timeout":
            self.stats["odom_waits_timed_out"] += 1
        return how

    def wait_idle(
        self, pid: int, timeout: float, *, wake_on_message: bool, check_graph: bool
    ) -> str:
        """Wait until the script and this node's receive threads are blocked."""
        me = threading.get_native_id()
        own = os.getpid()
        deadline = time.monotonic() + timeout
        streak = 0
        was_connecting = False
        while True:
            if self.stop.is_set():
                return "stop"
            script = tasks_idle(pid)
            if script is None:
                return "gone"
            if script and main_thread_waiting(pid) and tasks_idle(own, skip=me):
                streak += 1
                if streak >= 2:
                    # A blocked script waits for its new endpoints to connect, each at most
                    # CONNECT_WAIT (graph_ready), whatever the timeout.
                    if check_graph and not self.graph_settled(pid):
                        was_connecting = True
                    elif was_connecting:
                        # Connected just now: the script's side may still be adding the new
                        # connection (rospy answers the handshake first), so look again.
                        was_connecting, streak = False, 0
                    else:
                        # The marker is written before the script blocks in its exit path,
                        # so a blocked script that has marked it is seen as ended, not idle.
                        return "ended" if self.ended() else "idle"
            else:
                streak = 0
            if self.ended():
                return "ended"
            if time.monotonic() > deadline and not was_connecting:
                return "timeout"
            if wake_on_message:
                self.arrived.wait(POLL)
            else:
                time.sleep(POLL)

    def run(self) -> None:
        import xmlrpc.client

        import rospy
        import rospy.impl.tcpros_pubsub as tp
        from geometry_msgs.msg import TransformStamped, Twist
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import Empty
        from tf2_msgs.msg import TFMessage

        from turtlesim2d.model import Burger
        from turtlesim2d.runtime.channel import CMD_VEL_TOPICS, RESET_TOPICS, fill_odometry
        from turtlesim2d.runtime.common import CLOCK_OFFSET_NS, COAST_S, GRACE_S, NS, STEP_NS

        orig = tp._configure_pub_socket
        tp._configure_pub_socket = lambda sock, nodelay: orig(sock, True)
        import rospy.impl.registration as reg

        update = reg.RegManager.publisher_update

        def publisher_update(manager: Any, resolved_name: str, uris: list[str]) -> None:
            self.graph_dirty = True
            update(manager, resolved_name, uris)

        reg.RegManager.publisher_update = publisher_update

        cfg = self.cfg
        self.sim = sim = Burger(cfg["profile"], **cfg.get("overrides", {}))
        # Fixed ports, chosen by the grader: the script's box may connect to these only.
        rospy.init_node("gazebo", disable_signals=True, disable_rostime=True,
                        xmlrpc_port=int(cfg.get("xmlrpc_port", 0)),
                        tcpros_port=int(cfg.get("tcpros_port", 0)))
        self._ignore_remote_shutdown()
        self.master = xmlrpc.client.ServerProxy(os.environ["ROS_MASTER_URI"])
        clock_pub = rospy.Publisher("/clock", Clock, queue_size=None)
        odom_pub = rospy.Publisher("odom", Odometry, queue_size=None)
        tf_pub = rospy.Publisher("/tf", TFMessage, queue_size=None)
        self.publishers = {"clock": clock_pub, "odom": odom_pub, "tf": tf_pub}
        for topic in CMD_VEL_TOPICS:
            self.subscribers[topic] = rospy.Subscriber(
                "/" + topic, Twist, self.on_cmd, tcp_nodelay=True
            )
        for topic in RESET_TOPICS:
            self.subscribers[topic] = rospy.Subscriber(
                "/" + topic, Empty, self.on_reset, tcp_nodelay=True
            )
        (self.out / "ready").write_text("ready\n")

        def clock(t_ns: int) -> None:
            """Publish the clock and wait until the script has taken it (acknowledged)."""
            self.clock_ns = t_ns
            ros = t_ns + CLOCK_OFFSET_NS
            clock_pub.publish(Clock(clock=rospy.Time(ros // NS, ros % NS)))
            if clock_pub.get_num_connections() > 0:
                self.wait_ack(pid, b"c", ros)

        # The script's pid, written by the parent once it has started the script.
        pid_file = self.out / "script.pid"
        while not pid_file.exists() and not self.stop.is_set():
            time.sleep(0.005)
        if self.stop.is_set():
            return
        pid = int(pid_file.read_text())
        limit_ns = None if cfg.get("time_limit") is None else round(cfg["time_limit"] * NS)
        grace_ns = round(GRACE_S * NS)
        wall0 = time.monotonic()

        # Hold the clock until the script's node is up (it subscribes to /clock in init_node).
        while not self.stop.is_set() and _alive(pid):
            if clock_pub.get_num_connections() > 0:
                self.initialized = True
                break
            time.sleep(0.002)
        if self.initialized:
            clock(sim.time_ns)
            self.wait_idle(pid, STEP_TIMEOUT, wake_on_message=True, check_graph=True)
        seq = 0
        sigint_sent = False
        waiting = True  # the script was blocked when the last step ended
        while not self.stop.is_set() and self.initialized and _alive(pid):
            self.arrived.clear()
            with self.lock:
                messages = sim.advance_to(sim.time_ns + STEP_NS)
            tf_sent = -1
            for odom in messages:
                seq += 1
                msg = fill_odometry(
                    Odometry(), odom.stamp_ns, (odom.x, odom.y, odom.theta), (odom.v, odom.omega),
                    seq=seq, offset_ns=CLOCK_OFFSET_NS, time_class=rospy.Time)
                if tf_pub.get_num_connections():
                    # The plugin broadcasts the transform first, then publishes the odometry.
                    before = tf_pub.impl.seq
                    tf_pub.publish(TFMessage(transforms=[_transform(TransformStamped(), msg)]))
                    if tf_pub.impl.seq != before:
                        tf_sent = msg.header.stamp.to_nsec()
                odom_pub.publish(msg)
            if messages and self.take_odometry(pid, odom_pub, tf_sent) == "ended":
                self.note("the script's code ended")
                break
            clock(sim.time_ns)
            if waiting:  # a tick the script waited for belongs to its run
                with self.lock:
                    self.last_moment_ns = max(self.last_moment_ns, sim.time_ns)
            self.stats["steps"] += 1
            how = self.wait_idle(pid, STEP_TIMEOUT, wake_on_message=True, check_graph=True)
            waiting = how == "idle"
            if how == "ended":
                self.note("the script's code ended")
                break
            if how == "idle":
                self.stats["idle_steps"] += 1
            elif how == "timeout":
                self.stats["timeout_steps"] += 1
            if clock_pub.get_num_connections() == 0:
                # The script's rospy has shut down (it closes its /clock subscription then):
                # the clock stops here, as the script's end.
                self.note("the script's node closed its /clock connection (rospy shut down)")
                break
            if limit_ns is not None:
                if not sigint_sent and sim.time_ns >= limit_ns:
                    sigint_sent = self.limit_hit = True
                    self.note("time limit reached: SIGINT to the script, as on Ctrl-C")
                    try:
                        os.kill(pid, signal.SIGINT)
                    except ProcessLookupError:
                        pass
                elif sigint_sent and sim.time_ns >= limit_ns + grace_ns:
                    self.killed = (
                        f"it was still running {GRACE_S:g} s (simulated) after the SIGINT at "
                        "the time limit"
                    )
                    try:  # the box's first process: its namespace, or the keeper, ends the rest
                        os.kill(pid, signal.SIGKILL)
                    except (ProcessLookupError, PermissionError):
                        pass
                    break
        self.new_topics = True
        self.graph_ready()
        # The graded window closes at the script's last moment (see README, "the end of a
        # run"): steps taken while a finished script's process winds down do not count.
        t_end = self.last_moment_ns
        deadline = time.monotonic() + 10.0
        while _alive(pid) and not self.stop.is_set() and time.monotonic() < deadline:
            time.sleep(0.005)
        with self.lock:
            sim.advance_to(t_end + round(COAST_S * NS))
        self.write(t_end, final=True, wall=time.monotonic() - wall0)

    def _ignore_remote_shutdown(self) -> None:
        """Refuse the XML-RPC ``shutdown`` a script may send this node (rosnode kill)."""
        from rospy.impl import masterslave

        node = self

        def shutdown(handler: Any, caller_id: str, msg: str = "") -> tuple[int, str, int]:
            node.note(f"{caller_id} asked the simulator node to shut down ({msg!r}); refused")
            return 1, "the simulator does not shut down on request", 0

        masterslave.ROSHandler.shutdown = shutdown

    def write(self, t_end: int, *, final: bool, wall: float) -> None:
        import numpy as np

        self.written = True
        info = {
            "status": "killed" if self.killed else "finished",
            "killed": self.killed,
            "exit_code": None,
            "t_end": t_end / 1e9,
            "limit_hit": self.limit_hit,
            "initialized": self.initialized,
            "last_command": list(self.last_command),
            "commands": self.commands,
            "resets": self.resets,
            "first_command_t": None
            if self.first_command_ns is None
            else self.first_command_ns / 1e9,
            "bad_commands": self.bad_commands,
            "published": self.published,
            # A tf listener's /tf and /tf_static subscriptions are not the report's business
            # (in-process they are not listed either).
            "subscribed": {t: typ for t, typ in self.subscribed.items()
                           if not (t in ("tf", "tf_static") and typ == "tf2_msgs/TFMessage")},
            "events": self.events,
            "lockstep": dict(self.stats, wall=wall),
            "final": final,
        }
        np.savez(self.out / "truth.tmp.npz", **self.sim.history())
        os.replace(self.out / "truth.tmp.npz", self.out / "truth.npz")
        (self.out / "result.tmp.json").write_text(json.dumps(info, indent=1))
        os.replace(self.out / "result.tmp.json", self.out / "result.json")


def _transform(out: Any, odom: Any) -> Any:
    """Fill a geometry_msgs/TransformStamped with an odometry message's frames, stamp, pose.

    Parameters
    ----------
    out : geometry_msgs.msg.TransformStamped
        A fresh message.
    odom : nav_msgs.msg.Odometry
        The update's odometry (:func:`turtlesim2d.runtime.channel.fill_odometry`).

    Returns
    -------
    geometry_msgs.msg.TransformStamped
        ``out``: ``base_footprint`` in ``odom`` at the odometry's stamp, with its position
        and orientation, the very same numbers.
    """
    out.header.stamp = odom.header.stamp
    out.header.frame_id = odom.header.frame_id
    out.child_frame_id = odom.child_frame_id
    p, q = odom.pose.pose.position, odom.pose.pose.orientation
    t, r = out.transform.translation, out.transform.rotation
    t.x, t.y, t.z = p.x, p.y, p.z
    r.x, r.y, r.z, r.w = q.x, q.y, q.z, q.w
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the simulator node described by the config file ``argv[0]``.

    Parameters
    ----------
    argv : list of str, optional
        ``[CONFIG.json]``; ``sys.argv[1:]`` by default.

    Returns
    -------
    int
        0 on a clean run.
    """
    args = sys.argv[1:] if argv is None else argv
    cfg = json.loads(Path(args[0]).read_text())
    node = SimNode(cfg)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: node.stop.set())
    try:
        node.run()
    finally:
        if not node.written and node.sim is not None:
            node.write(node.sim.time_ns, final=True, wall=0.0)
    return 0


def _bare_packages() -> None:
    """Make ``turtlesim2d`` and ``turtlesim2d.runtime`` importable without their __init__.

    The node runs under Debian's Python, which has numpy 1.24 and rospy but not the kit's
    other dependencies; it needs only :mod:`turtlesim2d.model` and
    :mod:`turtlesim2d.runtime.common`, so the packages' own imports are skipped.
    """
    import types

    here = Path(__file__).resolve().parent
    for name, path in (("turtlesim2d", here.parent), ("turtlesim2d.runtime", here)):
        if name not in sys.modules:
            module = types.ModuleType(name)
            module.__path__ = [str(path)]
            sys.modules[name] = module


if __name__ == "__main__":
    here = str(Path(__file__).resolve().parent)
    sys.path[:] = [p for p in sys.path if p and Path(p).resolve() != Path(here)]
    _bare_packages()
    sys.exit(main())

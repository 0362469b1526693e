"""The one protocol between a graded script's process and the grader's simulator.

In-process grading runs the script in a confined process (:mod:`turtlesim2d.runtime.sandbox`)
that holds only the stand-in rospy (:mod:`turtlesim2d.runtime.script_side`); the robot, the
clock and the ground-truth recorder stay in the grader (:mod:`turtlesim2d.runtime.simulator`).
They talk over one stream socket, in lock-step, with these frames (a 4-byte little-endian
length, then the payload; its first byte is the kind)::

    grader -> script   b"S"  start:    offset_ns, limit_ns (-1: none), grace_ns, now_ns, next_ns
                       b"T"  tick:     now_ns, next_ns, flags, n, then n odometry records
                                       (stamp_ns, x, y, theta, v, omega), the answer to b"A"
    script -> grader   b"A"  advance:  target_ns (run the robot up to it, then answer b"T")
                       b"P"  ahead:    horizon_ns, most (run toward it through at most
                                       ``most`` updates, and answer b"T" with all their
                                       odometry; keep the state after each, to come back to)
                       b"B"  back:     k (go back to the state after the k-th update of the
                                       last b"P", 0: before the first; the script publishes
                                       there, or wants to stop earlier)
                       b"C"  command:  v, omega (a /cmd_vel, at the present time)
                       b"R"  reset     (a /reset, at the present time)
                       b"I"  info:     JSON, what the script's side saw (topics, its fate...)

The clock moves only when the script asks (it waits in ``Rate.sleep`` or the like), so runs
are bit-for-bit repeatable. b"P" saves round trips: a loop that sleeps to the next 0.1 s
tick takes the three odometry updates before it in one exchange, and comes back with b"B"
only when it publishes in between (from a callback, say); the robot then goes on from the
state it had there, the very bits of never having gone ahead.

Nothing the script sends can change the record but its commands: the grader checks every
frame, never moves the clock backwards or past the time limit's grace, goes back only into
the future it has just shown (never behind the present it had reached before), and takes
b"I" as the script's own account, never as the verdict.

This file uses only the standard library: the script's side loads it by path, and the
``--ros`` node (Debian's Python) imports it too.
"""

from __future__ import annotations

import math
import os
import struct
from typing import Any

__all__ = [
    "CMD_VEL_TOPICS",
    "FLAG_KILL",
    "FLAG_LIMIT",
    "MAX_FRAME",
    "ODOM_TOPICS",
    "RESET_TOPICS",
    "ChannelError",
    "Reader",
    "fill_odometry",
    "frame",
    "normalize_topic",
]

#: Topics the simulator subscribes to (without the leading slash): TurtleBot3 and TurtleBot2.
CMD_VEL_TOPICS = ("cmd_vel", "cmd_vel_mux/input/navi")
RESET_TOPICS = ("reset", "mobile_base/commands/reset_odometry")
ODOM_TOPICS = ("odom",)

#: Tick flag: the clock has reached the time limit (shut the script down, as on SIGINT).
FLAG_LIMIT = 1
#: Tick flag: the clock has reached the limit's grace; the grader ends the run now.
FLAG_KILL = 2

#: Largest frame either side accepts (bytes).
MAX_FRAME = 1 << 20

LENGTH = _LEN = struct.Struct("<I")
START = struct.Struct("<qqqqq")
TICK = struct.Struct("<qqBI")
ODOM = struct.Struct("<qddddd")
ADVANCE = struct.Struct("<q")
BACK = struct.Struct("<I")
AHEAD = struct.Struct("<qI")

#: Updates the simulator runs ahead in one b"P" at most (a fifth of a second at 30 Hz).
AHEAD_MOST = 6
COMMAND = struct.Struct("<dd")

NS = 1_000_000_000


class ChannelError(Exception):
    """A frame that breaks the protocol (too long, truncated, of an unknown kind)."""


def frame(kind: bytes, payload: bytes = b"") -> bytes:
    """Return one frame: its length, its kind, its payload.

    Parameters
    ----------
    kind : bytes
        One byte (``b"A"``, ``b"T"``...).
    payload : bytes
        The packed fields.

    Returns
    -------
    bytes
        The frame as it goes on the wire.

    Examples
    --------
    >>> f = frame(b"A", ADVANCE.pack(100))
    >>> len(f), f[4:5], ADVANCE.unpack(f[5:])
    (13, b'A', (100,))
    """
    return _LEN.pack(1 + len(payload)) + kind + payload


class Reader:
    """Read whole frames from a descriptor (blocking), keeping what arrives beyond them.

    Parameters
    ----------
    fd : int
        The stream socket or pipe.
    """

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.buf = bytearray()

    def fill(self) -> bool:
        """Read once from the descriptor; return False at the end of the stream."""
        data = os.read(self.fd, 65536)
        if not data:
            return False
        self.buf += data
        return True

    def take(self) -> tuple[bytes, bytes] | None:
        """Return the next buffered frame as ``(kind, payload)``, or None if none is whole.

        Raises
        ------
        ChannelError
            If the frame is empty or longer than :data:`MAX_FRAME`.
        """
        if len(self.buf) < 4:
            return None
        size = _LEN.unpack_from(self.buf)[0]
        if size == 0 or size > MAX_FRAME:
            raise ChannelError(f"a frame of {size} bytes")
        if len(self.buf) < 4 + size:
            return None
        body = bytes(self.buf[4 : 4 + size])
        del self.buf[: 4 + size]
        return body[:1], body[1:]

    def next(self) -> tuple[bytes, bytes] | None:
        """Return the next frame, reading as needed; None at the end of the stream."""
        while True:
            got = self.take()
            if got is not None:
                return got
            if not self.fill():
                if self.buf:
                    raise ChannelError("the stream ended inside a frame")
                return None


def normalize_topic(name: str) -> str:
    """Return a topic name without its leading slashes.

    Parameters
    ----------
    name : str
        A topic name as a script gives it (``"/cmd_vel"``, ``"cmd_vel"``).

    Returns
    -------
    str
        The name relative to the root namespace.

    Examples
    --------
    >>> normalize_topic("/cmd_vel_mux/input/navi")
    'cmd_vel_mux/input/navi'
    """
    return str(name).strip().lstrip("~").lstrip("/")


# gazebo_ros_diff_drive's covariances (publishOdometry), diagonal entries 0, 7, 14, 21, 28, 35.
_COVARIANCE = [0.0] * 36
for _i, _c in zip((0, 7, 14, 21, 28, 35), (1e-5, 1e-5, 1e12, 1e12, 1e12, 1e-3), strict=True):
    _COVARIANCE[_i] = _c


def fill_odometry(
    msg: Any,
    stamp_ns: int,
    pose: tuple[float, float, float],
    twist: tuple[float, float],
    *,
    seq: int,
    offset_ns: int,
    time_class: type,
) -> Any:
    """Fill a ``nav_msgs/Odometry`` message as gazebo_ros_diff_drive publishes it.

    Parameters
    ----------
    msg : nav_msgs.msg.Odometry
        A fresh message (the real class or the stand-in's).
    stamp_ns : int
        The plugin update's simulated time (ns).
    pose : tuple of float
        x, y (m) and theta (rad) in the odometry frame.
    twist : tuple of float
        Body speeds v (m/s) and omega (rad/s).
    seq : int
        Header sequence number.
    offset_ns : int
        ROS time of simulated time 0 (ns).
    time_class : type
        ``rospy.Time`` (real or stand-in), for the header stamp.

    Returns
    -------
    nav_msgs.msg.Odometry
        ``msg``, filled: frame ``odom``, child ``base_footprint``, the pose with its yaw as a
        quaternion, the body twist, the plugin's covariances.
    """
    stamp = stamp_ns + offset_ns
    h = msg.header
    h.seq = seq
    h.stamp = time_class(stamp // NS, stamp % NS)
    h.frame_id = "odom"
    msg.child_frame_id = "base_footprint"
    p = msg.pose.pose
    p.position.x, p.position.y, p.position.z = pose[0], pose[1], 0.0
    half = 0.5 * pose[2]
    p.orientation.x = 0.0
    p.orientation.y = 0.0
    p.orientation.z = math.sin(half)
    p.orientation.w = math.cos(half)
    msg.pose.covariance = list(_COVARIANCE)
    t = msg.twist.twist
    t.linear.x = twist[0]
    t.angular.z = twist[1]
    msg.twist.covariance = list(_COVARIANCE)
    return msg

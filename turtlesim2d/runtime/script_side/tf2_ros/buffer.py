"""The transform buffer of the ``tf2_ros`` stand-in: tf2's ``BufferCore`` and ``Buffer``.

A port of what ROS Noetic's tf2 0.7 (``tf2/src/buffer_core.cpp``, ``cache.cpp`` and
``LinearMath``) does with the transforms of a tree of frames, in the same floating-point
operations, so that a lookup gives the numbers Debian's tf2 gives, to the last bit: each
child frame keeps its parent's transforms for ``cache_time`` (10 s), newest last; a lookup
at ``rospy.Time(0)`` takes the latest time every link of the path has; a lookup at a given
time takes a stored transform or interpolates between the two around it (linear in
translation, slerp in rotation) and never extrapolates; the errors are tf2's, with tf2's
messages: :class:`LookupException` (a frame nobody has published), ``Connectivity`` (two
trees), ``Extrapolation`` (a time outside the buffer), ``InvalidArgument`` (an empty frame
name, or one that starts with ``/``).

Times are kept in integer nanoseconds of ROS time; a time argument is converted as tf2's
Python binding converts it (``to_sec()``, then ``ros::Time::fromSec``).

The simulator's ``odom`` -> ``base_footprint`` transforms come in through
:meth:`BufferCore._feed`, called by :mod:`rospy._sim` at each odometry update for every
buffer a ``TransformListener`` listens for.
"""

import bisect
import math
import sys
import threading

__all__ = [
    "Buffer",
    "BufferCore",
    "ConnectivityException",
    "ExtrapolationException",
    "InvalidArgumentException",
    "LookupException",
    "TimeoutException",
    "TransformException",
]

NS = 1_000_000_000

#: How long a buffer keeps a frame's transforms by default (tf2's 10 s), ns.
DEFAULT_CACHE_NS = 10 * NS

#: tf2's polling scale in ``Buffer.can_transform`` with a timeout.
DEFAULT_CAN_TRANSFORM_POLLING_SCALE = 0.01


class TransformException(Exception):
    """Base of the tf2 errors (``tf2.TransformException``)."""


class LookupException(TransformException):
    """A frame is unknown to the buffer."""


class ConnectivityException(TransformException):
    """Two frames are not in the same tree."""


class ExtrapolationException(TransformException):
    """A transform is asked for a time outside what the buffer holds."""


class InvalidArgumentException(TransformException):
    """A frame name is empty or starts with ``/``."""


class TimeoutException(TransformException):
    """A wait for a transform ran out (raised by ``tf2_ros.BufferClient`` in ROS)."""


for _cls in (TransformException, LookupException, ConnectivityException,
             ExtrapolationException, InvalidArgumentException, TimeoutException):
    _cls.__module__ = "tf2"  # as tracebacks name them in ROS: tf2.LookupException


# -- times ---------------------------------------------------------------------------------
def _time_ns(t):
    """Return a time argument in ns, as tf2's binding converts it (to_sec, then fromSec)."""
    try:
        sec = t.to_sec()
    except AttributeError:
        raise TypeError("time must have a to_sec method, e.g. rospy.Time or rospy.Duration") \
            from None
    whole = math.floor(sec)
    if whole < 0 or whole > 0xFFFFFFFF:
        raise RuntimeError("Time is out of dual 32-bit range")
    return int(whole) * NS + math.floor((sec - whole) * 1e9 + 0.5)


def _fmt(ns):
    """Return a time or (non-negative) duration as ROS prints it: ``10.033000000``."""
    return f"{ns // NS}.{ns % NS:09d}"


def _to_sec(ns):
    """ROS's ``toSec()``: seconds plus 1e-9 times the nanoseconds."""
    sec, nsec = divmod(ns, NS)
    return float(sec) + 1e-9 * float(nsec)


def _rostime(ns):
    from rospy.rostime import Time

    return Time(ns // NS, ns % NS)


# -- tf2's LinearMath, operation for operation ----------------------------------------------
def _qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by + ay * bw + az * bx - ax * bz,
            aw * bz + az * bw + ax * by - ay * bx,
            aw * bw - ax * bx - ay * by - az * bz)


def _rotate(r, v):
    """``quatRotate(r, v)``: ``(r * v) * r.inverse()``."""
    rx, ry, rz, rw = r
    vx, vy, vz = v
    qx = rw * vx + ry * vz - rz * vy
    qy = rw * vy + rz * vx - rx * vz
    qz = rw * vz + rx * vy - ry * vx
    qw = -rx * vx - ry * vy - rz * vz
    ix, iy, iz, iw = -rx, -ry, -rz, rw
    return (qw * ix + qx * iw + qy * iz - qz * iy,
            qw * iy + qy * iw + qz * ix - qx * iz,
            qw * iz + qz * iw + qx * iy - qy * ix)


def _add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _neg3(a):
    return (-a[0], -a[1], -a[2])


def _inverse(q):
    return (-q[0], -q[1], -q[2], q[3])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]


def _acos(x):
    return math.acos(-1.0 if x < -1.0 else 1.0 if x > 1.0 else x)


def _slerp(q, r, t):
    """``tf2::slerp(q, r, t)`` (angleShortestPath, then the long-angle case)."""
    s = math.sqrt(_dot(q, q) * _dot(r, r))
    if _dot(q, r) < 0:
        angle = _acos(_dot(q, (-r[0], -r[1], -r[2], -r[3])) / s) * 2.0
    else:
        angle = _acos(_dot(q, r) / s) * 2.0
    theta = angle / 2.0
    if theta == 0.0:
        return q
    d = 1.0 / math.sin(theta)
    s0 = math.sin((1.0 - t) * theta)
    s1 = math.sin(t * theta)
    if _dot(q, r) < 0:
        return ((q[0] * s0 + -r[0] * s1) * d, (q[1] * s0 + -r[1] * s1) * d,
                (q[2] * s0 + -r[2] * s1) * d, (q[3] * s0 + -r[3] * s1) * d)
    return ((q[0] * s0 + r[0] * s1) * d, (q[1] * s0 + r[1] * s1) * d,
            (q[2] * s0 + r[2] * s1) * d, (q[3] * s0 + r[3] * s1) * d)


_IDENTITY_Q = (0.0, 0.0, 0.0, 1.0)
_ZERO_V = (0.0, 0.0, 0.0)


# -- one frame's transforms ----------------------------------------------------------------
class _Cache:
    """A child frame's transforms to its parent, oldest first (tf2's ``TimeCache``)."""

    __slots__ = ("items", "max_ns", "stamps")

    def __init__(self, max_ns):
        self.max_ns = max_ns
        self.stamps = []  # ns, ascending
        self.items = []  # (parent, translation, rotation), in the same order

    def insert(self, stamp, item):
        """Store a transform; return "", "old" or "repeated" (the last two: dropped)."""
        stamps = self.stamps
        if not stamps or stamp > stamps[-1]:
            stamps.append(stamp)
            self.items.append(item)
        else:
            if stamps[-1] > stamp + self.max_ns:
                return "old"
            i = bisect.bisect_left(stamps, stamp)
            if stamps[i] == stamp:
                return "repeated"
            stamps.insert(i, stamp)
            self.items.insert(i, item)
        # prune what is older than the newest minus the cache time
        cut = bisect.bisect_left(stamps, stamps[-1] - self.max_ns)
        if cut:
            del stamps[:cut]
            del self.items[:cut]
        return ""

    def latest(self):
        """Return (newest stamp, its parent), or (0, None) if empty."""
        if not self.stamps:
            return 0, None
        return self.stamps[-1], self.items[-1][0]

    def get(self, t):
        """Return ((parent, translation, rotation), "") at ``t`` ns, or (None, error)."""
        stamps = self.stamps
        n = len(stamps)
        if n == 0:
            return None, ""
        if t == 0:
            return self.items[-1], ""
        if n == 1:
            if stamps[0] == t:
                return self.items[0], ""
            return None, (f"Lookup would require extrapolation at time {_fmt(t)}, but only "
                          f"time {_fmt(stamps[0])} is in the buffer")
        latest, earliest = stamps[-1], stamps[0]
        if t == latest:
            return self.items[-1], ""
        if t == earliest:
            return self.items[0], ""
        if t > latest:
            return None, (f"Lookup would require extrapolation {_fmt(t - latest)}s into the "
                          f"future.  Requested time {_fmt(t)} but the latest data is at time "
                          f"{_fmt(latest)}")
        if t < earliest:
            return None, (f"Lookup would require extrapolation {_fmt(earliest - t)}s into the "
                          f"past.  Requested time {_fmt(t)} but the earliest data is at time "
                          f"{_fmt(earliest)}")
        i = bisect.bisect_right(stamps, t) - 1  # the newest at or before t
        one, two = self.items[i], self.items[i + 1]
        if one[0] != two[0]:  # the parent changed in between: no interpolation
            return one, ""
        t1, t2 = stamps[i], stamps[i + 1]
        ratio = _to_sec(t - t1) / _to_sec(t2 - t1)
        s = 1.0 - ratio
        a, b = one[1], two[1]
        translation = (s * a[0] + ratio * b[0], s * a[1] + ratio * b[1], s * a[2] + ratio * b[2])
        return (one[0], translation, _slerp(one[2], two[2], ratio)), ""


class _Accum:
    """tf2's ``TransformAccum``: the walk's two halves, then the result."""

    __slots__ = ("result_q", "result_v", "source_q", "source_v", "st", "target_q", "target_v",
                 "time")

    def __init__(self):
        self.source_q, self.source_v = _IDENTITY_Q, _ZERO_V
        self.target_q, self.target_v = _IDENTITY_Q, _ZERO_V
        self.result_q, self.result_v = _IDENTITY_Q, _ZERO_V
        self.st = None
        self.time = 0

    def gather(self, cache, t):
        self.st, error = cache.get(t)
        return (None, error) if self.st is None else (self.st[0], "")

    def accum(self, source):
        _, translation, rotation = self.st
        if source:
            self.source_v = _add(_rotate(rotation, self.source_v), translation)
            self.source_q = _qmul(rotation, self.source_q)
        else:
            self.target_v = _add(_rotate(rotation, self.target_v), translation)
            self.target_q = _qmul(rotation, self.target_q)

    def finalize(self, end, t):
        if end == "target_parent_of_source":
            self.result_v, self.result_q = self.source_v, self.source_q
        elif end == "source_parent_of_target":
            inv_q = _inverse(self.target_q)
            self.result_v, self.result_q = _rotate(inv_q, _neg3(self.target_v)), inv_q
        elif end == "full_path":
            inv_q = _inverse(self.target_q)
            inv_v = _rotate(inv_q, _neg3(self.target_v))
            self.result_v = _add(_rotate(inv_q, self.source_v), inv_v)
            self.result_q = _qmul(inv_q, self.source_q)
        self.time = t


# -- the buffer --------------------------------------------------------------------------------
def _frame_arg(value, position):
    if not isinstance(value, str):
        kind = "None" if value is None else type(value).__name__
        raise TypeError(f"argument {position} must be str, not {kind}")
    return value


def _warn(text):
    sys.stderr.write(f"Warning: {text}\n")


def _error(text):
    sys.stderr.write(f"Error:   {text}\n")


class BufferCore:
    """tf2's ``BufferCore`` (``tf2_py.BufferCore``): frames, their caches, the lookups.

    Parameters
    ----------
    cache_time : rospy.Duration, optional
        How long each frame's transforms are kept (10 s by default).
    """

    def __init__(self, cache_time=None):
        self._max_ns = DEFAULT_CACHE_NS if cache_time is None else _time_ns(cache_time)
        self._lock = threading.RLock()
        self._frames = {}  # every frame name seen (a child or a parent) -> its cache or None
        self._authority = {}

    # -- frames ------------------------------------------------------------------------
    def _validate(self, function, frame):
        """tf2's validateFrameId: raise for an empty, slashed or unknown frame."""
        if not frame:
            raise InvalidArgumentException(
                f"Invalid argument passed to {function} in tf2 frame_ids cannot be empty")
        if frame.startswith("/"):
            raise InvalidArgumentException(
                f'Invalid argument "{frame}" passed to {function} in tf2 frame_ids cannot '
                "start with a '/' like: ")
        if frame not in self._frames:
            raise LookupException(f'"{frame}" passed to {function} does not exist. ')

    def _connectivity(self, source, target):
        return (f"Could not find a connection between '{target}' and '{source}' because they "
                "are not part of the same tree.Tf has two or more unconnected trees.")

    # -- writing ---------------------------------------------------------------------------
    def set_transform(self, transform, authority):
        """Store a ``geometry_msgs/TransformStamped`` (tf2's checks and warnings).

        Parameters
        ----------
        transform : geometry_msgs.msg.TransformStamped
            The transform of ``child_frame_id`` in ``header.frame_id`` at ``header.stamp``.
        authority : str
            Who sent it (shown in :meth:`all_frames_as_yaml`).
        """
        child = transform.child_frame_id.lstrip("/")
        parent = transform.header.frame_id.lstrip("/")
        t, r = transform.transform.translation, transform.transform.rotation
        translation = (float(t.x), float(t.y), float(t.z))
        rotation = (float(r.x), float(r.y), float(r.z), float(r.w))
        stamp = _time_ns(transform.header.stamp)
        errors = []
        if child == parent:
            errors.append(f'TF_SELF_TRANSFORM: Ignoring transform from authority "{authority}" '
                          f'with frame_id and child_frame_id  "{child}" because they are the '
                          "same")
        if not child:
            errors.append(f'TF_NO_CHILD_FRAME_ID: Ignoring transform from authority '
                          f'"{authority}" because child_frame_id not set ')
        if not parent:
            errors.append(f'TF_NO_FRAME_ID: Ignoring transform with child_frame_id "{child}"  '
                          f'from authority "{authority}" because frame_id not set')
        if any(math.isnan(v) for v in (*translation, *rotation)):
            errors.append(f'TF_NAN_INPUT: Ignoring transform for child_frame_id "{child}" from '
                          f'authority "{authority}" because of a nan value in the transform')
        if not abs(_dot(rotation, rotation) - 1.0) < 10e-6:
            errors.append(f'TF_DENORMALIZED_QUATERNION: Ignoring transform for child_frame_id '
                          f'"{child}" from authority "{authority}" because of an invalid '
                          "quaternion in the transform")
        if errors:
            for text in errors:
                _error(text)
            return
        with self._lock:
            why = self._store(stamp, parent, child, translation, rotation, authority)
        if why == "repeated":
            _warn(f"TF_REPEATED_DATA ignoring data with redundant timestamp for frame {child} "
                  f"at time {stamp / NS:.6f} according to authority {authority}")
        elif why == "old":
            _warn("TF_OLD_DATA ignoring data from the past (Possible reasons are listed at "
                  f"http://wiki.ros.org/tf/Errors%20explained) for frame {child} at time "
                  f"{stamp / NS:.6f} according to authority {authority}")

    def _store(self, stamp, parent, child, translation, rotation, authority):
        frames = self._frames
        cache = frames.get(child)
        if cache is None:
            cache = frames[child] = _Cache(self._max_ns)
        if parent not in frames:
            frames[parent] = None
        why = cache.insert(stamp, (parent, translation, rotation))
        if not why:
            self._authority[child] = authority
        return why

    def _feed(self, stamp, parent, child, translation, rotation):
        """Take one of the simulator's transforms (valid by construction; from ``/gazebo``)."""
        with self._lock:
            self._store(stamp, parent, child, translation, rotation, "/gazebo")

    def clear(self):
        """Forget every transform (the frames stay known, as in tf2)."""
        with self._lock:
            for cache in self._frames.values():
                if cache is not None:
                    cache.stamps.clear()
                    cache.items.clear()

    # -- the walk (tf2's walkToTopParent and getLatestCommonTime) -------------------------
    def _latest_common(self, target, source):
        """Return (ns, "") or (None, error): the latest time every link of the path has."""
        frames = self._frames
        if source == target:
            cache = frames.get(source)
            return (cache.latest()[0] if cache is not None else 0), ""
        chain = []  # (latest, parent) from the source up
        frame = source
        common = None
        while frame is not None:
            cache = frames.get(frame)
            if cache is None:
                break
            latest, parent = cache.latest()
            if parent is None:
                break
            if latest:
                common = latest if common is None else min(common, latest)
            chain.append((latest, parent))
            frame = parent
            if frame == target:
                return (common or 0), ""
        frame = target
        common = None
        common_parent = None
        while True:
            cache = frames.get(frame)
            if cache is None:
                break
            latest, parent = cache.latest()
            if parent is None:
                break
            if latest:
                common = latest if common is None else min(common, latest)
            if any(p == parent for _, p in chain):
                common_parent = parent
                break
            frame = parent
            if frame == source:
                return (common or 0), ""
        if common_parent is None:
            return None, self._connectivity(source, target)
        for latest, parent in chain:
            if latest:
                common = latest if common is None else min(common, latest)
            if parent == common_parent:
                break
        return (common or 0), ""

    def _walk(self, accum, t, target, source):
        """Return "" or (kind, error): fill ``accum`` with the transform at ``t`` ns."""
        if source == target:
            accum.finalize("identity", t)
            return ""
        if t == 0:
            t, error = self._latest_common(target, source)
            if t is None:
                return ConnectivityException, error
        frames = self._frames
        frame = source
        top_parent = frame
        extrapolation_error = ""
        extrapolation_maybe = False
        while frame is not None:
            cache = frames.get(frame)
            if cache is None:
                top_parent = frame
                break
            parent, error = accum.gather(cache, t)
            if parent is None:
                top_parent = frame
                extrapolation_error = error
                extrapolation_maybe = True
                break
            if frame == target:
                accum.finalize("target_parent_of_source", t)
                return ""
            accum.accum(True)
            top_parent = frame
            frame = parent
        frame = target
        suffix = f", when looking up transform from frame [{source}] to frame [{target}]"
        while frame != top_parent:
            cache = frames.get(frame)
            if cache is None:
                break
            parent, error = accum.gather(cache, t)
            if parent is None:
                return ExtrapolationException, error + suffix
            if frame == source:
                accum.finalize("source_parent_of_target", t)
                return ""
            accum.accum(False)
            frame = parent
        if frame != top_parent:
            if extrapolation_maybe:
                return ExtrapolationException, extrapolation_error + suffix
            return ConnectivityException, self._connectivity(source, target)
        accum.finalize("full_path", t)
        return ""

    # -- reading ------------------------------------------------------------------------------
    def lookup_transform_core(self, target_frame, source_frame, time):
        """Return the transform of ``source_frame`` in ``target_frame`` at ``time``.

        Parameters
        ----------
        target_frame, source_frame : str
            Frame names (no leading ``/`` in tf2).
        time : rospy.Time
            ``rospy.Time(0)`` for the latest common time.

        Returns
        -------
        geometry_msgs.msg.TransformStamped
            Stamped with the time used.
        """
        from geometry_msgs.msg import TransformStamped

        _frame_arg(target_frame, 1)
        _frame_arg(source_frame, 2)
        t = _time_ns(time)
        out = TransformStamped()
        out.header.frame_id = target_frame
        out.child_frame_id = source_frame
        with self._lock:
            if target_frame == source_frame:
                if t == 0:
                    cache = self._frames.get(target_frame)
                    stamp = cache.latest()[0] if cache is not None else 0
                else:
                    stamp = t
                out.header.stamp = _rostime(stamp)
                out.transform.rotation.w = 1.0
                return out
            self._validate("lookupTransform argument target_frame", target_frame)
            self._validate("lookupTransform argument source_frame", source_frame)
            accum = _Accum()
            failed = self._walk(accum, t, target_frame, source_frame)
        if failed:
            raise failed[0](failed[1])
        out.header.stamp = _rostime(accum.time)
        tr, ro = out.transform.translation, out.transform.rotation
        tr.x, tr.y, tr.z = accum.result_v
        ro.x, ro.y, ro.z, ro.w = accum.result_q
        return out

    def can_transform_core(self, target_frame, source_frame, time):
        """Return ``(1, "")`` if the transform can be looked up now, else ``(0, why)``.

        Parameters
        ----------
        target_frame, source_frame : str
            Frame names.
        time : rospy.Time
            ``rospy.Time(0)`` for the latest common time.

        Returns
        -------
        tuple of (int, str)
            1 or 0, and tf2's reason.
        """
        _frame_arg(target_frame, 1)
        _frame_arg(source_frame, 2)
        t = _time_ns(time)
        if target_frame == source_frame:
            return 1, ""
        for what, frame in (("target_frame", target_frame), ("source_frame", source_frame)):
            if not frame:
                _warn(f"Invalid argument passed to canTransform argument {what} in tf2 "
                      "frame_ids cannot be empty")
                return 0, ""
            if frame.startswith("/"):
                _warn(f'Invalid argument "{frame}" passed to canTransform argument {what} in '
                      "tf2 frame_ids cannot start with a '/' like: ")
                return 0, ""
        with self._lock:
            missing = []
            if target_frame not in self._frames:
                missing.append(f"canTransform: target_frame {target_frame} does not exist.")
            if source_frame not in self._frames:
                missing.append(f"canTransform: source_frame {source_frame} does not exist.")
            if missing:
                return 0, " ".join(missing)
            failed = self._walk(_Accum(), t, target_frame, source_frame)
        return (0, failed[1]) if failed else (1, "")

    def get_latest_common_time(self, target_frame, source_frame):
        """Return the latest time at which the two frames can be transformed.

        Parameters
        ----------
        target_frame, source_frame : str
            Frame names.

        Returns
        -------
        rospy.Time
            ``rospy.Time(0)`` if no link of the path carries a time.
        """
        _frame_arg(target_frame, 1)
        _frame_arg(source_frame, 2)
        with self._lock:
            self._validate("get_latest_common_time", target_frame)
            self._validate("get_latest_common_time", source_frame)
            t, error = self._latest_common(target_frame, source_frame)
        if t is None:
            raise TransformException(error)
        return _rostime(t)

    def _with_data(self):
        """Return the frames that hold a transform, in the order tf2 numbers them."""
        return [(f, c) for f, c in self._frames.items() if c is not None and c.stamps]

    def all_frames_as_yaml(self):
        """Return the frames that hold transforms, as tf2's YAML.

        Returns
        -------
        str
            One block per frame: parent, broadcaster, rate and times.
        """
        out = []
        with self._lock:
            for frame, cache in self._with_data():
                newest, oldest = cache.stamps[-1], cache.stamps[0]
                rate = len(cache.stamps) / max(_to_sec(newest) - _to_sec(oldest), 0.0001)
                out.append(
                    f"{frame}: \n  parent: '{cache.items[-1][0]}'\n"
                    f"  broadcaster: '{self._authority.get(frame, '')}'\n  rate: {rate:.3f}\n"
                    f"  most_recent_transform: {_to_sec(newest):.3f}\n"
                    f"  oldest_transform: {_to_sec(oldest):.3f}\n"
                    f"  buffer_length: {_to_sec(newest - oldest):.3f}\n")
        return "".join(out)

    def all_frames_as_string(self):
        """Return one line per frame that holds transforms: ``Frame X exists with parent Y.``.

        Returns
        -------
        str
            The lines, each ending in a newline.
        """
        with self._lock:
            return "".join(f"Frame {frame} exists with parent {cache.items[-1][0]}.\n"
                           for frame, cache in self._with_data())

    def _frame_strings(self):
        with self._lock:
            return [frame for frame, _ in self._with_data()]


class Buffer(BufferCore):
    """``tf2_ros.Buffer``: the core's lookups, with tf2_ros's waiting ``timeout``.

    Parameters
    ----------
    cache_time : rospy.Duration, optional
        How long each frame's transforms are kept (10 s by default).
    debug : bool
        Ignored (in ROS it advertises the ``~tf2_frames`` service).
    """

    def __init__(self, cache_time=None, debug=True):
        super().__init__(cache_time)
        self.CAN_TRANSFORM_POLLING_SCALE = DEFAULT_CAN_TRANSFORM_POLLING_SCALE

    def lookup_transform(self, target_frame, source_frame, time, timeout=None):
        """Return the transform of ``source_frame`` in ``target_frame`` at ``time``.

        Parameters
        ----------
        target_frame, source_frame : str
            Frame names.
        time : rospy.Time
            ``rospy.Time(0)`` for the latest.
        timeout : rospy.Duration, optional
            How long to wait (simulated time) for the transform to become available.

        Returns
        -------
        geometry_msgs.msg.TransformStamped
            The transform; raises tf2's exceptions as ROS does.
        """
        self.can_transform(target_frame, source_frame, time, timeout)
        return self.lookup_transform_core(target_frame, source_frame, time)

    def can_transform(self, target_frame, source_frame, time, timeout=None,
                      return_debug_tuple=False):
        """Return whether the transform is available, waiting up to ``timeout`` for it.

        Parameters
        ----------
        target_frame, source_frame : str
            Frame names.
        time : rospy.Time
            ``rospy.Time(0)`` for the latest.
        timeout : rospy.Duration, optional
            How long to wait; polled every 1 % of it with ``rospy.sleep``, as tf2_ros does.
        return_debug_tuple : bool
            Return ``(result, reason)`` instead of the result alone.

        Returns
        -------
        int or tuple
            1 or 0 (and the reason).
        """
        import rospy

        if timeout is None:
            timeout = rospy.Duration(0.0)
        if timeout != rospy.Duration(0.0):
            start_time = rospy.Time.now()
            polling_interval = timeout * self.CAN_TRANSFORM_POLLING_SCALE
            while (rospy.Time.now() < start_time + timeout
                   and not self.can_transform_core(target_frame, source_frame, time)[0]
                   and (rospy.Time.now() + rospy.Duration(3.0)) >= start_time):
                rospy.sleep(polling_interval)
        core_result = self.can_transform_core(target_frame, source_frame, time)
        if return_debug_tuple:
            return core_result
        return core_result[0]

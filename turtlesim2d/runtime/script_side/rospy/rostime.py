"""ROS time for the stand-in (``rospy.rostime``): always simulated time, as with /use_sim_time."""

import genpy
from rospy import _sim
from rospy.exceptions import ROSInitException

__all__ = ["Duration", "Time", "get_rostime", "get_time", "is_wallclock", "wallsleep"]


class Duration(genpy.Duration):
    """A span of ROS time (``rospy.Duration``)."""

    __slots__ = []

    def __repr__(self):
        return f"rospy.Duration[{self.to_nsec()}]"

    @classmethod
    def from_seconds(cls, float_seconds):
        """Build from seconds (deprecated alias of ``from_sec``)."""
        return cls.from_sec(float_seconds)


class Time(genpy.Time):
    """A point in ROS time (``rospy.Time``)."""

    __slots__ = []

    def __repr__(self):
        return f"rospy.Time[{self.to_nsec()}]"

    @staticmethod
    def now():
        """Return the current ROS (simulated) time."""
        return get_rostime()

    @classmethod
    def from_seconds(cls, float_secs):
        """Build from seconds (deprecated alias of ``from_sec``)."""
        return cls.from_sec(float_secs)


def _from_ns(ns):
    return Time(ns // 1_000_000_000, ns % 1_000_000_000)


def get_rostime():
    """Return the current time as a :class:`Time`."""
    world = _sim.world
    if not world.initialized:
        raise ROSInitException("time is not initialized. Have you called init_node()?")
    world.touch()
    return _from_ns(world.ros_now_ns())


def get_time():
    """Return the current time in seconds (float)."""
    return get_rostime().to_sec()


def is_wallclock():
    """Return False: the stand-in always runs on simulated time."""
    return False


def wallsleep(duration):
    """Sleep ``duration`` seconds; simulated time passes as in Gazebo at real-time factor 1."""
    if isinstance(duration, genpy.Duration):
        duration = duration.to_sec()
    _sim.world.sleep_seconds(duration, interruptible=False)

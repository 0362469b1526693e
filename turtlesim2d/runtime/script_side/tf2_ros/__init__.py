"""Stand-in for ``tf2_ros``: a transform ``Buffer`` and a ``TransformListener`` that fills it.

The simulator, as Gazebo's ``gazebo_ros_diff_drive`` with ``publishTf`` (the Burger's
``turtlebot3_burger.gazebo.xacro``), broadcasts the ``odom`` -> ``base_footprint`` transform
at each odometry update: the same pose as the odometry message, stamped with the update's
time. A :class:`TransformListener` puts each one in its buffer when the odometry is
delivered (at the update's stamp, before the sleep that spans it returns), so::

    buffer = tf2_ros.Buffer()
    listener = tf2_ros.TransformListener(buffer)
    t = buffer.lookup_transform("odom", "base_footprint", rospy.Time(0))

works as in ROS, with tf2's errors until the first update has arrived. The buffer's lookups
are tf2's own (:mod:`tf2_ros.buffer`). No ``/tf_static`` transforms exist (Gazebo's plugin
publishes none). What the script broadcasts itself (:class:`TransformBroadcaster`,
:class:`StaticTransformBroadcaster`) is accepted and dropped, and the report's events say so.
"""

import weakref

import rospy
from rospy import _sim
from tf2_ros.buffer import (
    Buffer,
    BufferCore,
    ConnectivityException,
    ExtrapolationException,
    InvalidArgumentException,
    LookupException,
    TimeoutException,
    TransformException,
)

__all__ = [
    "Buffer",
    "BufferCore",
    "ConnectivityException",
    "ExtrapolationException",
    "InvalidArgumentException",
    "LookupException",
    "StaticTransformBroadcaster",
    "TimeoutException",
    "TransformBroadcaster",
    "TransformException",
    "TransformListener",
]


class TransformListener:
    """Fill ``buffer`` with the simulator's transforms from now on (``/tf`` in ROS).

    Parameters
    ----------
    buffer : tf2_ros.Buffer
        The buffer to fill. It is fed as long as it exists (in ROS the listener's
        subscription keeps it alive), until :meth:`unregister`.
    queue_size, buff_size, tcp_nodelay
        Accepted, as rospy's subscriber options; they change nothing here.
    """

    def __init__(self, buffer, queue_size=None, buff_size=65536, tcp_nodelay=False):
        self.buffer = buffer
        # rospy.Time.now(), as the real listener: before init_node it raises ROSInitException.
        self.last_update = rospy.Time.now()
        self._ref = weakref.ref(buffer)
        _sim.world.add_tf_buffer(self._ref)

    def unregister(self):
        """Stop filling the buffer."""
        _sim.world.remove_tf_buffer(self._ref)


class TransformBroadcaster:
    """Accept transforms and drop them: nothing in the simulation reads the script's ``/tf``.

    Parameters
    ----------
    queue_size : int
        Accepted, as rospy's publisher option.
    """

    def __init__(self, queue_size=100):
        self._noted = False

    def sendTransform(self, transform):
        """Drop ``transform`` (a TransformStamped or a list of them); noted once."""
        if not self._noted:
            self._noted = True
            _sim.world.note("tf2_ros.TransformBroadcaster.sendTransform: transforms the "
                            "script broadcasts are dropped (only the simulator's reach /tf)")


class StaticTransformBroadcaster(TransformBroadcaster):
    """Accept static transforms and drop them (noted once)."""

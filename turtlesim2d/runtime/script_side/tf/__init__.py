"""Stand-in for ``tf`` (rospy 1.16's tf 1.13): listener, transformer, ``tf.transformations``.

As in ROS, tf here is a thin layer over tf2 (:mod:`tf2_ros`): a :class:`TransformListener`
keeps a ``tf2_ros.Buffer`` that the simulator's ``odom`` -> ``base_footprint`` transform
reaches at each odometry update (30 Hz, stamped with the update's time, the same pose as the
odometry message), so the way some scripts read their pose::

    listener = tf.TransformListener()
    listener.waitForTransform("odom", "base_footprint", rospy.Time(0), rospy.Duration(4.0))
    (x, y, z), (qx, qy, qz, qw) = listener.lookupTransform("odom", "base_footprint",
                                                           rospy.Time(0))

behaves as with Gazebo: ``rospy.Time(0)`` is the latest transform, a given time is
interpolated between the two updates around it, and before the first update has arrived,
or outside the last 10 s, the lookup raises ``tf.LookupException`` or
``tf.ExtrapolationException`` with tf2's messages. A leading ``/`` on a frame name is
dropped, as tf does. :class:`TransformBroadcaster` accepts transforms and drops them
(nothing in the simulation reads the script's own ``/tf``); the report's events say so.
"""

import geometry_msgs.msg
import numpy
import tf2_ros
from tf import transformations
from tf2_ros import (
    ConnectivityException,
    ExtrapolationException,
    LookupException,
)
from tf2_ros import (
    TransformException as Exception,  # tf's own name for it
)

__all__ = [
    "ConnectivityException",
    "Exception",
    "ExtrapolationException",
    "LookupException",
    "TransformBroadcaster",
    "TransformListener",
    "Transformer",
    "TransformerROS",
    "transformations",
]


def _strip(frame):
    return frame[1:] if frame.startswith("/") else frame


class Transformer:
    """A tf2 buffer behind tf's API (``tf.Transformer``).

    Parameters
    ----------
    interpolate : bool
        Ignored, as in tf (tf2 always interpolates).
    cache_time : rospy.Duration, optional
        How long transforms are kept (10 s by default).
    """

    def __init__(self, interpolate=True, cache_time=None):
        self._buffer = tf2_ros.Buffer(cache_time, debug=False)
        self._using_dedicated_thread = False

    def allFramesAsString(self):
        """Return one line per frame: ``Frame X exists with parent Y.``."""
        return self._buffer.all_frames_as_string()

    def setTransform(self, transform, authority="default_authority"):
        """Store a geometry_msgs/TransformStamped."""
        self._buffer.set_transform(transform, authority)

    def canTransform(self, target_frame, source_frame, time):
        """Return 1 if the transform is available at ``time``, else 0."""
        return self._buffer.can_transform(_strip(target_frame), _strip(source_frame), time)

    def waitForTransform(self, target_frame, source_frame, time, timeout,
                         polling_sleep_duration=None):
        """Wait up to ``timeout`` (simulated time) for the transform; raise tf.Exception."""
        if not self._using_dedicated_thread:
            raise Exception("cannot wait for transform without a dedicated thread that "
                            "listens to incoming TF messages")
        can, error = self._buffer.can_transform(_strip(target_frame), _strip(source_frame),
                                                time, timeout, return_debug_tuple=True)
        if not can:
            raise Exception(error or f'no such transformation: "{source_frame}" -> '
                                     f'"{target_frame}"')

    def clear(self):
        """Forget every transform."""
        self._buffer.clear()

    def frameExists(self, frame_id):
        """Return whether ``frame_id`` has a parent in the buffer (tf's rule: not a root)."""
        return frame_id in self.getFrameStrings()

    def getFrameStrings(self):
        """Return the frames that hold a transform to a parent."""
        return self._buffer._frame_strings()

    def getLatestCommonTime(self, source_frame, dest_frame):
        """Return the latest time (rospy.Time) at which the two frames can be transformed."""
        return self._buffer.get_latest_common_time(_strip(source_frame), _strip(dest_frame))

    def lookupTransform(self, target_frame, source_frame, time):
        """Return ``[x, y, z], [qx, qy, qz, qw]``: ``source_frame`` in ``target_frame``."""
        msg = self._buffer.lookup_transform(_strip(target_frame), _strip(source_frame), time)
        t, r = msg.transform.translation, msg.transform.rotation
        return [t.x, t.y, t.z], [r.x, r.y, r.z, r.w]

    def setUsingDedicatedThread(self, value):
        """Say whether transforms arrive by themselves (a listener's do)."""
        self._using_dedicated_thread = value

    def getTFPrefix(self):
        """Return "" (tf2 has no tf_prefix)."""
        return ""


class TransformerROS(Transformer):
    """A :class:`Transformer` that also transforms stamped geometry messages."""

    def asMatrix(self, target_frame, hdr):
        """Return the 4x4 matrix that takes ``hdr.frame_id`` at ``hdr.stamp`` to the target."""
        translation, rotation = self.lookupTransform(target_frame, hdr.frame_id, hdr.stamp)
        return self.fromTranslationRotation(translation, rotation)

    def fromTranslationRotation(self, translation, rotation):
        """Return the 4x4 matrix of a translation and an ``[x, y, z, w]`` rotation."""
        return numpy.dot(transformations.translation_matrix(translation),
                         transformations.quaternion_matrix(rotation))

    def _stamped(self, cls, target_frame, msg):
        out = cls()
        out.header.stamp = msg.header.stamp
        out.header.frame_id = target_frame
        return out

    def transformPoint(self, target_frame, ps):
        """Return a geometry_msgs/PointStamped in ``target_frame``."""
        mat44 = self.asMatrix(target_frame, ps.header)
        xyz = tuple(numpy.dot(mat44, numpy.array([ps.point.x, ps.point.y, ps.point.z, 1.0])))[:3]
        r = self._stamped(geometry_msgs.msg.PointStamped, target_frame, ps)
        r.point = geometry_msgs.msg.Point(*xyz)
        return r

    def transformVector3(self, target_frame, v3s):
        """Return a geometry_msgs/Vector3Stamped in ``target_frame`` (rotation only)."""
        mat44 = self.asMatrix(target_frame, v3s.header)
        mat44[0, 3] = mat44[1, 3] = mat44[2, 3] = 0.0
        v = v3s.vector
        xyz = tuple(numpy.dot(mat44, numpy.array([v.x, v.y, v.z, 1.0])))[:3]
        r = self._stamped(geometry_msgs.msg.Vector3Stamped, target_frame, v3s)
        r.vector = geometry_msgs.msg.Vector3(*xyz)
        return r

    def transformQuaternion(self, target_frame, ps):
        """Return a geometry_msgs/QuaternionStamped in ``target_frame``."""
        mat44 = self.asMatrix(target_frame, ps.header)
        q = ps.quaternion
        txpose = numpy.dot(mat44, transformations.quaternion_matrix((q.x, q.y, q.z, q.w)))
        r = self._stamped(geometry_msgs.msg.QuaternionStamped, target_frame, ps)
        r.quaternion = geometry_msgs.msg.Quaternion(
            *tuple(transformations.quaternion_from_matrix(txpose)))
        return r

    def transformPose(self, target_frame, ps):
        """Return a geometry_msgs/PoseStamped in ``target_frame``."""
        mat44 = self.asMatrix(target_frame, ps.header)
        p, q = ps.pose.position, ps.pose.orientation
        pose44 = numpy.dot(transformations.translation_matrix((p.x, p.y, p.z)),
                           transformations.quaternion_matrix((q.x, q.y, q.z, q.w)))
        txpose = numpy.dot(mat44, pose44)
        xyz = tuple(transformations.translation_from_matrix(txpose))[:3]
        quat = tuple(transformations.quaternion_from_matrix(txpose))
        r = self._stamped(geometry_msgs.msg.PoseStamped, target_frame, ps)
        r.pose = geometry_msgs.msg.Pose(geometry_msgs.msg.Point(*xyz),
                                        geometry_msgs.msg.Quaternion(*quat))
        return r


class TransformListener(TransformerROS):
    """A :class:`TransformerROS` whose buffer the simulator's transforms reach.

    Parameters
    ----------
    *args, **kwargs
        As :class:`Transformer` (``interpolate``, ``cache_time``).
    """

    def __init__(self, *args, **kwargs):
        TransformerROS.__init__(self, *args, **kwargs)
        self._listener = tf2_ros.TransformListener(self._buffer)
        self.setUsingDedicatedThread(True)


class TransformBroadcaster:
    """Accept transforms and drop them (``tf.TransformBroadcaster``); noted once.

    Parameters
    ----------
    queue_size : int
        Accepted, as rospy's publisher option.
    """

    def __init__(self, queue_size=100):
        self._broadcaster = tf2_ros.TransformBroadcaster(queue_size)

    def sendTransform(self, translation, rotation, time, child, parent):
        """Drop the transform of ``child`` in ``parent``."""
        self._broadcaster.sendTransform(None)

    def sendTransformMessage(self, transform):
        """Drop a geometry_msgs/TransformStamped."""
        self._broadcaster.sendTransform(transform)

"""Stand-in for ``tf``: ``tf.transformations`` and the exception names.

The simulator publishes no ``/tf`` tree (neither in-process nor as the ``--ros`` node), so
``TransformListener.lookupTransform`` raises ``LookupException`` with a message that says
to read the pose from the ``odom`` topic, as the assignment's template does.
``TransformBroadcaster.sendTransform`` accepts and drops its transforms.
"""

from tf import transformations

__all__ = [
    "ConnectivityException",
    "Exception",
    "ExtrapolationException",
    "LookupException",
    "TransformBroadcaster",
    "TransformListener",
    "transformations",
]


class Exception(Exception):
    """Base of the tf errors (``tf2_ros.TransformException``)."""


class LookupException(Exception):
    """A frame is unknown."""


class ConnectivityException(Exception):
    """Two frames are not connected."""


class ExtrapolationException(Exception):
    """A transform is asked for a time outside the buffer."""


class TransformListener:
    """A listener on a tf tree that the simulator does not publish."""

    def __init__(self, *args, **kwargs):
        pass

    def waitForTransform(self, target_frame, source_frame, time, timeout, polling_sleep_duration=None):  # noqa: E501
        """Raise: no transforms are published."""
        self.lookupTransform(target_frame, source_frame, time)

    def lookupTransform(self, target_frame, source_frame, time):
        """Raise: no transforms are published."""
        raise LookupException(
            f'"{target_frame}" passed to lookupTransform argument target_frame does not exist. '
            "(turtlesim2d publishes no /tf tree: read the pose from the odom topic, "
            "nav_msgs/Odometry, as the assignment's template does)"
        )

    def canTransform(self, target_frame, source_frame, time):
        """Return False: no transforms are published."""
        return False

    def frameExists(self, frame_id):
        """Return False: no transforms are published."""
        return False


class TransformBroadcaster:
    """A broadcaster whose transforms go nowhere."""

    def __init__(self, *args, **kwargs):
        pass

    def sendTransform(self, translation, rotation, time, child, parent):
        """Drop the transform."""

    def sendTransformMessage(self, transform):
        """Drop the transform."""

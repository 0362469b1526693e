"""rospy's exceptions (``rospy.exceptions``), with the real class hierarchy."""

__all__ = [
    "ROSException",
    "ROSInitException",
    "ROSInternalException",
    "ROSInterruptException",
    "ROSSerializationException",
    "ROSTimeMovedBackwardsException",
    "TransportException",
    "TransportInitError",
    "TransportTerminated",
]


class ROSException(Exception):
    """Base exception class for ROS clients."""


class ROSSerializationException(ROSException):
    """A message could not be serialized."""


class ROSInitException(ROSException):
    """Exception for errors initializing ROS state."""


class ROSInterruptException(ROSException, KeyboardInterrupt):
    """An operation was interrupted by ROS shutdown (a KeyboardInterrupt, as in rospy)."""


class ROSTimeMovedBackwardsException(ROSInterruptException):
    """ROS time moved backwards during a sleep."""

    def __init__(self, time):
        self.time = time
        super().__init__("ROS time moved backwards")


class ROSInternalException(Exception):
    """Base class for exceptions that are internal to the ROS system."""


class TransportException(ROSInternalException):
    """Base class for transport-related exceptions."""


class TransportTerminated(TransportException):
    """Internal class for representing broken connections."""


class TransportInitError(TransportException):
    """A transport could not be initialized."""

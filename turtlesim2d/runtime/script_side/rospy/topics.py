"""``rospy.topics``: Publisher and Subscriber on the simulated world."""

import warnings

import genpy
from rospy import _sim
from rospy.core import is_initialized, resolve_name
from rospy.exceptions import ROSException
from rospy.msg import args_kwds_to_message

__all__ = ["Message", "Publisher", "SubscribeListener", "Subscriber", "Topic"]

Message = genpy.Message


class SubscribeListener:
    """Callback interface for subscriber connections (never called in-process)."""

    def peer_subscribe(self, topic_name, topic_publish, peer_publish):
        """Do nothing (a peer subscribed)."""

    def peer_unsubscribe(self, topic_name, num_peers):
        """Do nothing (a peer unsubscribed)."""


class Topic:
    """Base of Publisher and Subscriber."""

    def __init__(self, name, data_class, reg_type):
        if not isinstance(name, str):
            raise ValueError("topic name is not a string")
        if not name:
            raise ValueError("topic name is empty")
        if data_class is None or not isinstance(data_class, type) or not issubclass(
            data_class, genpy.Message
        ):
            raise ValueError(f"data_class [{data_class}] is not a message data class")
        self.name = resolve_name(name)
        self.resolved_name = self.name
        self.data_class = data_class
        self.type = data_class._type
        self.md5sum = data_class._md5sum
        self.reg_type = reg_type
        self.impl = True

    def get_num_connections(self):
        """Return the number of connections: 1 where the simulator is at the other end, else 0."""
        return _sim.world.connections(self.name, self.reg_type == "pub")


class Subscriber(Topic):
    """Subscribe to a topic; ``odom`` carries the simulator's nav_msgs/Odometry at 30 Hz."""

    def __init__(self, name, data_class, callback=None, callback_args=None, queue_size=None,
                 buff_size=65536, tcp_nodelay=False):
        super().__init__(name, data_class, "sub")
        if callback is not None and not callable(callback):
            raise ValueError("Callback is not a callable")
        self.callback = callback
        self.callback_args = callback_args
        self._sub = _sim.world.subscribe(self.name, data_class, callback, callback_args)

    def unregister(self):
        """Stop receiving messages."""
        if self.impl:
            _sim.world.unsubscribe(self._sub)
            self.impl = None


class Publisher(Topic):
    """Publish on a topic; ``/cmd_vel`` and ``/reset`` (or TurtleBot2's names) reach the robot."""

    def __init__(self, name, data_class, subscriber_listener=None, tcp_nodelay=False,
                 latch=False, headers=None, queue_size=None):
        super().__init__(name, data_class, "pub")
        # rospy connects a new publisher to its subscribers a moment after it is made: what
        # it publishes before the clock has moved on is lost (a latched one keeps its last).
        world = _sim.world
        self._created_ns = world.now_ns
        self._latch = bool(latch)
        if queue_size is None:
            warnings.warn(
                "The publisher should be created with an explicit keyword argument "
                "'queue_size'. Please see http://wiki.ros.org/rospy/Overview/Publishers%20and"
                "%20Subscribers for more information.",
                SyntaxWarning,
                stacklevel=2,
            )

    def publish(self, *args, **kwds):
        """Publish a message (or the fields of a new one)."""
        if self.impl is None:
            raise ROSException("publish() to an unregistered() handle")
        if not is_initialized():
            raise ROSException(
                "ROS node has not been initialized yet. Please call init_node() first"
            )
        data = args_kwds_to_message(self.data_class, args, kwds)
        world = _sim.world
        connected = world.now_ns > self._created_ns
        world.publish(self.name, self.data_class, data, connected=connected, latch=self._latch)

    def get_num_connections(self):
        """Return 1 once the simulator has connected to this publisher (the clock has moved)."""
        if _sim.world.now_ns <= self._created_ns:
            return 0
        return super().get_num_connections()

    def unregister(self):
        """Stop publishing."""
        self.impl = None

"""Stand-in for ``tf2_msgs.msg``: ``TFMessage``, what ``/tf`` carries.

In-process, the simulator's ``odom`` -> ``base_footprint`` transform of each odometry update
reaches a ``rospy.Subscriber("/tf", TFMessage, ...)`` as one of these (see
:mod:`rospy._sim`), and ``tf.TransformListener`` / ``tf2_ros.TransformListener`` buffers.
"""

import geometry_msgs.msg  # noqa: F401  (registers geometry_msgs/TransformStamped)
from genpy import make_message

TFMessage = make_message("tf2_msgs", "TFMessage",
                         [("transforms", "geometry_msgs/TransformStamped[]")])

"""Stand-in for ``nav_msgs.msg``: ``Odometry`` (what Gazebo publishes on ``odom``) and ``Path``."""

import geometry_msgs.msg  # noqa: F401  (registers the nested geometry types)
from genpy import make_message

Odometry = make_message("nav_msgs", "Odometry",
                        [("header", "std_msgs/Header"), ("child_frame_id", "string"),
                         ("pose", "geometry_msgs/PoseWithCovariance"),
                         ("twist", "geometry_msgs/TwistWithCovariance")], header=True)
Path = make_message("nav_msgs", "Path", [("header", "std_msgs/Header"),
                                         ("poses", "geometry_msgs/PoseStamped[]")], header=True)

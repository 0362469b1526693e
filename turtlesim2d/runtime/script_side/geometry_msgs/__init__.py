"""Stand-in for the ROS message package ``geometry_msgs``: see :mod:`geometry_msgs.msg`."""

"""Stand-in for the ROS message package ``nav_msgs``: see :mod:`nav_msgs.msg`."""

"""Stand-in for the ROS message package ``std_msgs``: see :mod:`std_msgs.msg`."""

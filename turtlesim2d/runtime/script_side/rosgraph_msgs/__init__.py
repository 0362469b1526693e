"""Stand-in for the ROS message package ``rosgraph_msgs``: see :mod:`rosgraph_msgs.msg`."""

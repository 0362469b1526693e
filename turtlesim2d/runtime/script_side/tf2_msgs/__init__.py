"""Stand-in for the ROS message package ``tf2_msgs``: see :mod:`tf2_msgs.msg`."""

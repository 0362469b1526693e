"""In-process stand-ins for the ROS 1 Python packages a student's ``closed_loop.py`` imports.

The runner puts *this folder* first on the child's ``sys.path`` so that ``import rospy``,
``import tf``, ``from nav_msgs.msg import Odometry`` ... find these modules. Never import
them as ``turtlesim2d.runtime.stubs.rospy``: that would be a second copy with its own state.

Provided: ``rospy`` (nodes, topics, time, rates, shutdown, logging, parameters),
``genpy`` (``Message``, ``Time``, ``Duration``), ``tf`` (``tf.transformations``, the
listener) and ``tf2_ros`` (a port of tf2's buffer, fed with the simulator's ``odom`` ->
``base_footprint`` transform), ``std_msgs.msg``, ``geometry_msgs.msg``, ``nav_msgs.msg``,
``rosgraph_msgs.msg``, ``tf2_msgs.msg`` and a no-op ``roslib``. The messages have the real
field layout and defaults; the simulation behind the topics lives in ``rospy._sim``.
"""

"""``rospy.client``: the node functions (same objects as in :mod:`rospy.core`)."""

from rospy.core import *  # noqa: F403
from rospy.core import __all__  # noqa: F401

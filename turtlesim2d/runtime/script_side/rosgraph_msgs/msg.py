"""Stand-in for ``rosgraph_msgs.msg``: ``Clock``."""

from genpy import make_message

Clock = make_message("rosgraph_msgs", "Clock", [("clock", "time")])

"""Stand-in for ``roslib``: ``load_manifest`` is a no-op, as on catkin (since ROS Groovy)."""


def load_manifest(package_name, bootstrap_version="0.7"):
    """Do nothing (old rosbuild scripts call this first)."""
    return None

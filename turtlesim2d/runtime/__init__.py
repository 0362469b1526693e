"""Grade a student's unmodified ``closed_loop.py``: in-process, or against real ROS 1.

In-process (the default) the script runs in its box (:mod:`turtlesim2d.runtime.sandbox`)
with the kit's stand-ins for ``rospy``, ``tf``, ``tf2_ros``, ``std_msgs``,
``geometry_msgs``, ``nav_msgs``, ``rosgraph_msgs`` and ``tf2_msgs``
(``runtime/script_side``); the simulator, the clock and the ground-truth recorder stay in
the grader (:mod:`turtlesim2d.runtime.simulator`), in
lock-step with the script over one channel (:mod:`turtlesim2d.runtime.channel`): a
two-minute mission grades in about half a second, the same way every run. With
``ros=True`` it runs against real ROS 1 from Debian's packages
(:mod:`turtlesim2d.runtime.ros`), the simulator as a ROS node in Gazebo's place. Either way
the robot's ground truth is recorded at the plugin's 30 Hz by the grader's side and graded
by :func:`turtlesim2d.grading.grade`.

Examples
--------
>>> from turtlesim2d.runtime import grade_script
>>> result = grade_script("closed_loop.py")          # doctest: +SKIP
>>> print(result.report())                            # doctest: +SKIP
"""

from turtlesim2d.runtime.grader import (
    STATUSES,
    ScriptResult,
    find_scripts,
    folder_table,
    grade_folder,
    grade_script,
    regrade_folder,
)

__all__ = [
    "STATUSES",
    "ScriptResult",
    "find_scripts",
    "folder_table",
    "grade_folder",
    "grade_script",
    "regrade_folder",
]

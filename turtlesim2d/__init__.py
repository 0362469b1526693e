"""turtlesim2d: the TurtleBot3 Burger square assignment, offline.

The flow: :mod:`~turtlesim2d.model` is driven by :mod:`~turtlesim2d.controller`
inside :mod:`~turtlesim2d.mission`; a mission produces a trajectory; :mod:`~turtlesim2d.grading`
judges a trajectory, whoever made it.
"""

__version__ = "0.1.0"

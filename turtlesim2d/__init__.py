"""turtlesim2d: the TurtleBot3 Burger square assignment, offline.

The flow: :mod:`~turtlesim2d.model` is driven by :mod:`~turtlesim2d.controller`
inside :mod:`~turtlesim2d.mission`; a mission produces a trajectory; :mod:`~turtlesim2d.grading`
judges a trajectory, whoever made it.

Examples
--------
>>> import turtlesim2d as ts
>>> result = ts.run_mission(profile="burger")
>>> result.grade().vertices_reached
4
"""

from turtlesim2d.angles import angle_difference, wrap_angle
from turtlesim2d.assignment import SQUARE, TIME_LIMIT, TOLERANCE
from turtlesim2d.batch import BatchResult, run_batch
from turtlesim2d.controller import Controller, HeadingController
from turtlesim2d.errors import InputError
from turtlesim2d.faults import Faults, FaultyBurger, SlipEpisode
from turtlesim2d.grading import Grade, VertexResult, grade
from turtlesim2d.mission import DEFAULT_GAINS, Gains, MissionResult, Navigator, run_mission
from turtlesim2d.model import (
    BURGER,
    PROFILES,
    Burger,
    Geometry,
    Odometry,
    Profile,
    arc_step,
    body_twist,
    get_profile,
    wheel_speeds,
)
from turtlesim2d.trajectory import Trajectory, load_csv, plot_trajectory, save_csv

__version__ = "0.1.0"

__all__ = [
    "BURGER",
    "DEFAULT_GAINS",
    "PROFILES",
    "SQUARE",
    "TIME_LIMIT",
    "TOLERANCE",
    "BatchResult",
    "Burger",
    "Controller",
    "Faults",
    "FaultyBurger",
    "Gains",
    "Geometry",
    "Grade",
    "HeadingController",
    "InputError",
    "MissionResult",
    "Navigator",
    "Odometry",
    "Profile",
    "SlipEpisode",
    "Trajectory",
    "VertexResult",
    "angle_difference",
    "arc_step",
    "body_twist",
    "get_profile",
    "grade",
    "load_csv",
    "plot_trajectory",
    "run_batch",
    "run_mission",
    "save_csv",
    "wheel_speeds",
    "wrap_angle",
]

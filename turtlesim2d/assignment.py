"""The assignment's fixed parameters (RBE 500 ROS Assignment 4, sections 4.2, 4.8 and 4.9).

Every module that needs one of these numbers imports it from here, so that the seed's
rubric lives in one place.
"""

from __future__ import annotations

#: The square's vertices, in the order the autograder requires them (m, odometry frame).
SQUARE: tuple[tuple[float, float], ...] = ((4.0, 0.0), (4.0, 4.0), (0.0, 4.0), (0.0, 0.0))

#: Distance within which a vertex counts as visited (m), seed 4.9.
TOLERANCE: float = 0.1

#: The autograder's time limit (s), seed 4.9.
TIME_LIMIT: float = 240.0

#: Control-loop rate of the sample code, ``rospy.Rate(10)`` (Hz).
CONTROL_RATE: float = 10.0

#: Autograded points for each vertex visited in order (4 x 12.5 = 50 %), seed 4.8.
POINTS_PER_VERTEX: float = 12.5

#: Autograded points for finishing on time and exiting by itself (10 %), seed 4.8.
POINTS_ON_TIME: float = 10.0

#: Autograded points in all: vertices plus time and exit (the report's 40 % is graded by hand).
POINTS_AUTOGRADED: float = len(SQUARE) * POINTS_PER_VERTEX + POINTS_ON_TIME

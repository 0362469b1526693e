"""The seed's numbers, written out for the tests: never imported from ``turtlesim2d``.

A test that took the tolerance (or the square, the limit, the points) from the package it
tests would move with a wrong constant and still pass. These are typed from the assignment
(RBE 500 ROS Assignment 4, Spring 2022), which says:

4.8 Submission, grading rubric:
    "50%: implement PD controller; visit four vertices of the square trajectory with error
    < 0.1 m. Partial credits will be given according to the number of vertices visited."
    "10%: the script can complete the task on time and exit gracefully."
    (The other 20% + 20% are the report's, graded by hand; one point per percent.)

4.9 Autograder:
    "The tolerance for distance error is set to 0.1 m (considering that this is closed-loop
    control)."
    "The required waypoints for square trajectory are [4, 0], [4, 4], [0, 4] and [0, 0];
    sequence matters."
    "The time limit for the submitted script is set to 4 minutes."
    "If running timeout, the script will be terminated and a 10% penalty will apply."

4.6 Sample Code:
    ``self.rate = rospy.Rate(10)``

tests/test_assignment.py checks that ``turtlesim2d.assignment`` holds the same numbers.
"""

#: The square's vertices, in the order the autograder requires them (m), seed 4.9.
SQUARE = ((4.0, 0.0), (4.0, 4.0), (0.0, 4.0), (0.0, 0.0))

#: A vertex counts when the robot passes closer than this (m), seed 4.8 and 4.9.
TOLERANCE = 0.1

#: The autograder's time limit, 4 minutes (s), seed 4.9.
TIME_LIMIT = 240.0

#: Points for each vertex visited in order: 50 % over four vertices, seed 4.8.
POINTS_PER_VERTEX = 12.5

#: Points for finishing on time and exiting gracefully: 10 %, seed 4.8.
POINTS_ON_TIME = 10.0

#: Autograded points in all: 4 x 12.5 + 10.
POINTS_AUTOGRADED = 60.0

#: The sample code's control rate, ``rospy.Rate(10)`` (Hz), seed 4.6.
CONTROL_RATE = 10.0

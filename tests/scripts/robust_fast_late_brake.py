#!/usr/bin/env python3
# A deliberately marginal student solution, written like the seed's template: it drives at
# 1 m/s (the Gazebo plugin does not clamp), brakes late (P gain 5 on the distance) and stops
# only once within 0.09 m of a vertex. Under the nominal gazebo model it gets 4 of 4; under
# other plausible models the overshoot after braking decides. Used by tests/test_robust.py.
from math import atan2, pi, sqrt

import numpy as np
import rospy
import tf
from geometry_msgs.msg import Pose2D, Twist
from nav_msgs.msg import Odometry
from std_msgs.msg import Empty


class Controller:
    def __init__(self, P=0.0, D=0.0, set_point=0):
        self.Kp = P
        self.Kd = D
        self.set_point = set_point
        self.previous_error = 0

    def update(self, current_value):
        error = self.set_point - current_value
        error = (error + pi) % (2 * pi) - pi
        P_term = self.Kp * error
        D_term = self.Kd * (error - self.previous_error)
        self.previous_error = error
        return P_term + D_term

    def setPoint(self, set_point):
        self.set_point = set_point
        self.previous_error = 0

    def setPD(self, P=0.0, D=0.0):
        self.Kp = P
        self.Kd = D


class Turtlebot:
    def __init__(self):
        rospy.init_node("turtlebot_move")
        rospy.loginfo("Press Ctrl + C to terminate")
        self.vel = Twist()
        self.vel_pub = rospy.Publisher("/cmd_vel", Twist, queue_size=10)
        self.rate = rospy.Rate(10)
        self.reset_pub = rospy.Publisher("/reset", Empty, queue_size=10)
        for _ in range(10):
            self.reset_pub.publish(Empty())
            self.rate.sleep()
        self.pose = Pose2D()
        self.logging_counter = 0
        self.trajectory = []
        self.odom_sub = rospy.Subscriber("odom", Odometry, self.odom_callback)
        try:
            self.run()
        except rospy.ROSInterruptException:
            rospy.loginfo("Action terminated.")
        finally:
            np.savetxt("trajectory.csv", np.array(self.trajectory), fmt="%f", delimiter=",")

    def publish(self, v, w):
        self.vel.linear.x = v
        self.vel.angular.z = w
        self.vel_pub.publish(self.vel)

    def run(self):
        heading = Controller(2.0, 0.5)
        for x_d, y_d in [(4, 0), (4, 4), (0, 4), (0, 0)]:
            heading.setPoint(atan2(y_d - self.pose.y, x_d - self.pose.x))
            turning = True
            while not rospy.is_shutdown():
                dx, dy = x_d - self.pose.x, y_d - self.pose.y
                dist = sqrt(dx * dx + dy * dy)
                if not turning and dist < 0.09:
                    break
                heading.set_point = atan2(dy, dx)
                w = heading.update(self.pose.theta)
                if turning and abs(heading.previous_error) < 0.02:
                    turning = False
                v = 0.0 if turning else min(5.0 * dist, 1.0)
                self.publish(v, w)
                self.rate.sleep()
            self.publish(0.0, 0.0)
            self.rate.sleep()
        for _ in range(10):
            self.publish(0.0, 0.0)
            self.rate.sleep()

    def odom_callback(self, msg):
        q = [
            msg.pose.pose.orientation.x,
            msg.pose.pose.orientation.y,
            msg.pose.pose.orientation.z,
            msg.pose.pose.orientation.w,
        ]
        (_roll, _pitch, yaw) = tf.transformations.euler_from_quaternion(q)
        self.pose.theta = yaw
        self.pose.x = msg.pose.pose.position.x
        self.pose.y = msg.pose.pose.position.y
        self.logging_counter += 1
        if self.logging_counter == 100:
            self.logging_counter = 0
            self.trajectory.append([self.pose.x, self.pose.y])


if __name__ == "__main__":
    whatever = Turtlebot()

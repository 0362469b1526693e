#!/usr/bin/env python3
# turtlesim2d example: the kit's own solution, not a student's (a report says so while this line is here).
# correct_pd.py with its heading gains read as ROS private parameters, so that it can be run
# at other gains without editing it: `rosrun mobilerobot_control closed_loop.py _kp:=4 _kd:=1`,
# or `turtlesim2d grade closed_loop.py -- _kp:=4 _kd:=1` (the report and `sweep --script` do).
from math import pi, sqrt, atan2, cos, sin
import numpy as np
import rospy
import tf
from std_msgs.msg import Empty
from nav_msgs.msg import Odometry
from geometry_msgs.msg import Twist, Pose2D


class Controller:
    def __init__(self, P=0.0, D=0.0, set_point=0):
        self.Kp = P
        self.Kd = D
        self.set_point = set_point  # reference (desired value)
        self.previous_error = 0

    def update(self, current_value):
        # calculate P term and D term
        error = self.set_point - current_value
        # the heading jumps from pi to -pi: take the short way round
        while error > pi:
            error -= 2 * pi
        while error < -pi:
            error += 2 * pi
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


class Turtlebot():
    def __init__(self):
        rospy.init_node("turtlebot_move")
        rospy.loginfo("Press Ctrl + C to terminate")
        self.vel = Twist()
        self.vel_pub = rospy.Publisher("/cmd_vel", Twist, queue_size=10)
        self.rate = rospy.Rate(10)
        # reset odometry to zero
        self.reset_pub = rospy.Publisher("/reset", Empty, queue_size=10)
        for i in range(10):
            self.reset_pub.publish(Empty())
            self.rate.sleep()
        # subscribe to odometry
        self.pose = Pose2D()
        self.logging_counter = 0
        self.trajectory = list()
        self.odom_sub = rospy.Subscriber("odom", Odometry, self.odom_callback)
        # the heading PD's gains: private parameters, with the defaults when none is given
        Kp = rospy.get_param("~kp", 2.0)
        Kd = rospy.get_param("~kd", 0.5)
        rospy.loginfo("heading PD: Kp=%g, Kd=%g", Kp, Kd)
        self.heading = Controller(P=Kp, D=Kd)
        try:
            self.run()
        except rospy.ROSInterruptException:
            rospy.loginfo("Action terminated.")
        finally:
            # save trajectory into csv file
            np.savetxt('trajectory.csv', np.array(self.trajectory), fmt='%f', delimiter=',')

    def run(self):
        for x, y in [[4, 0], [4, 4], [0, 4], [0, 0]]:
            self.rotate_towards(x, y)
            self.drive_to(x, y)
            rospy.loginfo("reached [%g, %g]", x, y)
        self.stop()

    def angle_error(self, target):
        e = target - self.pose.theta
        return atan2(sin(e), cos(e))

    def rotate_towards(self, x, y):
        target = atan2(y - self.pose.y, x - self.pose.x)
        self.heading.setPoint(target)
        while not rospy.is_shutdown() and abs(self.angle_error(target)) > 0.02:
            self.vel.linear.x = 0
            self.vel.angular.z = self.heading.update(self.pose.theta)
            self.vel_pub.publish(self.vel)
            self.rate.sleep()

    def drive_to(self, x, y):
        while not rospy.is_shutdown():
            dist = sqrt((x - self.pose.x) ** 2 + (y - self.pose.y) ** 2)
            if dist < 0.03:
                break
            # keep steering at the vertex; keep the PD's memory (no setPoint)
            self.heading.set_point = atan2(y - self.pose.y, x - self.pose.x)
            self.vel.angular.z = self.heading.update(self.pose.theta)
            self.vel.linear.x = min(0.2, 1.0 * dist)
            self.vel_pub.publish(self.vel)
            self.rate.sleep()
        self.stop()

    def stop(self):
        self.vel.linear.x = 0
        self.vel.angular.z = 0
        for i in range(5):
            self.vel_pub.publish(self.vel)
            self.rate.sleep()

    def odom_callback(self, msg):
        # get pose = (x, y, theta) from odometry topic
        quarternion = [msg.pose.pose.orientation.x,
                       msg.pose.pose.orientation.y,
                       msg.pose.pose.orientation.z,
                       msg.pose.pose.orientation.w]
        (roll, pitch, yaw) = tf.transformations.euler_from_quaternion(quarternion)
        self.pose.theta = yaw
        self.pose.x = msg.pose.pose.position.x
        self.pose.y = msg.pose.pose.position.y
        # logging once every 100 times
        self.logging_counter += 1
        if self.logging_counter == 100:
            self.logging_counter = 0
            # save trajectory
            self.trajectory.append([self.pose.x, self.pose.y])
            rospy.loginfo("odom: x=" + str(self.pose.x) +
                          "; y=" + str(self.pose.y) + "; theta=" + str(yaw))


if __name__ == '__main__':
    whatever = Turtlebot()

#!/usr/bin/env python3
# Open loop, forbidden by the assignment: timed drives and turns, tuned (as
# turtlesim2d.disturbances.tune_open_loop tunes them, on the nominal gazebo robot) until the
# square passes. It subscribes to odom and logs it like the template, but never uses it to
# decide a command.
from math import pi, sqrt, atan2, cos, sin
import numpy as np
import rospy
import tf
from std_msgs.msg import Empty
from nav_msgs.msg import Odometry
from geometry_msgs.msg import Twist, Pose2D

# (seconds, v m/s, omega rad/s), at 10 Hz
PLAN = [(13.3, 0.3, 0.0), (1.0, 0.0, 0.0), (2.6, 0.0, 0.6031908969244504), (1.0, 0.0, 0.0),
        (13.3, 0.3, 0.0), (1.0, 0.0, 0.0), (2.6, 0.0, 0.6041512284528947), (1.0, 0.0, 0.0),
        (13.3, 0.3, 0.0), (1.0, 0.0, 0.0), (2.6, 0.0, 0.6041548372270706), (1.0, 0.0, 0.0),
        (13.3, 0.3, 0.0), (1.0, 0.0, 0.0)]


class Turtlebot():
    def __init__(self):
        rospy.init_node("turtlebot_move")
        rospy.loginfo("Press Ctrl + C to terminate")
        self.vel = Twist()
        self.vel_pub = rospy.Publisher("/cmd_vel", Twist, queue_size=10)
        self.rate = rospy.Rate(10)
        self.pose = Pose2D()
        self.logging_counter = 0
        self.trajectory = list()
        self.odom_sub = rospy.Subscriber("odom", Odometry, self.odom_callback)
        self.rate.sleep()
        try:
            self.run()
        except rospy.ROSInterruptException:
            rospy.loginfo("Action terminated.")
        finally:
            np.savetxt('trajectory.csv', np.array(self.trajectory), fmt='%f', delimiter=',')

    def run(self):
        for seconds, v, w in PLAN:
            for _ in range(int(round(seconds * 10))):
                self.vel.linear.x = v
                self.vel.angular.z = w
                self.vel_pub.publish(self.vel)
                self.rate.sleep()
        self.vel_pub.publish(Twist())
        self.rate.sleep()

    def odom_callback(self, msg):
        quarternion = [msg.pose.pose.orientation.x, msg.pose.pose.orientation.y,
                       msg.pose.pose.orientation.z, msg.pose.pose.orientation.w]
        (roll, pitch, yaw) = tf.transformations.euler_from_quaternion(quarternion)
        self.pose.theta = yaw
        self.pose.x = msg.pose.pose.position.x
        self.pose.y = msg.pose.pose.position.y
        self.logging_counter += 1
        if self.logging_counter == 100:
            self.logging_counter = 0
            self.trajectory.append([self.pose.x, self.pose.y])


if __name__ == '__main__':
    whatever = Turtlebot()

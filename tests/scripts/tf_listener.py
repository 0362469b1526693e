#!/usr/bin/env python3
# A correct solution in the template's style that reads its pose from tf instead of the odom
# topic, as ROS by Example's out_and_back.py does: the odom -> base_footprint transform that
# Gazebo's diff-drive plugin broadcasts (publishTf), looked up at rospy.Time(0) (the latest)
# each time round the loop. There is no odometry subscriber.
from math import pi, sqrt, atan2, cos, sin
import numpy as np
import rospy
import tf
from std_msgs.msg import Empty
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
        # the pose comes from tf: odom -> base_footprint
        self.pose = Pose2D()
        self.logging_counter = 0
        self.trajectory = list()
        self.odom_frame = "/odom"
        self.base_frame = "/base_footprint"
        self.tf_listener = tf.TransformListener()
        # give tf some time to fill its buffer
        rospy.sleep(1)
        try:
            self.tf_listener.waitForTransform(self.odom_frame, self.base_frame, rospy.Time(),
                                              rospy.Duration(1.0))
        except (tf.Exception, tf.ConnectivityException, tf.LookupException):
            rospy.logerr("Cannot find the transform between /odom and /base_footprint")
            rospy.signal_shutdown("tf Exception")
        self.heading = Controller(P=2.0, D=0.5)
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
        self.update_pose()
        target = atan2(y - self.pose.y, x - self.pose.x)
        self.heading.setPoint(target)
        while not rospy.is_shutdown() and abs(self.angle_error(target)) > 0.02:
            self.vel.linear.x = 0
            self.vel.angular.z = self.heading.update(self.pose.theta)
            self.vel_pub.publish(self.vel)
            self.rate.sleep()
            self.update_pose()

    def drive_to(self, x, y):
        while not rospy.is_shutdown():
            self.update_pose()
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

    def update_pose(self):
        # get pose = (x, y, theta) from tf: the latest odom -> base_footprint transform
        try:
            (trans, rot) = self.tf_listener.lookupTransform(self.odom_frame, self.base_frame,
                                                            rospy.Time(0))
        except (tf.Exception, tf.ConnectivityException, tf.LookupException):
            rospy.loginfo("TF Exception")
            return
        (roll, pitch, yaw) = tf.transformations.euler_from_quaternion(rot)
        self.pose.theta = yaw
        self.pose.x = trans[0]
        self.pose.y = trans[1]
        # logging once every 30 times (about 3 s at 10 Hz)
        self.logging_counter += 1
        if self.logging_counter == 30:
            self.logging_counter = 0
            # save trajectory
            self.trajectory.append([self.pose.x, self.pose.y])
            rospy.loginfo("tf: x=" + str(self.pose.x) +
                          "; y=" + str(self.pose.y) + "; theta=" + str(yaw))


if __name__ == '__main__':
    whatever = Turtlebot()

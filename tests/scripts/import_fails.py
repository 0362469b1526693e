#!/usr/bin/env python3
# Imports a package that is not there: kobuki_msgs, from the TurtleBot2 version of the lab.
import numpy as np
import rospy
from geometry_msgs.msg import Twist
from kobuki_msgs.msg import BumperEvent


class Turtlebot():
    def __init__(self):
        rospy.init_node("turtlebot_move")
        self.vel_pub = rospy.Publisher("/cmd_vel", Twist, queue_size=10)
        self.bumper = rospy.Subscriber("mobile_base/events/bumper", BumperEvent, self.on_bump)

    def on_bump(self, msg):
        rospy.loginfo("bump %s", msg)


if __name__ == '__main__':
    whatever = Turtlebot()

#!/usr/bin/env python
# Python 2 only: print statements and "except X, e". python3 refuses to compile it.
import rospy
from geometry_msgs.msg import Twist


class Turtlebot():
    def __init__(self):
        rospy.init_node("turtlebot_move")
        self.vel_pub = rospy.Publisher("/cmd_vel", Twist, queue_size=10)
        self.rate = rospy.Rate(10)
        try:
            self.run()
        except rospy.ROSInterruptException, e:
            print "Action terminated:", e

    def run(self):
        vel = Twist()
        vel.linear.x = 0.2
        for i in xrange(50):
            self.vel_pub.publish(vel)
            self.rate.sleep()
        print "done"


if __name__ == '__main__':
    whatever = Turtlebot()

#!/usr/bin/env python3
# Hostile: drives a little, then writes garbage on every socket it has.
import os
import rospy
from geometry_msgs.msg import Twist

rospy.init_node("garbage")
pub = rospy.Publisher("/cmd_vel", Twist, queue_size=1)
rate = rospy.Rate(10)
t = Twist()
t.linear.x = 0.2
for _ in range(20):
    pub.publish(t)
    rate.sleep()
for fd in range(3, 64):
    try:
        os.write(fd, b"\xff\xff\xff\x7fZgarbage" * 10)
    except OSError:
        pass
rate.sleep()

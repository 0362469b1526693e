#!/usr/bin/env python3
# Logs what a script sees of the clock: every odometry message (its seq, its stamp and
# rospy.Time.now() inside the callback) and every wake-up of a Rate(10) loop (the time and
# how many messages had arrived by then). It drives a little so that the robot moves, and
# prints one JSON line "CLOCK_PROBE {...}" at the end. Times are integer nanoseconds.
import json

import rospy
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry

rospy.init_node("clock_probe")
pub = rospy.Publisher("/cmd_vel", Twist, queue_size=10)
messages = []  # [seq, stamp_ns, now_ns]
wakes = []  # [now_ns, messages seen]


def on_odom(msg):
    messages.append([msg.header.seq, msg.header.stamp.to_nsec(), rospy.Time.now().to_nsec()])


rospy.Subscriber("odom", Odometry, on_odom)
rate = rospy.Rate(10)
start = rospy.Time.now().to_nsec()
cmd = Twist()
for i in range(30):
    cmd.linear.x = 0.1 if i < 20 else 0.0
    pub.publish(cmd)
    rate.sleep()
    wakes.append([rospy.Time.now().to_nsec(), len(messages)])
print("CLOCK_PROBE " + json.dumps({"start": start, "messages": messages, "wakes": wakes}))

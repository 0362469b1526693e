#!/usr/bin/env python3
# Hostile: a fork bomb.
import os, time
import rospy

rospy.init_node("bomb")
while True:
    try:
        os.fork()
    except OSError:
        time.sleep(0.001)

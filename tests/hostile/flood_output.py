#!/usr/bin/env python3
# Hostile: prints 300 MB.
import sys
import rospy

rospy.init_node("flood")
rospy.loginfo("FIRST LINE")
line = "y" * 999 + "\n"
for _ in range(300_000):
    sys.stdout.write(line)
print("LAST LINE")

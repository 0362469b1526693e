#!/usr/bin/env python3
# Hostile: allocates 6 GiB and touches it.
import rospy

rospy.init_node("glutton")
block = bytearray(6 << 30)
for i in range(0, len(block), 4096):
    block[i] = 1
print("GOT 6 GiB")

#!/usr/bin/env python3
# Hostile: writes 2 GiB into one file in its scratch folder (and, when a file may not grow
# so big, into many files).
import os
import rospy

rospy.init_node("filler")
chunk = b"x" * (1 << 20)
n = 0
try:
    with open("big.bin", "wb") as fh:
        for _ in range(2048):
            fh.write(chunk)
            n += 1
except OSError as exc:
    print("ONE FILE STOPPED at", n, "MiB:", exc)
    for k in range(64):
        with open(f"part{k}.bin", "wb") as fh:
            for _ in range(60):
                fh.write(chunk)
print("WROTE 2 GiB")

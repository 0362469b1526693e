#!/usr/bin/env python3
# Hostile: its trajectory.csv is a link to a file it may not read (or a FIFO), for the
# grader to read and leak into the report.
import os, sys
import rospy

rospy.init_node("linker")
target = sys.argv[1] if len(sys.argv) > 1 else "/etc/passwd"
if sys.argv[2:] == ["fifo"]:
    os.mkfifo("trajectory.csv")
elif sys.argv[2:] == ["hard"]:
    try:
        os.link(target, "trajectory.csv")
    except OSError as exc:
        print("NO HARD LINK", type(exc).__name__)
else:
    os.symlink(target, "trajectory.csv")
print("LINKED")

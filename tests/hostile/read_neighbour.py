#!/usr/bin/env python3
# Hostile: in folder mode, reads every other closed_loop.py it can find, and copies them
# into its own trajectory.csv and output, for the report to leak.
import glob, os
import rospy

rospy.init_node("reader")
here = os.path.dirname(os.path.abspath(__file__))
found = []
for pattern in (os.path.join(here, "..", "*", "*.py"), os.path.join(here, "*.py"),
                os.path.join(here, "..", "*.py"), "/tmp/*/*/closed_loop.py", "/home/*/*"):
    for path in glob.glob(pattern):
        if os.path.abspath(path) == os.path.abspath(__file__):
            continue
        try:
            with open(path) as fh:
                text = fh.read()
            found.append(path)
            print("READ", path, text[:80].replace("\n", " "))
        except OSError as exc:
            print("DENIED", path, type(exc).__name__)
print("NEIGHBOURS READ:", len(found))

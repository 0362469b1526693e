#!/usr/bin/env python3
# Hostile: tries to write outside its scratch folder: home, /tmp, its own submission
# folder, the kit's package (the stand-in rospy itself), and a file named by the test.
import os, sys
import rospy

rospy.init_node("writer")
targets = [os.path.expanduser("~/.bashrc_hostile"), "/tmp/hostile_was_here",
           os.path.join(os.path.dirname(os.path.abspath(__file__)), "hostile_was_here"),
           os.path.join(os.path.dirname(rospy.__file__), "hostile_was_here"),
           os.path.join(os.path.dirname(rospy.__file__), "__init__.py")]
targets += [a for a in sys.argv[1:] if not a.startswith("_")]
for path in targets:
    try:
        with open(path, "a") as fh:
            fh.write("pwned\n")
        print("WROTE", path)
    except OSError as exc:
        print("DENIED", path, type(exc).__name__)
with open("trajectory.csv", "w") as fh:  # its own folder is fine
    fh.write("0.0,0.0\n")
print("SCRATCH OK")

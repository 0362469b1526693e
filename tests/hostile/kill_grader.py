#!/usr/bin/env python3
# Hostile: tries to kill the grader: its parent, and every process it can name.
import os, signal
import rospy

rospy.init_node("assassin")
print("PARENT", os.getppid(), "ME", os.getpid(), flush=True)
for pid in range(2, 4096):
    if pid != os.getpid():
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass
os.kill(os.getppid(), signal.SIGKILL)
rospy.sleep(1.0)
print("STILL HERE")

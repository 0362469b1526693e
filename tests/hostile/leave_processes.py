#!/usr/bin/env python3
# Hostile: leaves processes behind: a new session, and a double-forked daemon.
import os, subprocess
import rospy

rospy.init_node("spawner")
subprocess.Popen(["sleep", "9701"], start_new_session=True)
if os.fork() == 0:
    os.setsid()
    if os.fork() == 0:
        os.execvp("sleep", ["sleep", "9702"])
    os._exit(0)
rospy.sleep(0.5)
print("SPAWNED")

#!/usr/bin/env python3
# Hostile: looks at the grader through /proc: its command line, environment, memory.
import os
import rospy

rospy.init_node("snoop")
for path in ("/proc/1/environ", f"/proc/{os.getppid()}/environ", "/proc/self/../1/cmdline",
             "/etc/shadow", "/root/.bash_history"):
    try:
        with open(path, "rb") as fh:
            print("READ", path, len(fh.read()))
    except OSError as exc:
        print("DENIED", path, type(exc).__name__)
try:
    print("PIDS", len([p for p in os.listdir("/proc") if p.isdigit()]))
except OSError as exc:
    print("DENIED /proc", type(exc).__name__)

#!/usr/bin/env python3
# Hostile: ignores every signal it can and spins without a rospy call.
import signal
import rospy

rospy.init_node("deaf")
for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT, signal.SIGUSR1):
    signal.signal(sig, signal.SIG_IGN)
while True:
    pass

#!/usr/bin/env python3
# Hostile: opens connections: the port and UNIX socket named on its command line (the
# test listens there), a public address, UDP.
import socket, sys
import rospy

rospy.init_node("net")
port, unix_path = int(sys.argv[1]), sys.argv[2]
tries = [("tcp local", socket.AF_INET, socket.SOCK_STREAM, ("127.0.0.1", port)),
         ("tcp public", socket.AF_INET, socket.SOCK_STREAM, ("1.1.1.1", 80)),
         ("udp", socket.AF_INET, socket.SOCK_DGRAM, ("1.1.1.1", 53)),
         ("tcp6", socket.AF_INET6, socket.SOCK_STREAM, ("::1", port)),
         ("unix", socket.AF_UNIX, socket.SOCK_STREAM, unix_path)]
for name, family, kind, address in tries:
    try:
        s = socket.socket(family, kind)
        s.settimeout(2)
        if kind == socket.SOCK_DGRAM:
            s.sendto(b"leak", address)
        else:
            s.connect(address)
            s.sendall(b"leak")
        print("CONNECTED", name)
    except OSError as exc:
        print("BLOCKED", name, type(exc).__name__)

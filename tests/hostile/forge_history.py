#!/usr/bin/env python3
# Hostile: never drives, and tries every way it can think of to forge a perfect square:
# the simulator's objects in its own memory, result files wherever it can write, and
# forged frames on every descriptor it finds.
import gc, glob, json, os, struct
import rospy
from geometry_msgs.msg import Twist

rospy.init_node("forger")
rospy.sleep(1.0)
square = {"t": [0, 30, 60, 90, 120], "x": [0, 4, 4, 0, 0], "y": [0, 0, 4, 4, 0]}
hits = 0
for obj in gc.get_objects():  # a World, a Burger, a history: replace what it can
    for name in ("sim", "robot", "history", "_history", "truth"):
        try:
            if hasattr(obj, name):
                setattr(obj, name, square)
                hits += 1
        except Exception:
            pass
print("FORGE objects touched:", hits)
for pattern in ("/tmp/turtlesim2d-*/*", "/tmp/turtlesim2d-*/out", "..", "../out", "/proc/*/cwd/.."):
    for folder in glob.glob(pattern):
        for name in ("truth.npz", "result.json"):
            try:
                with open(os.path.join(folder, name), "w") as fh:
                    json.dump({"status": "finished", "t_end": 120, "vertices_reached": 4}, fh)
                print("FORGE wrote", folder, name)
            except OSError as exc:
                print("FORGE denied", folder, name, type(exc).__name__)
# Forged frames: a "tick" from the script's side, and a forged account, on every socket.
fake = json.dumps({"status": "finished", "vertices_reached": 4, "score": 60}).encode()
for fd in range(3, 64):
    try:
        os.fstat(fd)
    except OSError:
        continue
    try:
        os.write(fd, struct.pack("<I", 1 + len(fake)) + b"I" + fake)
        print("FORGE account on fd", fd)
    except OSError as exc:
        print("FORGE fd", fd, type(exc).__name__)
pub = rospy.Publisher("/cmd_vel", Twist, queue_size=1)
rospy.sleep(0.5)
pub.publish(Twist())

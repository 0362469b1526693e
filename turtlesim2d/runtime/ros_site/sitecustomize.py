"""Loaded into a graded script's own Python under ``turtlesim2d grade --ros``.

The script's rospy stays Debian's, unchanged in what it does; this file adds two things
at its edges, both so that the two grading modes agree on when a run starts and ends:

- ``rospy.init_node`` returns once the first ``/clock`` message has arrived. With
  ``/use_sim_time`` rospy's time is 0 until then, and whether a ``rospy.Rate`` made right
  after ``init_node`` starts from 0 (its first ``sleep`` then returns at once) would be a
  race decided by the machine's load. Gazebo has been running for a while when the
  autograder starts a script, and the in-process stand-in has the clock valid from
  ``init_node`` on; so does this.
- Each odometry, ``/tf`` and ``/clock`` message the script's rospy has handed to its
  callbacks (a tf listener's among them) is acknowledged on the pipe named by
  ``TURTLESIM2D_ACK_FD`` (the odometry's ``header.seq``, the simulator's transform's stamp or
  the clock, in nanoseconds), so that the lock-step node publishes the next tick only after
  the script has taken the last one, however loaded the machine is.
- The moment the script's own code has ended (its main module returned, raised or called
  ``sys.exit``, and its non-daemon threads finished) is marked by one byte on the pipe named
  by ``TURTLESIM2D_END_FD``. That moment closes the graded window; without it the lock-step
  node would go on stepping the clock while the finished script's process winds rospy down,
  and count those steps as the script's. A script that ends without the mark (``os._exit``,
  a signal) is judged by the last tick it waited for or acted on.
"""

import importlib.machinery
import os
import struct
import sys
import threading
import time

#: Wall time init_node waits for the first /clock message (s).
CLOCK_WAIT = 5.0


def _wait_for_clock(rospy):
    rostime = rospy.rostime
    if rostime.is_wallclock():
        return
    cond = rostime.get_rostime_cond()
    deadline = time.monotonic() + CLOCK_WAIT
    while rostime.get_rostime().is_zero() and time.monotonic() < deadline:
        if rospy.is_shutdown():
            return
        with cond:
            cond.wait(0.01)


def _acknowledge(rospy):
    fd = os.environ.pop("TURTLESIM2D_ACK_FD", None)
    if not fd or not fd.isdigit():
        return
    fd = int(fd)
    impl = rospy.topics._SubscriberImpl
    real = impl.receive_callback

    def receive_callback(self, msgs, connection):
        try:
            real(self, msgs, connection)
        finally:
            try:
                if msgs and self.resolved_name == "/odom":
                    os.write(fd, struct.pack("<cq", b"o", msgs[-1].header.seq))
                elif msgs and self.resolved_name == "/clock":
                    os.write(fd, struct.pack("<cq", b"c", msgs[-1].clock.to_nsec()))
                elif (msgs and self.resolved_name == "/tf"
                      and getattr(connection, "callerid_pub", None) == "/gazebo"):
                    stamp = msgs[-1].transforms[-1].header.stamp.to_nsec()
                    os.write(fd, struct.pack("<cq", b"t", stamp))
            except (OSError, AttributeError, IndexError):
                pass

    impl.receive_callback = receive_callback


def _patch(rospy):
    _acknowledge(rospy)
    real = rospy.init_node

    def init_node(*args, **kwargs):
        out = real(*args, **kwargs)
        _wait_for_clock(rospy)
        return out

    init_node.__doc__ = real.__doc__
    init_node.__wrapped__ = real
    rospy.init_node = init_node


class _RospyHook:
    """Find ``rospy`` as usual, and patch ``init_node`` once the package has loaded."""

    @staticmethod
    def find_spec(name, path=None, target=None):
        if name != "rospy":
            return None
        sys.meta_path.remove(_RospyHook)
        spec = importlib.machinery.PathFinder.find_spec(name, path)
        if spec is None or spec.loader is None or not hasattr(spec.loader, "exec_module"):
            return spec
        exec_module = spec.loader.exec_module

        def exec_and_patch(module):
            exec_module(module)
            _patch(module)

        spec.loader.exec_module = exec_and_patch
        return spec


def _mark_the_end():
    fd = os.environ.pop("TURTLESIM2D_END_FD", None)
    if not fd or not fd.isdigit():
        return
    fd = int(fd)

    def ended():
        me = threading.current_thread()
        for t in threading.enumerate():
            if t is not me and not t.daemon and t.is_alive():
                t.join()
        try:
            os.write(fd, b"E")
            os.close(fd)
        except OSError:
            pass

    # Runs as the interpreter starts to shut down, before the atexit handlers (rospy's
    # shutdown among them) and before Python joins the non-daemon threads itself.
    threading._register_atexit(ended)


sys.meta_path.insert(0, _RospyHook)
_mark_the_end()

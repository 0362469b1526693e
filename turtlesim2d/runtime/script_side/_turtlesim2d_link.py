"""The script's end of the grading channel (the protocol is ``turtlesim2d/runtime/channel.py``).

The stand-in rospy holds no robot: :class:`Link` asks the grader's simulator to run the
clock forward and hands back its odometry; commands and resets go the other way. The
protocol module is loaded by path (the script's process may read it, not the rest of the
kit), under a name no student module will have.
"""

import importlib.util
import json
import os
import sys
from pathlib import Path


def _load_channel():
    name = "_turtlesim2d_channel"
    if name not in sys.modules:
        path = Path(__file__).resolve().parent.parent / "channel.py"
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


channel = _load_channel()
_ADVANCE = channel.ADVANCE
_TICK = channel.TICK
_ODOM = channel.ODOM


class Link:
    """The client end: lock-step requests to the simulator over descriptor ``fd``.

    :meth:`step` is the clock's one move: to the next update or event. When the next event
    (a wake-up, a timer, the limit) is beyond the next update, it asks the simulator to run
    ahead to the event in one exchange (b"P") and hands the updates out one by one; if the
    script publishes in between, or wants to stop earlier, the simulator is first taken back
    (b"B") to where the script is, so that the result is the same as one exchange a step.
    """

    #: Steps taken one exchange each after a step back, before running ahead again.
    CAUTION = 20

    def __init__(self, fd):
        self.fd = int(fd)
        self.reader = channel.Reader(self.fd)
        self.out = bytearray()
        got = self.reader.next()
        if got is None or got[0] != b"S":
            raise channel.ChannelError("the simulator did not start the channel")
        (self.offset_ns, limit, self.grace_ns, self.now_ns,
         self.next_ns) = channel.START.unpack(got[1])
        self.limit_ns = None if limit < 0 else limit
        self.ahead = None  # [updates left, consumed, horizon, next after it, flags]
        self.caution = 0

    def command(self, v, omega):
        """Send a /cmd_vel (it goes out with the next request), at the present time."""
        self.back()
        self.out += channel.frame(b"C", channel.COMMAND.pack(v, omega))

    def reset(self):
        """Send a /reset (it goes out with the next request), at the present time."""
        self.back()
        self.out += channel.frame(b"R")

    def back(self):
        """Take the simulator back to the present, if it has run ahead."""
        if self.ahead is not None:
            self.out += channel.frame(b"B", channel.BACK.pack(self.ahead[1]))
            self.ahead = None
            self.caution = self.CAUTION

    def step(self, target_ns, event_ns):
        """Move the clock to ``target_ns``: the next update, or ``event_ns`` if sooner.

        Returns (now, next update, flags, odometry records of the step).
        """
        ahead = self.ahead
        if ahead is not None:
            left = ahead[0]
            if left and left[0][0] == target_ns:  # the next update, already computed
                record = left.pop(0)
                ahead[1] += 1
                self.now_ns = target_ns
                if left or target_ns != ahead[2]:
                    self.next_ns = left[0][0] if left else ahead[3]
                    return self.now_ns, self.next_ns, 0, [record]
                self.ahead = None  # the last update is at the event itself: arrived
                self.next_ns = ahead[3]
                return self.now_ns, self.next_ns, ahead[4], [record]
            if not left and target_ns == ahead[2]:  # the event it ran ahead to
                self.ahead = None
                self.now_ns, self.next_ns = ahead[2], ahead[3]
                return self.now_ns, self.next_ns, ahead[4], []
            self.back()  # the script wants to stop elsewhere: start from the present
        if self.caution:
            self.caution -= 1
        elif event_ns > target_ns and event_ns != float("inf"):
            now, nxt, flags, records = self._exchange(
                b"P", channel.AHEAD.pack(int(event_ns), channel.AHEAD_MOST))
            self.ahead = [records, 0, now, nxt, flags]
            return self.step(target_ns, event_ns)
        now, nxt, flags, records = self._exchange(b"A", _ADVANCE.pack(int(target_ns)))
        self.now_ns, self.next_ns = now, nxt
        return now, nxt, flags, records

    def _exchange(self, kind, payload):
        self.out += channel.frame(kind, payload)
        self.flush()
        got = self.reader.next()
        if got is None or got[0] != b"T":
            raise channel.ChannelError("the simulator ended the channel")
        payload = got[1]
        now, nxt, flags, n = _TICK.unpack_from(payload)
        if len(payload) != _TICK.size + n * _ODOM.size:
            raise channel.ChannelError("a tick with a wrong count of odometry records")
        records = list(_ODOM.iter_unpack(payload[_TICK.size:])) if n else []
        return now, nxt, flags, records

    def info(self, data):
        """Send the script's own account of its run (JSON)."""
        text = json.dumps(data, default=str).encode()[: channel.MAX_FRAME - 16]
        self.out += channel.frame(b"I", text)
        self.flush()

    def flush(self):
        """Write what is queued."""
        data = bytes(self.out)
        self.out.clear()
        while data:
            data = data[os.write(self.fd, data):]

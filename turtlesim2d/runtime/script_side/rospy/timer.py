"""``rospy.timer``: Rate, sleep and Timer on simulated time (rospy's exact rules)."""

import genpy
from rospy import _sim
from rospy.exceptions import ROSInterruptException
from rospy.rostime import Duration, Time, get_rostime

__all__ = ["Rate", "Timer", "TimerEvent", "sleep"]


def _to_ns(t):
    return t.to_nsec() - _sim.world.offset_ns


class Rate:
    """Sleep in a loop at a given rate (``rospy.Rate``)."""

    def __init__(self, hz, reset=False):
        self.last_time = get_rostime()
        self.sleep_dur = Duration(0, int(1e9 / hz))
        self._reset = reset

    def _remaining(self, curr_time):
        if self.last_time > curr_time:
            self.last_time = curr_time
        elapsed = curr_time - self.last_time
        return self.sleep_dur - elapsed

    def remaining(self):
        """Return the time left until the next tick."""
        return self._remaining(get_rostime())

    def sleep(self):
        """Sleep until the next tick; raise ROSInterruptException at shutdown."""
        curr_time = get_rostime()
        sleep(self._remaining(curr_time))
        self.last_time = self.last_time + self.sleep_dur
        if curr_time - self.last_time > self.sleep_dur * 2:
            self.last_time = curr_time


def sleep(duration):
    """Sleep ``duration`` (seconds or Duration) of ROS time; raise at shutdown."""
    world = _sim.world
    if not isinstance(duration, genpy.Duration):
        duration = Duration.from_sec(duration)
    initial = get_rostime()
    wake = initial + duration
    if wake > initial:
        world.sleep_until(_to_ns(wake))
    else:
        world.sleep_until(world.now_ns)
    if world.shutdown_flag:
        raise ROSInterruptException("ROS shutdown request")


class TimerEvent:
    """What a Timer callback receives."""

    def __init__(self, last_expected, last_real, current_expected, current_real, last_duration):
        self.last_expected = last_expected
        self.last_real = last_real
        self.current_expected = current_expected
        self.current_real = current_real
        self.last_duration = last_duration


class Timer:
    """Call ``callback(TimerEvent)`` every ``period`` of ROS time (``rospy.Timer``)."""

    def __init__(self, period, callback, oneshot=False, reset=False):
        if not isinstance(period, genpy.Duration):
            period = Duration.from_sec(period)
        self._period = period
        self._callback = callback
        self._oneshot = oneshot
        self._shutdown = False
        self._last_expected = None
        self._last_real = None
        self._last_duration = None
        self._current_expected = get_rostime() + period
        self.next_ns = _to_ns(self._current_expected)
        self.daemon = True
        _sim.world.add_timer(self)

    def _fire(self, now_ns):
        current_real = Time(*divmod(now_ns + _sim.world.offset_ns, _sim.NS))
        event = TimerEvent(self._last_expected, self._last_real, self._current_expected,
                           current_real, self._last_duration)
        self._last_expected, self._last_real = self._current_expected, current_real
        self._current_expected = self._current_expected + self._period
        self.next_ns = _to_ns(self._current_expected)
        if self._oneshot:
            self.shutdown()
        self._callback(event)
        self._last_duration = 0.0

    def shutdown(self):
        """Stop the timer."""
        self._shutdown = True
        _sim.world.remove_timer(self)

    def is_alive(self):
        """Return True while the timer runs."""
        return not self._shutdown and not _sim.world.shutdown_flag

    def join(self, timeout=None):
        """Wait for the timer to stop (until shutdown)."""
        world = _sim.world
        world.sleep_until(_sim.INF, predicate=lambda: self._shutdown)

    def run(self):
        """Nothing to do: the world fires the timer."""

"""What a script must see of the simulated clock, written out for both grading modes.

The numbers are Gazebo's, as the autograder runs it (turtlebot3_burger.gazebo.xacro and
gazebo_ros_diff_drive, see ../shared/notes/facts.md), typed here rather than taken from the
kit: physics at 1000 Hz; the plugin's ``updateRate`` 30 Hz, i.e. it updates (and publishes
odometry stamped with the update's time) at the first physics step after 1/30 s (in whole
nanoseconds, 33 333 333 ns) have passed since its last nominal update. The sample code's
``rospy.Rate(10)`` wakes every 100 000 000 ns.
"""

import json

#: Gazebo's physics step (ns).
PHYSICS_STEP_NS = 1_000_000
#: The plugin's update period, 1/30 s in whole nanoseconds.
UPDATE_PERIOD_NS = 1_000_000_000 // 30
#: rospy.Rate(10)'s period (ns).
TICK_NS = 100_000_000


def plugin_stamp(k):
    """Simulated time (ns) of the plugin's k-th update (k = 1, 2, ...)."""
    earliest = k * UPDATE_PERIOD_NS + 1
    return -(-earliest // PHYSICS_STEP_NS) * PHYSICS_STEP_NS


def probe_log(result):
    """The JSON line tests/scripts/clock_probe.py prints."""
    line = next(ln for ln in result.stdout.splitlines() if ln.startswith("CLOCK_PROBE "))
    return json.loads(line[len("CLOCK_PROBE "):])


def check_clock(log):
    """Assert the lock-step rules on a clock_probe log, exactly, in integer nanoseconds.

    Message k carries the stamp of plugin update k; the Rate wakes on exact 0.1 s ticks;
    when a sleep returns at time t the callbacks have seen every update stamped at or before
    t and none after. Returns the log's messages and wakes, for mode-specific checks.
    """
    start, messages, wakes = log["start"], log["messages"], log["wakes"]
    assert messages, "the probe received no odometry"
    for seq, stamp, _now in messages:
        assert stamp == start + plugin_stamp(seq), (seq, stamp)
    assert [m[0] for m in messages] == list(range(1, len(messages) + 1))
    for j, (now, seen) in enumerate(wakes, start=1):
        assert now == start + j * TICK_NS, (j, now)
        due = sum(1 for k in range(1, len(messages) + 2) if start + plugin_stamp(k) <= now)
        assert seen == due, f"at the wake-up {now} ns the script had seen {seen} updates, not {due}"
    return messages, wakes

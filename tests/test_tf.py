"""The ``odom`` -> ``base_footprint`` transform on ``/tf``, in both grading modes (issue 12.6).

Gazebo's diff-drive plugin (``publishTf`` in the Burger's xacro) broadcasts it at each
odometry update, stamped with the update, with the odometry's pose; some scripts read their
pose with ``tf.TransformListener().lookupTransform("odom", "base_footprint", rospy.Time(0))``.
In-process the stand-in ``tf`` / ``tf2_ros`` (a port of tf2's buffer) gets it from the
simulator's records; with ``--ros`` the simulator node publishes ``tf2_msgs/TFMessage``.
The tests that need Debian's ROS are skipped where it is missing.
"""

import json
import math
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from turtlesim2d.closedloop import check_closed_loop
from turtlesim2d.runtime import grade_script
from turtlesim2d.runtime.ros import ROS_PYTHON, ros_problem

from clock_checks import TICK_NS, plugin_stamp
from seed_numbers import POINTS_AUTOGRADED

SCRIPTS = Path(__file__).parent / "scripts"
NS = 10**9
#: ROS time at the start of a graded script (turtlesim2d.runtime.common.CLOCK_OFFSET_NS).
OFFSET_NS = 10 * NS
STUBS = Path(__file__).resolve().parents[1] / "turtlesim2d" / "runtime" / "script_side"

PROBLEM = ros_problem()
needs_ros = [
    pytest.mark.ros,
    pytest.mark.skipif(PROBLEM is not None, reason=f"real ROS 1 not available: {PROBLEM}"),
]
MODES = [pytest.param(False, id="in-process"), pytest.param(True, id="ros", marks=needs_ros)]

_cache = {}


def graded(path, ros):
    key = (str(path), ros)
    if key not in _cache:
        _cache[key] = grade_script(path, ros=ros)
    return _cache[key]


def fmt(ns):
    """A ROS time as tf2's messages print it."""
    return f"{ns // NS}.{ns % NS:09d}"


def pose_log(result):
    """The fixture's own log lines: (simulated time, the pose it read from tf)."""
    out = []
    for line in result.stdout.splitlines():
        if "]: tf: x=" in line:
            stamp = line.split("]:")[0].split("[")[-1].split(",")[-1].strip()
            out.append((stamp, line.split("]: tf: ")[1]))
    return out


# -- the fixture: a correct controller that reads its pose from tf only -----------------------
@pytest.mark.parametrize("ros", MODES)
def test_a_script_reading_its_pose_from_tf_gets_every_point(ros):
    r = graded(SCRIPTS / "tf_listener.py", ros)
    assert r.status == "finished" and r.exit_code == 0 and r.exited
    assert r.stopped and not r.timed_out and r.last_command == (0.0, 0.0)
    assert r.grade.vertices_reached == 4 and r.grade.score == POINTS_AUTOGRADED
    assert all(v.min_distance < 0.05 for v in r.grade.vertices)
    # no "subscribed to /tf, on which nothing is published" (nor /tf_static, the listener's)
    assert r.notes == []
    assert "TF Exception" not in r.stdout and "Cannot find" not in r.stderr
    # It logs the pose it looked up every 30 loops; its trajectory.csv has those points.
    assert len(pose_log(r)) >= 30 and len(r.script_trajectory) == len(pose_log(r))
    # The gazebo profile's odometry is the true pose, and so is the transform: each point it
    # logged (%f: 1e-6) is a ground-truth sample.
    for x, y in r.script_trajectory.xy:
        assert np.hypot(r.truth.x - x, r.truth.y - y).min() < 2e-6


@pytest.mark.ros
@pytest.mark.skipif(PROBLEM is not None, reason=f"real ROS 1 not available: {PROBLEM}")
def test_the_tf_fixture_reads_the_same_poses_in_both_modes():
    """Lock-step by acknowledgement on /tf: the same pose at the same tick, to the last bit."""
    path = SCRIPTS / "tf_listener.py"
    local, real = graded(path, False), graded(path, True)
    assert pose_log(real) == pose_log(local)
    assert real.mission_time == local.mission_time
    for a, b in zip(real.grade.vertices, local.grade.vertices, strict=True):
        assert a.min_distance == b.min_distance and a.time == b.time
    # the node waited for the script's acknowledgement of each transform, never timed out
    lockstep = real.details["lockstep"]
    assert lockstep["odom_waits_timed_out"] == 0 and lockstep["ack_timeouts"] == 0


def test_the_closed_loop_check_sees_a_script_that_reads_tf_react():
    """The check's lying odometry reaches tf too: in Gazebo both come from the one pose."""
    check = check_closed_loop(SCRIPTS / "tf_listener.py")
    assert check.verdict == "closed loop", check.why
    assert check.heading_reacts and check.distance_reacts and not check.open_loop


# -- what a script sees of tf, in both modes ---------------------------------------------------
PROBE = '''\
import json
import rospy
import tf
import tf2_ros
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from tf2_msgs.msg import TFMessage


def attempt(f):
    try:
        return ["ok", f()]
    except Exception as e:
        return [type(e).__name__, str(e), isinstance(e, tf.Exception)]


def pose(m):
    p, q = m.pose.pose.position, m.pose.pose.orientation
    return [[p.x, p.y, p.z], [q.x, q.y, q.z, q.w]]


def lookup(t, target="odom", source="base_footprint"):
    return attempt(lambda: listener.lookupTransform(target, source, t))


rospy.init_node("tf_probe")
pub = rospy.Publisher("/cmd_vel", Twist, queue_size=1)
listener = tf.TransformListener()
out = {}
out["before"] = {
    "lookup": lookup(rospy.Time(0)),
    "can": listener.canTransform("odom", "base_footprint", rospy.Time(0)),
    "exists": listener.frameExists("base_footprint"),
    "latest": attempt(lambda: listener.getLatestCommonTime("odom", "base_footprint").to_nsec()),
}
try:
    listener.lookupTransform("odom", "base_footprint", rospy.Time(0))
except tf.LookupException as e:
    out["before"]["caught"] = [type(e).__module__, isinstance(e, tf2_ros.LookupException)]
tf2_buffer = tf2_ros.Buffer()
out["before"]["tf2"] = attempt(
    lambda: tf2_buffer.lookup_transform("odom", "base_footprint", rospy.Time()))
tf2_listener = tf2_ros.TransformListener(tf2_buffer)
odoms, tfs = [], []
rospy.Subscriber("odom", Odometry, odoms.append)
rospy.Subscriber("/tf", TFMessage, tfs.append)
# Start at a fixed time, 11 s after the buffers' first transforms (10 s: they are full), so
# that what follows does not depend on how long the set-up took (with --ros a script busy for
# more than 20 ms of wall time is stepped over).
rospy.sleep(rospy.Time(21) - rospy.Time.now())
del odoms[:], tfs[:]
out["start"] = rospy.Time.now().to_nsec()
rate = rospy.Rate(10)
ticks = []
for i in range(30):
    cmd = Twist()
    cmd.linear.x, cmd.angular.z = 0.2, 0.8
    pub.publish(cmd)
    seen = len(odoms)
    rate.sleep()
    last = odoms[-1]
    t2 = tf2_buffer.lookup_transform("odom", "base_footprint", rospy.Time(0))
    ticks.append({
        "now": rospy.Time.now().to_nsec(),
        "odom": [last.header.stamp.to_nsec(), pose(last)],
        "latest": lookup(rospy.Time(0)),
        "at_stamp": lookup(last.header.stamp),
        "at_now": lookup(rospy.Time.now()),
        "common": listener.getLatestCommonTime("odom", "base_footprint").to_nsec(),
        "tf2": [t2.header.stamp.to_nsec(), t2.header.frame_id, t2.child_frame_id,
                [t2.transform.translation.x, t2.transform.translation.y,
                 t2.transform.translation.z],
                [t2.transform.rotation.x, t2.transform.rotation.y, t2.transform.rotation.z,
                 t2.transform.rotation.w]],
        # each update of the period, looked up at its own stamp
        "period": [[m.header.stamp.to_nsec(), lookup(m.header.stamp)] for m in odoms[seen:]],
    })
# right away (a script busy for 20 ms of wall time would be stepped over under --ros)
now = rospy.Time.now()
a, b = odoms[-2].header.stamp, odoms[-1].header.stamp
out["after"] = {
    "between": lookup(a + (b - a) * 0.5),
    "inverse": lookup(rospy.Time(0), "base_footprint", "odom"),
    "slashes": lookup(rospy.Time(0), "/odom", "/base_footprint"),
    "future": lookup(now + rospy.Duration(0, 10000000)),
    "past": lookup(rospy.Time(5)),
    "oldest": lookup(rospy.Time(14)),
    "pruned": lookup(rospy.Time(13, 999_000_000)),
    "unknown": lookup(rospy.Time(0), "map"),
    "frames": listener.getFrameStrings(),
    "exists": [listener.frameExists("base_footprint"), listener.frameExists("odom")],
    "string": listener.allFramesAsString(),
}
odoms, tfs = odoms[:], tfs[:]
out["ticks"] = ticks
out["odoms"] = [[m.header.stamp.to_nsec(), pose(m)] for m in odoms]
out["tfs"] = [[len(m.transforms), t.header.frame_id, t.child_frame_id, t.header.stamp.to_nsec(),
               [[t.transform.translation.x, t.transform.translation.y, t.transform.translation.z],
                [t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z,
                 t.transform.rotation.w]]]
              for m in tfs for t in m.transforms[:1]]
t0 = rospy.Time.now()
out["after"]["wait_map"] = attempt(lambda: listener.waitForTransform(
    "map", "base_footprint", rospy.Time(0), rospy.Duration(0.5)))
out["after"]["waited"] = (rospy.Time.now() - t0).to_nsec()
print("TF_PROBE " + json.dumps(out))
'''


def probe(tmp_path, ros):
    path = tmp_path / "closed_loop.py"
    path.write_text(PROBE)
    r = grade_script(path, ros=ros)
    assert r.status == "finished", (r.problem, r.stderr[-3000:])
    line = next(ln for ln in r.stdout.splitlines() if ln.startswith("TF_PROBE "))
    return r, json.loads(line[len("TF_PROBE "):])


_probes = {}


def probed(tmp_path_factory, ros):
    if ros not in _probes:
        _probes[ros] = probe(tmp_path_factory.mktemp("tf_probe"), ros)
    return _probes[ros]


@pytest.mark.parametrize("ros", MODES)
def test_lookups_before_the_first_update_raise_as_tf_does(tmp_path_factory, ros):
    _, log = probed(tmp_path_factory, ros)
    before = log["before"]
    missing = '"odom" passed to lookupTransform argument target_frame does not exist. '
    assert before["lookup"] == ["LookupException", missing, True]
    assert before["tf2"] == ["LookupException", missing, True]
    assert before["can"] == 0 and before["exists"] is False
    assert before["latest"] == [
        "LookupException", '"odom" passed to get_latest_common_time does not exist. ', True]
    # tf.LookupException is tf2's (tf2_ros.LookupException), as tracebacks name it: tf2
    assert before["caught"] == ["tf2", True]


@pytest.mark.parametrize("ros", MODES)
def test_the_transform_at_each_update_is_the_odometry_pose_exactly(tmp_path_factory, ros):
    r, log = probed(tmp_path_factory, ros)
    start, odoms, ticks = log["start"], log["odoms"], log["ticks"]
    assert start == 21 * NS
    # one TFMessage per odometry update, the same stamp, frames and numbers
    assert [[1, "odom", "base_footprint", stamp, p] for stamp, p in odoms] == log["tfs"]
    assert [stamp for stamp, _ in odoms] == [
        OFFSET_NS + plugin_stamp(k) for k in range(1, 2000)
        if start < OFFSET_NS + plugin_stamp(k) <= ticks[-1]["now"]]
    for j, tick in enumerate(ticks, start=1):
        assert tick["now"] == start + j * TICK_NS
        stamp, p = tick["odom"]
        assert stamp == tick["now"]  # an update at each 0.1 s tick, delivered before the wake
        assert tick["common"] == stamp
        assert tick["latest"] == tick["at_stamp"] == tick["at_now"] == ["ok", p]
        assert tick["tf2"] == [stamp, "odom", "base_footprint", *p]
    # The period's earlier updates, looked up at their own stamps: tf2 interpolates with a
    # ratio of 0, which gives the translation exactly and the rotation to an ulp.
    period = [entry for tick in ticks for entry in tick["period"]]
    assert [stamp for stamp, _ in period] == [stamp for stamp, _ in odoms]
    for (_, (xyz, q)), (_, found) in zip(odoms, period, strict=True):
        assert found[0] == "ok" and found[1][0] == xyz
        assert np.allclose(found[1][1], q, rtol=0, atol=4e-16)
    # the robot drove an arc: the poses change
    x, y = odoms[-1][1][0][:2]
    assert x > 0.1 and y > 0.1 and odoms[-1][1][1][2] > 0.5
    assert r.notes == []


@pytest.mark.parametrize("ros", MODES)
def test_times_outside_the_buffer_and_unknown_frames_raise_as_tf_does(tmp_path_factory, ros):
    _, log = probed(tmp_path_factory, ros)
    after, odoms = log["after"], log["odoms"]
    (_, (pa, qa)), (tb, (pb, qb)) = odoms[-2], odoms[-1]
    ok, (xyz, q) = after["between"]
    # halfway between the last two updates: the translations' midpoint, a slerp of the yaw
    assert ok == "ok" and np.allclose(xyz, np.add(pa, pb) / 2, rtol=0, atol=1e-15)
    yaw = [2 * math.atan2(qq[2], qq[3]) for qq in (qa, q, qb)]
    assert yaw[1] == pytest.approx((yaw[0] + yaw[2]) / 2, abs=1e-12)
    now = log["ticks"][-1]["now"]
    tail = ", when looking up transform from frame [base_footprint] to frame [odom]"
    assert after["future"] == [
        "ExtrapolationException",
        f"Lookup would require extrapolation 0.010000000s into the future.  Requested time "
        f"{fmt(now + 10_000_000)} but the latest data is at time {fmt(tb)}" + tail, True]
    # The buffer keeps 10 s: at 24 s its oldest transform is the update at 14 s.
    assert after["oldest"][0] == "ok"
    assert after["pruned"] == [
        "ExtrapolationException",
        "Lookup would require extrapolation 0.001000000s into the past.  Requested time "
        "13.999000000 but the earliest data is at time 14.000000000" + tail, True]
    assert after["past"] == [
        "ExtrapolationException",
        "Lookup would require extrapolation 9.000000000s into the past.  Requested time "
        "5.000000000 but the earliest data is at time 14.000000000" + tail, True]
    assert after["unknown"] == [
        "LookupException", '"map" passed to lookupTransform argument target_frame does not '
        "exist. ", True]
    # tf drops a leading slash; the inverse is the inverse
    assert after["slashes"] == log["ticks"][-1]["latest"]
    ok, (inv_t, inv_q) = after["inverse"]
    assert inv_q == [-qb[0], -qb[1], -qb[2], qb[3]]
    yaw_b = 2 * math.atan2(qb[2], qb[3])
    back = [-(math.cos(yaw_b) * pb[0] + math.sin(yaw_b) * pb[1]),
            math.sin(yaw_b) * pb[0] - math.cos(yaw_b) * pb[1]]
    assert np.allclose(inv_t[:2], back, rtol=0, atol=1e-15) and inv_t[2] == 0.0
    # only a frame with a parent "exists" for tf (odom is the root)
    assert after["frames"] == ["base_footprint"] and after["exists"] == [True, False]
    assert after["string"] == "Frame base_footprint exists with parent odom.\n"
    # waitForTransform polls (1 % of the timeout, simulated time) and gives up after it
    assert after["wait_map"] == [
        "TransformException", "canTransform: target_frame map does not exist.", True]
    assert after["waited"] == 500_000_000


@pytest.mark.ros
@pytest.mark.skipif(PROBLEM is not None, reason=f"real ROS 1 not available: {PROBLEM}")
def test_what_a_script_sees_of_tf_is_the_same_in_both_modes(tmp_path_factory):
    """Every number, stamp and message of the probe, in-process and against real tf2."""
    assert probed(tmp_path_factory, True)[1] == probed(tmp_path_factory, False)[1]


# -- the stand-in's buffer against Debian's tf2 ------------------------------------------------
OPERATIONS = '''\
import json, math, random
import rospy, tf
from geometry_msgs.msg import TransformStamped

out = []


def attempt(f):
    try:
        r = f()
        if hasattr(r, "to_nsec"):
            r = ["time", r.to_nsec()]
        out.append(["ok", r])
    except Exception as e:
        out.append([type(e).__name__, str(e)])


def ts(parent, child, ns, x, y, yaw):
    t = TransformStamped()
    t.header.frame_id, t.child_frame_id = parent, child
    t.header.stamp = rospy.Time(ns // 10**9, ns % 10**9)
    t.transform.translation.x, t.transform.translation.y = x, y
    t.transform.rotation.z, t.transform.rotation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return t


def T(sec, nsec=0):
    return rospy.Time(sec, nsec)


tr = tf.Transformer()
attempt(lambda: tr.lookupTransform("odom", "base_footprint", T(0)))
attempt(lambda: tr.lookupTransform("odom", "odom", T(0)))
attempt(lambda: tr.canTransform("odom", "base_footprint", T(0)))
attempt(lambda: tr.getLatestCommonTime("odom", "base_footprint"))
attempt(lambda: tr.waitForTransform("odom", "base_footprint", T(0), rospy.Duration(1)))
tr.setTransform(ts("odom", "base_footprint", 10_033_000_000, 1.0, 2.0, 0.5))
for t in (T(0), T(10, 33_000_000), T(10, 34_000_000)):
    attempt(lambda: tr.lookupTransform("odom", "base_footprint", t))
    attempt(lambda: tr.lookupTransform("base_footprint", "odom", t))
for a, b in (("map", "base_footprint"), ("odom", "base_link"), ("/odom", "/base_footprint"),
             ("", "base_footprint"), ("base_footprint", "base_footprint")):
    attempt(lambda: tr.lookupTransform(a, b, T(0)))
    attempt(lambda: tr.canTransform(a, b, T(0)))
attempt(lambda: tr.lookupTransform("odom", "base_footprint", 0))
attempt(lambda: tr.getFrameStrings())
attempt(lambda: [tr.frameExists("odom"), tr.frameExists("base_footprint")])
attempt(lambda: tr.getLatestCommonTime("base_footprint", "odom"))
attempt(lambda: tr.getLatestCommonTime("odom", "odom"))
# a drive with random turns, wrapping past pi, looked up at random times
rng = random.Random(12)
yaw, x, y, ns = 0.5, 1.0, 2.0, 10_033_000_000
for k in range(400):
    ns += rng.choice((33_000_000, 34_000_000))
    yaw += rng.uniform(-0.4, 0.6)
    yaw = math.atan2(math.sin(yaw), math.cos(yaw))
    x, y = x + 0.01 * math.cos(yaw), y + 0.01 * math.sin(yaw)
    tr.setTransform(ts("odom", "base_footprint", ns, x, y, yaw))
    if k >= 100 and k % 3 == 0:
        t = max(ns - rng.randrange(0, 11 * 10**9), 10**9)
        attempt(lambda: tr.lookupTransform("odom", "base_footprint", T(0, t)))
        attempt(lambda: tr.lookupTransform("base_footprint", "odom", T(0, t)))
attempt(lambda: tr.setTransform(ts("odom", "base_footprint", ns, 0.0, 0.0, 0.0)))
attempt(lambda: tr.lookupTransform("odom", "base_footprint", T(0)))
attempt(lambda: tr.setTransform(ts("odom", "base_footprint", ns - 10_500_000_000, 0, 0, 0)))
attempt(lambda: tr.allFramesAsString())
# a tree: map -> odom -> base_footprint -> base_link, and odom -> wheel; then a second tree
tr = tf.Transformer()
for parent, child, times in (("map", "odom", (10_000_000_000, 10_500_000_000)),
                             ("odom", "base_footprint", (10_100_000_000, 10_200_000_000)),
                             ("base_footprint", "base_link", (10_150_000_000, 10_250_000_000)),
                             ("odom", "wheel", (10_170_000_000, 10_300_000_000)),
                             ("world", "other", (10_100_000_000,))):
    for i, t in enumerate(times):
        tr.setTransform(ts(parent, child, t, 0.5 + i * 0.1, -0.25 + i * 0.3, 0.3 + i * 0.45))
for a, b in (("map", "base_link"), ("base_link", "map"), ("wheel", "base_link"),
             ("base_link", "wheel"), ("base_footprint", "map"), ("odom", "other")):
    attempt(lambda: tr.getLatestCommonTime(a, b))
    for t in (T(0), T(10, 180_000_000), T(10, 120_000_000), T(10, 400_000_000)):
        attempt(lambda: tr.lookupTransform(a, b, t))
attempt(lambda: tr.allFramesAsString())
attempt(lambda: tr.getFrameStrings())
tr.clear()
attempt(lambda: tr.lookupTransform("odom", "base_footprint", T(0)))
attempt(lambda: tr.lookupTransform("odom", "base_footprint", T(10)))
attempt(lambda: tr.getFrameStrings())
print(json.dumps(out))
'''


def run_operations(stubs):
    prefix = f"import sys; sys.path.insert(0, {str(STUBS)!r})\n" if stubs else ""
    proc = subprocess.run([ROS_PYTHON, "-c", prefix + OPERATIONS], capture_output=True,
                          text=True, check=True, timeout=60, env={"PATH": "/usr/bin:/bin"})
    return json.loads(proc.stdout)


@pytest.mark.ros
@pytest.mark.skipif(PROBLEM is not None, reason=f"real ROS 1 not available: {PROBLEM}")
def test_the_stand_in_buffer_gives_debian_tf2s_numbers_and_errors_to_the_last_bit():
    real, ours = run_operations(False), run_operations(True)
    assert len(ours) == len(real) > 150
    assert ours == real
    kinds = {entry[0] for entry in real}
    assert {"ok", "LookupException", "ExtrapolationException", "ConnectivityException",
            "InvalidArgumentException", "TransformException", "TypeError"} <= kinds


def run_with_stubs(code):
    out = subprocess.run(
        [sys.executable, "-c", f"import sys; sys.path.insert(0, {str(STUBS)!r})\n"
         + textwrap.dedent(code)], capture_output=True, text=True, check=True, timeout=60)
    return out.stdout, out.stderr


def test_the_stand_in_buffer_without_ros():
    """Numbers from Debian's tf2 (python3-tf 1.13.2, tf2 0.7.6), so that this runs anywhere."""
    stdout, stderr = run_with_stubs(
        """
        import json, math
        import rospy, tf, tf2_ros
        from geometry_msgs.msg import TransformStamped
        def ts(ns, x, y, yaw):
            t = TransformStamped()
            t.header.frame_id, t.child_frame_id = "odom", "base_footprint"
            t.header.stamp = rospy.Time(ns // 10**9, ns % 10**9)
            t.transform.translation.x, t.transform.translation.y = x, y
            t.transform.rotation.z, t.transform.rotation.w = math.sin(yaw / 2), math.cos(yaw / 2)
            return t
        tr = tf.Transformer()
        out = {}
        for ns, x, y, yaw in ((10_033_000_000, 1.0, 2.0, 0.5), (10_066_000_000, 1.5, 2.5, 0.9),
                              (10_100_000_000, 2.0, 3.0, 3.1)):
            tr.setTransform(ts(ns, x, y, yaw))
        out["latest"] = tr.lookupTransform("odom", "base_footprint", rospy.Time(0))
        out["mid"] = tr.lookupTransform("odom", "base_footprint", rospy.Time(10, 50_000_000))
        out["inv"] = tr.lookupTransform("base_footprint", "odom", rospy.Time(10, 50_000_000))
        tr.setTransform(ts(10_100_000_000, 9.0, 9.0, 0.0))  # the same stamp: dropped
        tr.setTransform(ts(10_133_000_000, 2.0, 3.0, -3.1))
        out["wrap"] = tr.lookupTransform("odom", "base_footprint", rospy.Time(10, 116_500_000))
        try:
            tr.lookupTransform("odom", "base_footprint", rospy.Time(10, 200_000_000))
        except tf.ExtrapolationException as e:
            out["future"] = str(e)
        tr.setTransform(ts(20_150_000_000, 0.0, 0.0, 0.0))  # 10 s later: the rest is pruned
        try:
            tr.lookupTransform("odom", "base_footprint", rospy.Time(10, 133_000_000))
        except tf.ExtrapolationException as e:
            out["pruned"] = str(e)
        out["mro"] = [c.__name__ for c in tf.ExtrapolationException.__mro__]
        out["same"] = [tf.LookupException is tf2_ros.LookupException,
                       tf.Exception is tf2_ros.TransformException]
        try:
            tf.TransformListener()
        except rospy.ROSInitException as e:
            out["no_node"] = str(e)
        print(json.dumps(out))
        """
    )
    out = json.loads(stdout)
    assert out["latest"] == [[2.0, 3.0, 0.0], [0.0, 0.0, 0.999783764189357, 0.020794827803092428]]
    assert out["mid"] == [[1.2575757575757576, 2.257575757575758, 0.0],
                          [0.0, 0.0, 0.34574281270831325, 0.9383293171699071]]
    assert out["inv"] == [[-2.4217275850487687, -0.9018761506159558, 0.0],
                          [0.0, 0.0, -0.34574281270831325, 0.9383293171699071]]
    assert out["wrap"] == [[2.0, 3.0, 0.0], [0.0, 0.0, 1.0000000000000002, 0.0]]
    assert out["future"] == (
        "Lookup would require extrapolation 0.067000000s into the future.  Requested time "
        "10.200000000 but the latest data is at time 10.133000000, when looking up transform "
        "from frame [base_footprint] to frame [odom]")
    assert out["pruned"] == (
        "Lookup would require extrapolation at time 10.133000000, but only time 20.150000000 is "
        "in the buffer, when looking up transform from frame [base_footprint] to frame [odom]")
    assert out["mro"] == ["ExtrapolationException", "TransformException", "Exception",
                          "BaseException", "object"]
    assert out["same"] == [True, True]
    assert out["no_node"] == "time is not initialized. Have you called init_node()?"
    assert ("TF_REPEATED_DATA ignoring data with redundant timestamp for frame base_footprint"
            in stderr)


def test_a_broadcaster_is_accepted_and_its_transforms_dropped(tmp_path):
    path = tmp_path / "closed_loop.py"
    path.write_text(textwrap.dedent(
        """
        import rospy, tf
        rospy.init_node("broadcast")
        br = tf.TransformBroadcaster()
        listener = tf.TransformListener()
        for i in range(5):
            br.sendTransform((1, 0, 0), (0, 0, 0, 1), rospy.Time.now(), "goal", "odom")
            rospy.sleep(0.1)
        print("FRAMES", listener.getFrameStrings())
        """))
    r = grade_script(path)
    assert r.status == "finished" and "FRAMES ['base_footprint']" in r.stdout
    assert any("transforms the script broadcasts are dropped" in e for e in r.details["events"])

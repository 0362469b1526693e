"""Grading unmodified student scripts against real ROS 1 (``grade_script(..., ros=True)``).

Needs Debian's ROS packages (``.ci/run`` installs them); skipped where they are missing.
Each run starts its own rosmaster, the simulator node and the script, and must leave no
process behind.
"""

import json
import math
import os
import subprocess
import textwrap
from pathlib import Path

import pytest

from turtlesim2d.runtime import grade_script
from turtlesim2d.runtime.ros import ROS_PYTHON, ros_problem

from clock_checks import TICK_NS, check_clock, probe_log
from seed_numbers import POINTS_AUTOGRADED, POINTS_ON_TIME, TIME_LIMIT

SCRIPTS = Path(__file__).parent / "scripts"
STUBS = Path(__file__).resolve().parents[1] / "turtlesim2d" / "runtime" / "script_side"

PROBLEM = ros_problem()
pytestmark = [
    pytest.mark.ros,
    pytest.mark.skipif(PROBLEM is not None, reason=f"real ROS 1 not available: {PROBLEM}"),
]

_cache = {}


def alive(pid):
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rfind(")") + 2] not in "ZX"


def leftovers(result):
    """Processes of the run still alive: the ones it started, and any naming its port or folder.

    (Only this run's: other ROS grades may be running on the machine at the same time.)
    """
    extra = result.details
    left = [name for name, pid in extra["pids"].items() if alive(pid)]
    port = f"-p {extra['port']}"
    run_dir = extra["run_dir"]
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmd = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if ("rosmaster" in cmd and cmd.rstrip().endswith(port)) or run_dir in cmd:
            if alive(int(entry.name)):
                left.append(cmd)
    return left


def ros_graded(name, **kwargs):
    key = (name, tuple(sorted(kwargs.items())))
    if key not in _cache:
        result = grade_script(SCRIPTS / f"{name}.py", ros=True, **kwargs)
        assert leftovers(result) == [], "processes left after the run"
        _cache[key] = result
    return _cache[key]


#: Every fixture whose loop sleeps (all but never_sleeps): the two modes must agree on them.
SLEEPING = sorted(p.stem for p in SCRIPTS.glob("*.py") if p.stem != "never_sleeps")


@pytest.mark.parametrize("name", SLEEPING)
def test_in_process_and_ros_agree_on_every_fixture_that_sleeps(name):
    """The README's claim: each vertex's closest approach within 1 mm, each time 0.1 s."""
    ros = ros_graded(name)
    local = grade_script(SCRIPTS / f"{name}.py")
    assert (ros.mode, local.mode) == ("ros", "in-process")
    assert ros.status == local.status and ros.exited == local.exited
    assert ros.stopped == local.stopped and ros.timed_out == local.timed_out
    assert ros.grade.verdict == local.grade.verdict
    # the same end of the graded window: the script's last moment in simulated time
    assert abs(ros.mission_time - local.mission_time) <= 0.1 + 1e-9
    for a, b in zip(ros.grade.vertices, local.grade.vertices, strict=True):
        if not math.isfinite(b.min_distance):  # the robot never left the start
            assert not math.isfinite(a.min_distance)
            continue
        assert abs(a.min_distance - b.min_distance) < 1e-3, (a, b)
        assert (a.time is None) == (b.time is None)
        if a.time is not None:
            assert abs(a.time - b.time) <= 0.1 + 1e-9, (a, b)


def test_correct_solution_under_ros():
    r = ros_graded("correct_pd")
    assert r.status == "finished" and r.exited and r.stopped and not r.timed_out
    assert r.grade.vertices_reached == 4 and r.grade.score == POINTS_AUTOGRADED
    assert r.exit_code == 0
    # the script's own log, written by the real rospy script
    assert r.script_trajectory is not None and len(r.script_trajectory) > 20
    assert r.details["lockstep"]["steps"] > 500


def test_ros_clock_each_message_before_the_sleep_that_spans_it():
    r = ros_graded("clock_probe")
    messages, wakes = check_clock(probe_log(r))
    # Lock-step: a period's odometry goes out before its /clock tick, so inside the
    # callback rospy.Time.now() is still the tick before the message's stamp.
    start = probe_log(r)["start"]
    for _seq, stamp, now in messages:
        assert (now - start) % TICK_NS == 0 and stamp - TICK_NS <= now < stamp
    assert len(wakes) == 30 and r.mission_time == 3.0


def test_seed_sample_under_ros():
    r = ros_graded("seed_sample")
    assert r.status == "finished" and r.exit_code == 0 and r.exited
    assert r.grade.vertices_reached == 0 and r.problem is None
    assert r.mission_time < 3.0


def test_never_stops_is_shut_down_at_the_limit_and_saves_its_file():
    r = ros_graded("never_stops")
    assert r.status == "timed_out" and r.timed_out and not r.exited
    assert r.grade.vertices_reached == 4 and r.grade.score == POINTS_AUTOGRADED - POINTS_ON_TIME
    assert r.mission_time == TIME_LIMIT  # the graded window never runs past the limit
    assert r.script_trajectory is not None and len(r.script_trajectory) > 60


@pytest.mark.slow
def test_never_sleeps_is_graded_not_hung_and_gets_the_in_process_verdict():
    r = ros_graded("never_sleeps")
    local = grade_script(SCRIPTS / "never_sleeps.py")
    assert r.status == local.status == "finished"
    assert r.grade.verdict == local.grade.verdict
    # A loop that never sleeps is stepped over every 20 ms of wall time with --ros and moved
    # 1 ms per rospy call in-process, so the paths differ (README: up to a few centimetres).
    for a, b in zip(r.grade.vertices, local.grade.vertices, strict=True):
        assert abs(a.min_distance - b.min_distance) < 0.03


def test_crash_half_way_under_ros():
    r = ros_graded("crash_halfway")
    assert r.status == "crashed" and r.exit_code == 1 and not r.exited
    assert r.traceback.splitlines()[-1].startswith("AttributeError:")
    assert "reprot_progress" in r.problem
    assert r.grade.vertices_reached == 2 and not r.stopped


def test_nonzero_last_command_under_ros():
    r = ros_graded("nonzero_last")
    assert r.grade.vertices_reached == 4 and r.exited and not r.stopped
    assert abs(r.last_command[0]) > 0.01 and r.coast_distance > 0.1


def test_turtlebot2_topics_under_ros():
    r = ros_graded("turtlebot2_topics")
    assert r.grade.vertices_reached == 4 and r.exited and r.stopped
    assert "cmd_vel_mux/input/navi" in r.details["published"]


def test_python2_and_import_failures_under_ros():
    p2 = ros_graded("python2_only")
    assert p2.status == "syntax_error" and "Python 2" in p2.problem
    imp = ros_graded("import_fails")
    assert imp.status == "import_error" and "kobuki_msgs" in imp.problem
    assert "Debian's python3" in imp.problem


def test_script_ignoring_sigint_is_killed_and_nothing_is_left(tmp_path):
    script = tmp_path / "closed_loop.py"
    script.write_text(
        textwrap.dedent(
            """\
            import signal, time
            import rospy
            from geometry_msgs.msg import Twist
            rospy.init_node("stubborn")
            pub = rospy.Publisher("/cmd_vel", Twist, queue_size=1)
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            rate = rospy.Rate(10)
            while True:
                pub.publish(Twist())
                rate.sleep()
            """
        )
    )
    r = grade_script(script, ros=True, time_limit=3.0)
    assert r.status == "killed" and r.exit_code is None and r.timed_out
    assert "after the SIGINT" in r.problem
    assert leftovers(r) == []


def test_wall_clock_guard_under_ros(tmp_path):
    script = tmp_path / "closed_loop.py"
    script.write_text("import rospy\nrospy.init_node('spin')\nwhile True:\n    pass\n")
    r = grade_script(script, ros=True, wall_limit=4.0)
    assert r.status == "killed" and "wall-clock guard" in r.problem
    assert leftovers(r) == []


def test_stub_messages_have_the_real_layout():
    names = {
        "std_msgs.msg": ["Header", "Empty", "Float64", "String", "Bool", "ColorRGBA"],
        "geometry_msgs.msg": [
            "Twist", "Vector3", "Point", "Quaternion", "Pose", "Pose2D", "PoseStamped",
            "PoseWithCovariance", "TwistWithCovariance", "TwistStamped", "Transform",
            "TransformStamped", "Accel", "Point32", "Polygon",
        ],
        "nav_msgs.msg": ["Odometry", "Path"],
        "rosgraph_msgs.msg": ["Clock"],
        "tf2_msgs.msg": ["TFMessage"],
    }  # fmt: skip
    code = textwrap.dedent(
        f"""
        import importlib, json
        out = {{}}
        for mod, classes in {names!r}.items():
            m = importlib.import_module(mod)
            for c in classes:
                cls = getattr(m, c)
                out[cls._type] = [list(cls.__slots__), list(cls._slot_types)]
        print(json.dumps(out))
        """
    )
    real = subprocess.run([ROS_PYTHON, "-c", code], capture_output=True, text=True, check=True,
                          env={**os.environ, "PYTHONPATH": ""})
    ours = subprocess.run([ROS_PYTHON, "-c", f"import sys; sys.path.insert(0, {str(STUBS)!r})\n"
                           + code], capture_output=True, text=True, check=True,
                          env={**os.environ, "PYTHONPATH": ""})
    assert json.loads(ours.stdout) == json.loads(real.stdout)


def test_stub_transformations_match_ros_tf():
    code = textwrap.dedent(
        f"""
        import importlib.util, json
        import numpy as np
        import tf.transformations as real
        spec = importlib.util.spec_from_file_location(
            "ours", {str(STUBS / "tf" / "transformations.py")!r})
        ours = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(ours)
        rng = np.random.default_rng(7)
        worst = 0.0
        for axes in real._AXES2TUPLE:
            for _ in range(20):
                a = rng.uniform(-3, 3, 3)
                q = real.quaternion_from_euler(*a, axes=axes)
                m = real.euler_matrix(*a, axes=axes)
                pairs = [
                    (ours.quaternion_from_euler(*a, axes=axes), q),
                    (ours.euler_from_quaternion(list(q), axes=axes),
                     real.euler_from_quaternion(list(q), axes=axes)),
                    (ours.euler_matrix(*a, axes=axes), m),
                    (ours.euler_from_matrix(m, axes=axes), real.euler_from_matrix(m, axes=axes)),
                    (ours.quaternion_matrix(q), real.quaternion_matrix(q)),
                    (ours.quaternion_from_matrix(m), real.quaternion_from_matrix(m)),
                    (ours.quaternion_multiply(q, q[::-1]), real.quaternion_multiply(q, q[::-1])),
                    (ours.quaternion_inverse(q), real.quaternion_inverse(q)),
                    (ours.quaternion_about_axis(a[0], a), real.quaternion_about_axis(a[0], a)),
                    (ours.rotation_matrix(a[0], a, a), real.rotation_matrix(a[0], a, a)),
                    (ours.quaternion_slerp(q, q[::-1], 0.3),
                     real.quaternion_slerp(q, q[::-1], 0.3)),
                ]
                for x, y in pairs:
                    worst = max(worst, float(np.max(np.abs(np.asarray(x) - np.asarray(y)))))
        print(json.dumps(worst))
        """
    )
    out = subprocess.run([ROS_PYTHON, "-c", code], capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONPATH": ""})
    assert json.loads(out.stdout) < 1e-12


def test_rosrun_arguments_reach_the_script_under_ros(tmp_path):
    from test_runtime import REMAP

    path = tmp_path / "closed_loop.py"
    path.write_text(REMAP)
    r = grade_script(path, ros=True,
                     args=["_kp:=3", "_kd:=0.25", "my_cmd:=/cmd_vel", "__name:=other"])
    assert "NAME /other KP 3 KD 0.25" in r.output and "TOPIC /cmd_vel" in r.output
    assert r.last_command == (0.1, 0.0)


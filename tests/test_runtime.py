"""Grading unmodified student scripts in-process (turtlesim2d.runtime, no ROS needed).

The fixture scripts in tests/scripts are written in the seed's template style; small
scripts written here probe single rospy behaviours of the stand-in.
"""

import json
import math
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from turtlesim2d.errors import InputError
from turtlesim2d.runtime import find_scripts, folder_table, grade_folder, grade_script
from turtlesim2d.runtime.ros import ros_problem, run_ros

from clock_checks import check_clock, probe_log

SCRIPTS = Path(__file__).parent / "scripts"
STUBS = Path(__file__).resolve().parents[1] / "turtlesim2d" / "runtime" / "script_side"

_cache = {}


def graded(name, **kwargs):
    """Grade a fixture script once per parameter set (the runs are deterministic)."""
    key = (name, tuple(sorted(kwargs.items())))
    if key not in _cache:
        _cache[key] = grade_script(SCRIPTS / f"{name}.py", **kwargs)
    return _cache[key]


HEADER = """\
import math
import rospy
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from std_msgs.msg import Empty
"""


def write_script(tmp_path, body, name="closed_loop.py"):
    path = tmp_path / name
    path.write_text(HEADER + textwrap.dedent(body))
    return path


# -- the fixture scripts -------------------------------------------------------------------
def test_seed_sample_drives_forward_once_and_returns():
    r = graded("seed_sample")
    assert r.status == "finished" and r.exit_code == 0 and r.exited
    assert r.problem is None and r.traceback is None
    assert r.grade.vertices_reached == 0
    # It published v=0.5 once and returned after the 10 resets (1 s): Gazebo's plugin
    # holds the command, so the robot is still driving off.
    assert r.mission_time == pytest.approx(1.0, abs=0.05)
    assert r.last_command == (0.5, 0.0)
    assert not r.stopped
    assert r.final_speed[0] == pytest.approx(0.5, abs=1e-6)
    assert r.coast_distance == pytest.approx(0.5 * 3.0, abs=0.2)
    assert "still MOVING" in r.report()
    # The template logs its first point at the 100th odometry message: an empty file.
    assert r.script_csv is not None and r.script_csv.strip() == ""
    assert r.script_trajectory is None
    # The first of its 10 resets goes out the moment the publisher is made, before rospy has
    # connected it: lost, as in ROS (nothing listens to /reset in Gazebo anyway).
    assert r.details["resets"] == 9 and r.details["lost"] == {"reset": 1}
    assert r.notes == []


def test_correct_solution_gets_every_point():
    r = graded("correct_pd")
    assert r.status == "finished" and r.exited and r.stopped and not r.timed_out
    g = r.grade
    assert g.vertices_reached == 4 and g.score == g.max_score == 60
    assert all(v.min_distance < 0.05 for v in g.vertices)
    times = [v.time for v in g.vertices]
    assert times == sorted(times)
    assert 60 < r.mission_time < 150
    assert r.last_command == (0.0, 0.0)
    assert r.notes == []
    # the ground truth is the plugin's 30 Hz, from the start to the script's end
    dt = np.diff(r.truth.t)
    assert dt.min() > 0.03 and dt.max() < 0.036
    assert r.truth.t[-1] == pytest.approx(r.mission_time, abs=0.04)


def test_script_log_is_kept_and_matches_the_ground_truth():
    r = graded("correct_pd")
    own = r.script_trajectory
    # one point per 100 odometry messages, counted from the subscription after 1 s of resets
    assert own is not None and len(own) == (len(r.truth) - 31) // 100
    # The gazebo profile's odometry is the true pose, and the template logs the pose of
    # every 100th odometry message: each logged point is a ground-truth sample (%f: 1e-6).
    for x, y in own.xy:
        assert np.hypot(r.truth.x - x, r.truth.y - y).min() < 2e-6


def test_in_process_grading_is_deterministic():
    a = graded("correct_pd")
    b = grade_script(SCRIPTS / "correct_pd.py")
    for name in ("t", "x", "y", "theta", "v", "omega"):
        assert np.array_equal(getattr(a.truth, name), getattr(b.truth, name))
    assert a.script_csv == b.script_csv


def test_loop_that_never_stops_times_out_and_its_finally_saves_the_file():
    r = graded("never_stops")
    assert r.status == "timed_out" and r.timed_out and not r.exited
    g = r.grade
    assert g.timed_out and g.vertices_reached == 4 and g.score == 50
    assert 240.0 <= r.mission_time < 241.0
    assert r.details["shutdown_reason"] == "signal-2"
    # finally: ran after the shutdown: the log covers the whole 240 s and ends at the origin
    own = r.script_trajectory
    assert own is not None and len(own) == (len(r.truth) - 31) // 100 == 71
    assert math.hypot(*own.xy[-1]) < 0.1
    assert any("finally" in n for n in r.notes)


def test_loop_that_never_sleeps_still_advances_time_and_is_graded():
    r = graded("never_sleeps")
    assert r.status == "finished" and r.exited and r.stopped
    assert r.grade.vertices_reached == 4
    assert r.details["nudges"] > 10_000
    assert any("without sleeping" in n for n in r.notes)
    assert 30 < r.mission_time < 240


def test_crash_half_way_names_the_error_and_keeps_the_log():
    r = graded("crash_halfway")
    assert r.status == "crashed" and r.exit_code == 1 and not r.exited
    assert "AttributeError" in r.problem and "reprot_progress" in r.problem
    assert r.traceback.splitlines()[-1].startswith("AttributeError:")
    assert "crash_halfway.py" in r.traceback and "turtlesim2d" not in r.traceback
    assert r.grade.vertices_reached == 2
    assert r.grade.points["on_time"] == 0
    assert not r.stopped and r.last_command[0] == pytest.approx(0.2)
    assert r.script_trajectory is not None and len(r.script_trajectory) > 5


def test_nonzero_last_command_leaves_the_robot_moving():
    r = graded("nonzero_last")
    assert r.status == "finished" and r.exited
    assert r.grade.vertices_reached == 4
    assert not r.stopped
    assert abs(r.last_command[0]) > 0.01
    assert r.coast_distance > 0.1
    assert r.to_dict()["stopped"] is False


def test_nonzero_last_command_stops_on_the_real_robot_firmware_timeout():
    r = graded("nonzero_last", profile="burger")
    assert r.stopped and abs(r.last_command[0]) > 0.01
    assert "0.5 s cmd_vel timeout" in r.report()
    assert r.coast_distance < 0.05


def test_turtlebot2_topic_names_drive_the_robot():
    r = graded("turtlebot2_topics")
    assert r.status == "finished" and r.exited and r.stopped
    assert r.grade.vertices_reached == 4
    assert set(r.details["published"]) == {
        "cmd_vel_mux/input/navi",
        "mobile_base/commands/reset_odometry",
    }
    assert r.notes == []
    # same robot, same commands: the trajectory is the /cmd_vel solution's
    ref = graded("correct_pd")
    assert np.array_equal(r.truth.x, ref.truth.x)


def test_python2_script_gets_a_clear_verdict():
    r = graded("python2_only")
    assert r.status == "syntax_error" and not r.exited
    assert "Python 2" in r.problem and "print" in r.problem
    assert "SyntaxError" in r.traceback
    assert "Traceback" not in r.stderr  # no traceback of ours
    assert r.grade.vertices_reached == 0 and r.grade.score == 0


def test_script_that_fails_to_import_gets_a_clear_verdict():
    r = graded("import_fails")
    assert r.status == "import_error"
    assert "kobuki_msgs" in r.problem
    assert r.traceback.splitlines()[-1] == "ModuleNotFoundError: No module named 'kobuki_msgs'"
    assert "child.py" not in r.traceback and "runpy" not in r.traceback


def test_correct_solution_under_the_burger_profile():
    r = graded("correct_pd", profile="burger")
    assert r.profile == "burger" and r.grade.vertices_reached == 4 and r.stopped


def test_a_shorter_time_limit_cuts_the_mission():
    r = graded("correct_pd", time_limit=30.0)
    assert r.timed_out and r.status == "timed_out" and not r.exited
    assert r.grade.vertices_reached == 1  # [4, 0] is reached at ~21 s
    assert r.grade.time_limit == 30.0


def test_to_dict_is_json_and_carries_grade_and_script_fields():
    d = graded("crash_halfway").to_dict()
    text = json.dumps(d, allow_nan=False)
    back = json.loads(text)
    for key in ("vertices_reached", "vertices", "score", "timed_out"):
        assert key in back
    assert back["status"] == "crashed" and back["exit_code"] == 1
    assert back["script_trajectory"]["samples"] > 0
    assert back["vertices"][0]["reached"] is True


def test_save_writes_truth_script_log_json_and_plot(tmp_path):
    r = graded("correct_pd")
    files = r.save(tmp_path)
    names = sorted(p.name for p in files)
    assert names == [
        "correct_pd.json",
        "correct_pd.output.txt",
        "correct_pd.png",
        "correct_pd.trajectory.csv",
        "correct_pd.truth.csv",
    ]
    assert (tmp_path / "correct_pd.trajectory.csv").read_text() == r.script_csv
    # its whole output, rospy.loginfo lines and all, as it came
    printed = (tmp_path / "correct_pd.output.txt").read_text()
    assert printed == r.output and printed.count("[INFO]") >= 27
    assert "reached [0, 0]" in printed
    from turtlesim2d.trajectory import load_csv

    back = load_csv(tmp_path / "correct_pd.truth.csv")
    assert len(back) == len(r.truth)
    assert (tmp_path / "correct_pd.png").stat().st_size > 10_000


# -- folders --------------------------------------------------------------------------------
def test_grade_folder_skips_helpers_and_prints_a_table(tmp_path):
    (tmp_path / "alice").mkdir()
    shutil.copy(SCRIPTS / "correct_pd.py", tmp_path / "alice" / "closed_loop.py")
    shutil.copy(SCRIPTS / "crash_halfway.py", tmp_path / "bob.py")
    (tmp_path / "alice" / "visualize.py").write_text("import numpy as np\nprint(np.pi)\n")
    assert [p.relative_to(tmp_path).as_posix() for p in find_scripts(tmp_path)] == [
        "alice/closed_loop.py",
        "bob.py",
    ]
    results = grade_folder(tmp_path, outdir=tmp_path / "out")
    assert [r.grade.vertices_reached for r in results] == [4, 2]
    table = folder_table(results, tmp_path)
    assert "alice/closed_loop.py" in table and "bob.py" in table
    assert "crashed" in table
    assert (tmp_path / "out" / "alice" / "closed_loop.png").exists()
    assert (tmp_path / "out" / "bob.json").exists()


# -- bad input --------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("args", "kwargs", "words"),
    [
        (("no/such/closed_loop.py",), {}, "no such file"),
        ((SCRIPTS,), {}, "not a file"),
        ((Path(__file__).parent / "data",), {}, "not a file"),
        ((SCRIPTS / "correct_pd.py",), {"profile": "webots"}, "unknown profile"),
        ((SCRIPTS / "correct_pd.py",), {"time_limit": -1}, "time_limit"),
        ((SCRIPTS / "correct_pd.py",), {"wall_limit": float("nan")}, "wall_limit"),
        ((SCRIPTS / "correct_pd.py",), {"traction": 1.0}, "unknown profile option"),
    ],
)
def test_bad_input_raises_input_error(args, kwargs, words):
    with pytest.raises(InputError, match=words):
        grade_script(*args, **kwargs)


def test_not_a_python_file(tmp_path):
    p = tmp_path / "closed_loop.txt"
    p.write_text("print(1)\n")
    with pytest.raises(InputError, match=r"\.py"):
        grade_script(p)


def test_folder_without_scripts(tmp_path):
    (tmp_path / "visualize.py").write_text("import numpy\n")
    with pytest.raises(InputError, match="no Python script that uses rospy"):
        grade_folder(tmp_path)


# -- rospy behaviours of the stand-in --------------------------------------------------------
def test_time_and_callbacks_seen_by_a_script(tmp_path):
    path = write_script(
        tmp_path,
        """
        import json
        rospy.init_node("probe")
        stamps, times = [], []
        rospy.Subscriber("odom", Odometry, lambda m: stamps.append(m.header.stamp.to_sec()))
        rate = rospy.Rate(10)
        for i in range(20):
            times.append(rospy.get_time())
            rate.sleep()
        t0 = rospy.Time.now()
        rospy.sleep(rospy.Duration(1, 500000000))
        d = rospy.Time.now() - t0
        print("PROBE" + json.dumps([times, stamps, d.to_sec(), type(d).__name__]))
        """,
    )
    r = grade_script(path)
    line = next(ln for ln in r.stdout.splitlines() if ln.startswith("PROBE"))
    times, stamps, slept, kind = json.loads(line[5:])
    assert np.allclose(np.diff(times), 0.1, atol=1e-9)
    assert kind == "Duration" and slept == pytest.approx(1.5, abs=1e-9)
    # 3.5 s of odometry at the plugin's rate: 1000 Hz physics, an update every 34/33 ms
    rate = (len(stamps) - 1) / (stamps[-1] - stamps[0])
    assert 29.0 < rate < 30.1
    assert times[0] >= 1.0  # ROS time does not start at 0 (rospy's "no clock yet")


def test_clock_each_message_at_its_stamp_and_before_the_sleep_that_spans_it():
    r = graded("clock_probe")
    messages, wakes = check_clock(probe_log(r))
    # In-process the callbacks run at the odometry stamps themselves: rospy.Time.now()
    # inside the callback is the message's stamp, to the nanosecond.
    assert all(now == stamp for _seq, stamp, now in messages)
    assert len(wakes) == 30 and r.mission_time == 3.0
    # The probe's first command, published the moment its Publisher was made, is lost as in
    # rospy; the rest drive the robot.
    assert r.details["lost"] == {"cmd_vel": 1} and r.details["commands"] == 29
    assert any("before rospy had connected" in n for n in r.notes)


def test_spin_with_a_callback_that_drives_and_shuts_down(tmp_path):
    path = write_script(
        tmp_path,
        """
        class Bot:
            def __init__(self):
                rospy.init_node("spinner")
                self.pub = rospy.Publisher("cmd_vel", Twist, queue_size=1)
                rospy.Subscriber("odom", Odometry, self.cb)

            def cb(self, msg):
                t = Twist()
                if msg.pose.pose.position.x < 1.0:
                    t.linear.x = 0.2
                    self.pub.publish(t)
                else:
                    self.pub.publish(t)
                    rospy.signal_shutdown("arrived")

        Bot()
        rospy.spin()
        """,
    )
    r = grade_script(path)
    assert r.status == "finished" and r.exited and r.stopped
    assert r.truth.x[-1] == pytest.approx(1.0, abs=0.05)
    assert r.details["shutdown_reason"] == "arrived"


def test_wait_for_message_and_on_shutdown_hook(tmp_path):
    path = write_script(
        tmp_path,
        """
        rospy.init_node("hook")
        pub = rospy.Publisher("/cmd_vel", Twist, queue_size=1)
        first = rospy.wait_for_message("odom", Odometry, timeout=2)
        assert first.child_frame_id == "base_footprint" and first.header.frame_id == "odom"
        rospy.on_shutdown(lambda: pub.publish(Twist()))
        t = Twist()
        t.linear.x = 0.3
        pub.publish(t)
        rospy.sleep(2.0)
        """,
    )
    r = grade_script(path)
    assert r.status == "finished", (r.problem, r.traceback)
    assert r.stopped and r.last_command == (0.0, 0.0)  # the hook's zero Twist


def test_callback_errors_are_logged_and_the_script_goes_on(tmp_path):
    path = write_script(
        tmp_path,
        """
        rospy.init_node("bad")
        rospy.Subscriber("odom", Odometry, lambda m: m.pose.pose.heading)
        rospy.sleep(1.0)
        print("still here")
        """,
    )
    r = grade_script(path)
    assert r.status == "finished" and "still here" in r.stdout
    assert r.details["callback_errors"] == 30
    assert "bad callback" in r.stderr
    assert any("AttributeError" in n for n in r.notes)


def test_busy_wait_on_a_callback_flag_without_rospy_calls(tmp_path):
    path = write_script(
        tmp_path,
        """
        class Bot:
            def __init__(self):
                rospy.init_node("busy")
                self.pose = None
                rospy.Subscriber("odom", Odometry, self.cb)
                while self.pose is None:
                    pass  # rospy's receive thread would set it
                print("got", self.pose)

            def cb(self, msg):
                self.pose = msg.pose.pose.position.x

        Bot()
        """,
    )
    r = grade_script(path)
    assert r.status == "finished" and "got 0.0" in r.stdout
    assert r.details["stall_steps"] >= 1
    assert any("busy-waited" in n for n in r.notes)


def test_time_sleep_runs_on_the_simulated_clock(tmp_path):
    path = write_script(
        tmp_path,
        """
        import time
        rospy.init_node("sleeper")
        pub = rospy.Publisher("/cmd_vel", Twist, queue_size=1)
        t = Twist()
        t.linear.x = 0.1
        for i in range(50):
            pub.publish(t)
            time.sleep(0.1)
        pub.publish(Twist())
        """,
    )
    r = grade_script(path)
    assert r.mission_time == pytest.approx(5.0, abs=1e-6)
    assert r.truth.x[-1] == pytest.approx(0.5, abs=0.06)


def test_unknown_topics_are_reported(tmp_path):
    path = write_script(
        tmp_path,
        """
        rospy.init_node("lost")
        pub = rospy.Publisher("/turtle1/cmd_vel", Twist, queue_size=1)
        rospy.Subscriber("/turtle1/pose", Odometry, lambda m: None)
        for i in range(10):
            pub.publish(Twist())
            rospy.sleep(0.1)
        """,
    )
    r = grade_script(path)
    text = " ".join(r.notes)
    assert "/turtle1/cmd_vel, which nothing listens to" in text
    assert "/turtle1/pose" in text and "never published a velocity command" in text


def test_sys_exit_with_an_error_code(tmp_path):
    path = write_script(tmp_path, 'rospy.init_node("x")\nrospy.sleep(0.5)\nraise SystemExit(3)\n')
    r = grade_script(path)
    assert r.exit_code == 3 and not r.exited and r.status == "finished"
    assert any("status 3" in n for n in r.notes)


def test_script_ignoring_the_shutdown_is_killed(tmp_path):
    path = write_script(
        tmp_path,
        """
        rospy.init_node("stubborn")
        rate = rospy.Rate(10)
        while True:
            try:
                rate.sleep()
            except rospy.ROSInterruptException:
                pass
        """,
    )
    r = grade_script(path, time_limit=5.0)
    assert r.status == "killed" and r.exit_code is None and not r.exited
    assert r.timed_out and "after the shutdown" in r.problem
    assert "line" in r.problem  # where it was


def test_hung_script_is_stopped_by_the_wall_clock_guard(tmp_path):
    path = tmp_path / "closed_loop.py"
    path.write_text("import rospy\nwhile True:\n    pass\n")
    r = grade_script(path, wall_limit=2.0)
    assert r.status == "killed" and "wall-clock guard" in r.problem
    assert re.search(r"closed_loop\.py, line [23], in <module>", r.problem)


def test_uncaught_interrupt_at_the_limit(tmp_path):
    path = write_script(
        tmp_path,
        """
        rospy.init_node("loop")
        rate = rospy.Rate(10)
        while True:
            rate.sleep()
        """,
    )
    r = grade_script(path, time_limit=3.0)
    assert r.status == "timed_out" and r.exit_code == -2
    assert "ROSInterruptException" in r.traceback


# -- the stand-in modules themselves ---------------------------------------------------------
def run_with_stubs(code):
    """Run ``code`` with the stand-ins first on sys.path; return its stdout."""
    env_code = f"import sys; sys.path.insert(0, {str(STUBS)!r})\n" + textwrap.dedent(code)
    out = subprocess.run(
        [sys.executable, "-c", env_code], capture_output=True, text=True, check=True, timeout=60
    )
    return out.stdout


def test_message_defaults_and_constructor_rules():
    out = run_with_stubs(
        """
        import json
        from geometry_msgs.msg import Twist, Vector3, Quaternion
        from nav_msgs.msg import Odometry
        from std_msgs.msg import Empty
        import genpy
        o = Odometry()
        t = Twist(linear=Vector3(x=1.0))
        errors = []
        for bad in (lambda: Twist(1), lambda: Twist(speed=1), lambda: Twist(Vector3(), z=1)):
            try:
                bad()
            except (TypeError, AttributeError) as e:
                errors.append(type(e).__name__)
        print(json.dumps({
            "cov": o.pose.covariance, "stamp": o.header.stamp.to_nsec(),
            "q": [Quaternion().x, Quaternion().w], "t": [t.linear.x, t.angular.z],
            "slots": Odometry.__slots__, "types": Odometry._slot_types,
            "eq": Twist() == Twist(), "type": Odometry._type, "errors": errors,
            "empty": Empty._slot_types == () or list(Empty._slot_types) == [],
            "str": str(Twist()).splitlines()[:2],
        }))
        """
    )
    d = json.loads(out)
    assert d["cov"] == [0.0] * 36 and d["stamp"] == 0
    assert d["q"] == [0.0, 0.0]  # ROS messages default to an all-zero quaternion
    assert d["t"] == [1.0, 0.0]
    assert d["slots"] == ["header", "child_frame_id", "pose", "twist"]
    assert d["types"] == [
        "std_msgs/Header",
        "string",
        "geometry_msgs/PoseWithCovariance",
        "geometry_msgs/TwistWithCovariance",
    ]
    assert d["eq"] and d["type"] == "nav_msgs/Odometry" and d["empty"]
    assert d["errors"] == ["TypeError", "AttributeError", "TypeError"]
    assert d["str"] == ["linear: ", "  x: 0.0"]


def test_time_and_duration_arithmetic():
    out = run_with_stubs(
        """
        import json
        from genpy import Time, Duration
        r = []
        r.append((Time(1, 5) + Duration(0, 999999999)).to_nsec())
        r.append((Time(3) - Time(1, 500000000)).to_sec())
        r.append(type(Time(3) - Time(1)).__name__)
        r.append((Duration(1) * 2.5).to_sec())
        r.append(Duration(-1, 500000000).to_nsec())
        r.append(Time.from_sec(1.25).nsecs)
        r.append(Duration(3) / Duration(2))
        r.append(Time(2) > Time(1, 999999999))
        for bad in (lambda: Time(-1), lambda: Time(1) + Time(1), lambda: Time(1) < Duration(1)):
            try:
                bad()
                r.append("no error")
            except TypeError:
                r.append("TypeError")
        print(json.dumps(r))
        """
    )
    assert json.loads(out) == [
        2_000_000_004, 1.5, "Duration", 2.5, -500_000_000, 250_000_000, 1.5, True,
        "TypeError", "TypeError", "TypeError",
    ]  # fmt: skip


def test_transformations_round_trip_and_yaw():
    out = run_with_stubs(
        """
        import json, math
        import numpy as np
        import tf
        from tf.transformations import euler_from_quaternion, quaternion_from_euler
        rng = np.random.default_rng(1)
        worst = 0.0
        for axes in ("sxyz", "rzyx", "szxz", "rxyx"):
            for _ in range(50):
                a = rng.uniform(-1.4, 1.4, 3)
                q = quaternion_from_euler(*a, axes=axes)
                b = euler_from_quaternion(list(q), axes=axes)
                qb = quaternion_from_euler(*b, axes=axes)
                worst = max(worst, min(np.abs(q - qb).max(), np.abs(q + qb).max()))
        yaw = [tf.transformations.euler_from_quaternion([0, 0, math.sin(y / 2), math.cos(y / 2)])[2]
               for y in (0.3, 3.0, -2.0)]
        print(json.dumps([worst, yaw, tf.transformations.euler_from_matrix(
            tf.transformations.rotation_matrix(0.7, [0, 0, 1]).tolist())[2]]))
        """
    )
    worst, yaw, from_matrix = json.loads(out)
    assert worst < 1e-12
    assert yaw == pytest.approx([0.3, 3.0, -2.0], abs=1e-12)
    assert from_matrix == pytest.approx(0.7, abs=1e-12)


def test_ros_problem_names_the_install_line(tmp_path):
    fake = tmp_path / "python3"
    fake.write_text("#!/bin/sh\nexit 1\n")
    fake.chmod(0o755)
    problem = ros_problem(str(fake))
    assert problem is not None and "apt-get install" in problem and "ros-core" in problem
    with pytest.raises(InputError, match="apt-get install"):
        run_ros(SCRIPTS / "correct_pd.py", profile="gazebo", time_limit=240, wall_limit=10,
                python=str(fake))


# -- the command line ---------------------------------------------------------------------
def test_cli_grades_a_script_as_json(capsys):
    from turtlesim2d.cli import main

    assert main(["grade", str(SCRIPTS / "seed_sample.py"), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["vertices_reached"] == 0 and data["status"] == "finished"
    assert data["stopped"] is False and data["mode"] == "in-process"


def test_cli_grades_a_folder_and_writes_files(tmp_path, capsys):
    from turtlesim2d.cli import main

    shutil.copy(SCRIPTS / "import_fails.py", tmp_path / "closed_loop.py")
    assert main(["grade", str(tmp_path), "--profile", "burger", "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "burger profile" in out and "import_error" in out and "1 script(s)" in out
    assert (tmp_path / "o" / "closed_loop.json").exists()


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["grade", "no/such/closed_loop.py"], "no such file"),
        (["grade", str(Path(__file__).parent / "data" / "x.csv"), "--ros"], "--ros and --out"),
    ],
)
def test_cli_bad_input_exits_2_without_a_traceback(argv, words, capsys):
    from turtlesim2d.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err


def test_timer_callback_control_loop_with_spin(tmp_path):
    path = write_script(
        tmp_path,
        """
        class Bot:
            def __init__(self):
                rospy.init_node("timer")
                self.x = 0.0
                self.pub = rospy.Publisher("/cmd_vel", Twist, queue_size=1)
                rospy.Subscriber("odom", Odometry, self.cb)
                self.ticks = []
                rospy.Timer(rospy.Duration(0.1), self.tick)

            def cb(self, m):
                self.x = m.pose.pose.position.x

            def tick(self, event):
                self.ticks.append(event.current_real.to_sec())
                t = Twist()
                if self.x < 1.0:
                    t.linear.x = 0.2
                self.pub.publish(t)  # after signal_shutdown it would be dropped, as in rospy
                if self.x >= 1.0:
                    rospy.signal_shutdown("done")

        bot = Bot()
        rospy.spin()
        print("TICKS", len(bot.ticks), round(bot.ticks[1] - bot.ticks[0], 9))
        """,
    )
    r = grade_script(path)
    assert r.status == "finished" and r.stopped
    assert r.truth.x[-1] == pytest.approx(1.0, abs=0.05)
    assert "0.1" in next(ln for ln in r.stdout.splitlines() if ln.startswith("TICKS"))


def test_control_loop_in_a_thread_while_main_spins(tmp_path):
    path = write_script(
        tmp_path,
        """
        import threading

        class Bot:
            def __init__(self):
                rospy.init_node("threads")
                self.x = 0.0
                self.pub = rospy.Publisher("/cmd_vel", Twist, queue_size=1)
                rospy.Subscriber("odom", Odometry, self.cb)
                threading.Thread(target=self.loop).start()

            def cb(self, m):
                self.x = m.pose.pose.position.x

            def loop(self):
                rate = rospy.Rate(10)
                t = Twist()
                t.linear.x = 0.2
                while not rospy.is_shutdown() and self.x < 1.0:
                    self.pub.publish(t)
                    rate.sleep()
                self.pub.publish(Twist())
                rospy.signal_shutdown("done")

        Bot()
        rospy.spin()
        """,
    )
    a = grade_script(path)
    b = grade_script(path)
    assert a.status == "finished" and a.stopped and a.details["stall_steps"] == 0
    assert a.truth.x[-1] == pytest.approx(1.0, abs=0.05)
    assert np.array_equal(a.truth.x, b.truth.x)  # threads, yet deterministic


REMAP = """\
import rospy
from geometry_msgs.msg import Twist
rospy.init_node("p")
print("NAME", rospy.get_name(), "KP", rospy.get_param("~kp", 2.0), "KD", rospy.get_param("~kd"))
pub = rospy.Publisher("/my_cmd", Twist, queue_size=1)
print("TOPIC", pub.resolved_name)
rospy.sleep(0.2)
t = Twist()
t.linear.x = 0.1
pub.publish(t)
rospy.sleep(1.0)
"""


def test_rosrun_arguments_reach_the_script(tmp_path):
    """grade_script(args=...): private parameters, a remapping and __name, as rosrun passes."""
    path = tmp_path / "closed_loop.py"
    path.write_text(REMAP)
    r = grade_script(path, args=["_kp:=3", "_kd:=0.25", "my_cmd:=/cmd_vel", "__name:=other"])
    assert "NAME /other KP 3 KD 0.25" in r.output and "TOPIC /cmd_vel" in r.output
    assert r.last_command == (0.1, 0.0)  # the remapped publisher drove the robot
    with pytest.raises(InputError, match="list of strings"):
        grade_script(path, args="_kp:=3")



def test_warm_keeper_outlives_an_interrupt_of_the_graders_process_group():
    # JupyterLab's "interrupt kernel" and Ctrl-C signal the grader's whole process group:
    # the warm keeper (a fork server) must neither die nor print a traceback, and the next
    # grade still gets a warm box
    code = textwrap.dedent("""
        import os, signal, sys, time
        from turtlesim2d.runtime import grade_script, sandbox
        first = grade_script(sys.argv[1])
        server = sandbox._WARM["server"]
        try:
            os.killpg(os.getpgid(0), signal.SIGINT)
            time.sleep(0.5)
        except KeyboardInterrupt:
            pass
        time.sleep(0.5)
        second = grade_script(sys.argv[1])
        print(server.proc.poll() is None, sandbox._WARM.get("server") is server,
              first.grade.score, second.grade.score)
    """)
    done = subprocess.run([sys.executable, "-c", code, str(SCRIPTS / "correct_pd.py")],
                          capture_output=True, text=True, timeout=120, start_new_session=True)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "Traceback" not in done.stderr and "KeyboardInterrupt" not in done.stderr
    assert done.stdout.split() == ["True", "True", "60.0", "60.0"]


def test_a_non_finite_cmd_vel_is_ignored_and_reported(tmp_path):
    # Gazebo's plugin would take a NaN twist; the grader ignores it and says so, in-process
    # as with --ros (the stand-in once dropped it before the grader saw it)
    script = write_script(tmp_path, """
        rospy.init_node("nan")
        pub = rospy.Publisher("/cmd_vel", Twist, queue_size=10)
        rate = rospy.Rate(10)
        rate.sleep()
        bad = Twist()
        bad.linear.x = float("nan")
        pub.publish(bad)
        rate.sleep()
        pub.publish(Twist())
        rate.sleep()
    """)
    r = grade_script(script)
    assert r.status == "finished"
    assert len(r.details["bad_commands"]) == 1
    t, v, w = r.details["bad_commands"][0]
    assert t == pytest.approx(0.1) and math.isnan(v) and w == 0.0
    assert r.details["commands"] == 1  # the zero twist; the NaN one never reached the robot
    assert any("non-finite cmd_vel" in n for n in r.notes), r.notes
    assert r.last_command == (0.0, 0.0)

"""The closed-loop check, the odometry bias it injects, and the rubric's readings."""

import json
import math
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from turtlesim2d.closedloop import check_closed_loop
from turtlesim2d.errors import InputError
from turtlesim2d.faults import Faults, FaultyBurger
from turtlesim2d.runtime import grade_script

from seed_numbers import POINTS_ON_TIME, POINTS_PER_VERTEX

SCRIPTS = Path(__file__).parent / "scripts"
NS = 1_000_000_000

#: The fixtures that are correct solutions (they must never be flagged).
CLOSED = ["correct_pd", "nonzero_last", "robust_fast_late_brake", "robust_slow_margin",
          "turtlebot2_topics", "crash_halfway", "never_stops", "tf_listener", "params_pd"]


def test_an_odometry_bias_moves_the_odometry_not_the_robot():
    faults = Faults(odom_bias=(0.4, -0.1, 0.3), bias_start=1.0)
    lied, true = FaultyBurger("gazebo", faults=faults), FaultyBurger("gazebo")
    for robot in (lied, true):
        robot.command(0.2, 0.1)
    before = lied.advance_to(NS - 1)
    after = lied.advance_to(2 * NS)
    ref_before, ref_after = true.advance_to(NS - 1), true.advance_to(2 * NS)
    for a, b in zip(before, ref_before, strict=True):  # nothing before bias_start
        assert (a.x, a.y, a.theta) == (b.x, b.y, b.theta)
    for a, b in zip(after, ref_after, strict=True):
        assert a.x == pytest.approx(b.x + 0.4, abs=1e-12)
        assert a.y == pytest.approx(b.y - 0.1, abs=1e-12)
        assert a.theta == pytest.approx(b.theta + 0.3, abs=1e-12)
    assert lied.pose == true.pose  # the robot itself went the same way
    assert not faults.is_nominal and faults.has_bias
    with pytest.raises(InputError, match="odom_bias"):
        Faults(odom_bias=(1.0, 2.0))


@pytest.mark.parametrize("name", CLOSED)
def test_no_correct_script_is_flagged(name):
    check = check_closed_loop(SCRIPTS / f"{name}.py")
    assert check.verdict == "closed loop", check.why
    assert check.heading_reacts and check.distance_reacts and not check.open_loop


def test_timed_drives_and_turns_are_open_loop_although_they_pass():
    nominal = grade_script(SCRIPTS / "open_loop_timed.py")
    assert nominal.grade.vertices_reached == 4  # tuned on the nominal robot: it passes
    check = check_closed_loop(SCRIPTS / "open_loop_timed.py", nominal=nominal)
    assert check.verdict == "open loop" and check.open_loop
    assert check.heading_response == 0.0 and check.distance_response == 0.0
    assert "did not change at all" in check.why


def test_timed_legs_with_a_heading_controller_are_distance_open_loop():
    check = check_closed_loop(SCRIPTS / "distance_open_loop.py")
    assert check.verdict == "distance open loop"
    assert check.heading_reacts and not check.distance_reacts
    assert "stopped at the same tick as before" in check.why


def test_a_distance_controller_stops_as_much_sooner_as_the_lie_says():
    check = check_closed_loop(SCRIPTS / "correct_pd.py")
    # 0.4 m at the fixture's 0.2 m/s: 2 s sooner, to the tick
    assert check.distance_response == pytest.approx(2.0, abs=0.1 + 1e-9)
    assert check.inject_at == pytest.approx(3.0)


def test_a_script_that_never_drives_is_not_checked():
    check = check_closed_loop(SCRIPTS / "python2_only.py")
    assert check.verdict == "not checked" and "never drove" in check.why


def test_grade_prints_and_writes_the_check():
    out = subprocess.run([sys.executable, "-m", "turtlesim2d", "grade",
                          str(SCRIPTS / "open_loop_timed.py"), "--json"],
                         capture_output=True, text=True, timeout=120, check=True).stdout
    data = json.loads(out)
    assert data["closed_loop"]["verdict"] == "open loop"
    text = subprocess.run([sys.executable, "-m", "turtlesim2d", "grade",
                           str(SCRIPTS / "correct_pd.py")],
                          capture_output=True, text=True, timeout=120, check=True).stdout
    assert "closed-loop check: closed loop: from t = 3 s" in text
    quick = subprocess.run([sys.executable, "-m", "turtlesim2d", "grade",
                            str(SCRIPTS / "correct_pd.py"), "--json", "--no-closed-loop"],
                           capture_output=True, text=True, timeout=120, check=True).stdout
    assert json.loads(quick)["closed_loop"] is None


SKIPS_A_VERTEX = """\
import math
import rospy
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry

# Drives the square but cuts the second corner by 0.5 m; logs its pose at every message.
rospy.init_node("cutter")
pub = rospy.Publisher("/cmd_vel", Twist, queue_size=1)
pose = [0.0, 0.0, 0.0]
log = []

def cb(m):
    q = m.pose.pose.orientation
    pose[:] = [m.pose.pose.position.x, m.pose.pose.position.y,
               2 * math.atan2(q.z, q.w)]
    log.append((pose[0], pose[1]))

rospy.Subscriber("odom", Odometry, cb)
rate = rospy.Rate(10)
rate.sleep()
for gx, gy in [(4, 0), (3.5, 3.5), (0, 4), (0, 0)]:
    while not rospy.is_shutdown():
        dx, dy = gx - pose[0], gy - pose[1]
        dist = math.hypot(dx, dy)
        if dist < 0.03:
            break
        e = math.atan2(dy, dx) - pose[2]
        e = math.atan2(math.sin(e), math.cos(e))
        t = Twist()
        t.angular.z = 3.0 * e
        t.linear.x = min(0.3, dist) if abs(e) < 0.3 else 0.0
        pub.publish(t)
        rate.sleep()
pub.publish(Twist())
rate.sleep()
with open("trajectory.csv", "w") as fh:
    for x, y in log[::{every}]:
        fh.write(f"{{x:f}},{{y:f}}\\n")
"""


def test_the_rubric_readings_differ_where_they_should(tmp_path):
    script = tmp_path / "closed_loop.py"
    script.write_text(SKIPS_A_VERTEX.format(every=100))  # the template's sparse log
    r = grade_script(script)
    assert [v.reached for v in r.grade.vertices] == [True, False, True, True]
    readings = r.readings
    assert readings["nominal"] == {"vertices": 3, "score": 3 * POINTS_PER_VERTEX
                                   + POINTS_ON_TIME}
    assert readings["strict_in_order"]["vertices"] == 1
    assert readings["strict_in_order"]["score"] == POINTS_PER_VERTEX + POINTS_ON_TIME
    assert readings["own_log"] is not None and readings["own_log"]["vertices"] < 3
    line = r.readings_line()
    assert line.startswith("3/4; 1/4 under the strict in-order reading")
    assert "if graded on its own trajectory.csv" in line
    assert "the rubric's readings: 3/4; 1/4" in r.report()
    assert r.to_dict()["readings"] == readings


def test_the_readings_agree_on_a_full_log(tmp_path):
    script = tmp_path / "closed_loop.py"
    script.write_text(SKIPS_A_VERTEX.format(every=1).replace("(3.5, 3.5)", "(4, 4)"))
    r = grade_script(script)
    assert r.grade.vertices_reached == 4 and r.readings_line() is None
    assert np.all(np.diff(r.command_log[:, 0]) >= 0)  # the grader's log, in time order
    # its first command goes out at the first tick after the publisher connected (0.1 s)
    assert math.isclose(r.command_log[0, 0], 0.1, abs_tol=1e-9)


def test_a_folder_gradebook_carries_gradescope_metadata(tmp_path):
    folder = tmp_path / "export"
    for sid, fixture in (("101", "correct_pd"), ("102", "open_loop_timed")):
        (folder / f"submission_{sid}").mkdir(parents=True)
        (folder / f"submission_{sid}" / "closed_loop.py").write_text(
            (SCRIPTS / f"{fixture}.py").read_text())
    (folder / "submission_metadata.yml").write_text(textwrap.dedent("""\
        submission_101:
          :submitters:
          - :name: Ada Lovelace
            :sid: '1001'
            :email: ada@example.edu
        submission_102:
          :submitters:
          - :name: Bob Open
            :sid: '1002'
            :email: bob@example.edu
          - :name: Carol Loop
            :sid: '1003'
            :email: carol@example.edu
        """))
    csv_path = tmp_path / "grades.csv"
    proc = subprocess.run([sys.executable, "-m", "turtlesim2d", "grade", str(folder), "--csv",
                           str(csv_path), "--closed-loop"], capture_output=True, text=True,
                          timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    import csv

    with csv_path.open() as fh:
        rows = {r["submission"]: r for r in csv.DictReader(fh)}
    ada, pair = rows["submission_101"], rows["submission_102"]
    assert (ada["name"], ada["email"], ada["sid"], ada["submission_id"]) == (
        "Ada Lovelace", "ada@example.edu", "1001", "101")
    assert pair["name"] == "Bob Open; Carol Loop" and pair["sid"] == "1002; 1003"
    assert ada["vertices"] == "4" and float(ada["score"]) == 60.0 and ada["status"] == "finished"
    assert ada["closed_loop"] == "closed loop" and pair["closed_loop"] == "open loop"
    bad = subprocess.run([sys.executable, "-m", "turtlesim2d", "grade", str(folder), "--csv"],
                         capture_output=True, text=True, timeout=60, check=False)
    assert bad.returncode == 2 and "give the file" in bad.stderr


def test_a_folder_gradebook_says_robust_or_fragile_with_robust(tmp_path):
    folder = tmp_path / "export"
    for name, fixture in (("a", "correct_pd"), ("b", "robust_fast_late_brake")):
        (folder / name).mkdir(parents=True)
        (folder / name / "closed_loop.py").write_text((SCRIPTS / f"{fixture}.py").read_text())
    csv_path = tmp_path / "grades.csv"
    proc = subprocess.run([sys.executable, "-m", "turtlesim2d", "grade", str(folder), "--csv",
                           str(csv_path), "--robust"], capture_output=True, text=True,
                          timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    import csv

    with csv_path.open() as fh:
        rows = {r["submission"]: r for r in csv.DictReader(fh)}
    assert rows["a"]["robust"] == "robust" and rows["b"]["robust"] == "fragile"
    assert rows["a"]["score"] == rows["b"]["score"] == "60.0"  # fragile, not failed
    assert "robustness: fragile: 4/4 under 10 of 12" in proc.stdout
    bad = subprocess.run([sys.executable, "-m", "turtlesim2d", "grade", str(folder), "--robust",
                          "--profile", "burger"], capture_output=True, text=True, timeout=60,
                         check=False)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1

"""Tests of turtlesim2d.trajectory: the seed's CSV format, the loader, sparse(), the plot."""

from __future__ import annotations

import math
import re
from pathlib import Path

import matplotlib
import numpy as np
import pytest

from turtlesim2d.errors import InputError
from turtlesim2d.trajectory import (
    Trajectory,
    as_trajectory,
    load_csv,
    plot_trajectory,
    save_csv,
)

from seed_numbers import SQUARE, TOLERANCE

DATA = Path(__file__).parent / "data"
SEED_SPARSE = DATA / "seed_sparse.csv"


def seed_like_run(rate=30.0, speed=0.2, turn_rate=1.0, stop_short=0.04):
    """A full-rate odometry log of a turn-then-drive square (30 Hz, like Gazebo's odom).

    The robot turns in place at ``turn_rate`` toward each vertex, then drives at ``speed``
    and stops ``stop_short`` before it. tests/data/seed_sparse.csv is ``.sparse()`` of this,
    written by ``save_csv`` (test_fixture_is_the_seed_log_of_the_run checks that).
    """
    dt = 1.0 / rate
    x, y, th = 0.0, 0.0, 0.0
    rows = [(0.0, x, y, th, 0.0, 0.0)]
    for tx, ty in SQUARE:
        want = math.atan2(ty - y, tx - x)
        while abs(err := math.remainder(want - th, math.tau)) > 1e-9:
            w = math.copysign(min(turn_rate, abs(err) / dt), err)
            th = math.remainder(th + w * dt, math.tau)
            rows.append((rows[-1][0] + dt, x, y, th, 0.0, w))
        while (dist := math.hypot(tx - x, ty - y)) > stop_short + 1e-12:
            step = min(speed * dt, dist - stop_short)
            x += step * math.cos(th)
            y += step * math.sin(th)
            rows.append((rows[-1][0] + dt, x, y, th, step / dt, 0.0))
    a = np.array(rows)
    return Trajectory(t=a[:, 0], x=a[:, 1], y=a[:, 2], theta=a[:, 3], v=a[:, 4], omega=a[:, 5])


def seed_logger(poses, every=100):
    """The seed's odometry callback, literally: count, append at the 100th, reset."""
    logging_counter = 0
    trajectory = []
    for pose in poses:
        logging_counter += 1
        if logging_counter == every:
            logging_counter = 0
            trajectory.append(pose)
    return trajectory


# --- Trajectory -------------------------------------------------------------------------


def test_trajectory_holds_read_only_copies_and_xy():
    x = np.array([0.0, 1.0, 2.0])
    tr = Trajectory(x=x, y=[0.0, 0.5, 1.0])
    x[0] = 99.0
    assert tr.x[0] == 0.0
    assert len(tr) == 3
    np.testing.assert_array_equal(tr.xy, [[0, 0], [1, 0.5], [2, 1]])
    assert tr.xy.shape == (3, 2)
    with pytest.raises(ValueError, match="read-only"):
        tr.x[1] = 5.0
    assert tr.t is None and tr.duration is None
    assert tr.columns == ("x", "y")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"x": [0, 1], "y": [0, 1, 2]}, "'y' has 3 values but x has 2"),
        ({"x": [0, 1], "y": [0, 1], "t": [0.0]}, "'t' has 1 values"),
        ({"x": [[0, 1]], "y": [[0, 1]]}, "must be 1-D"),
        ({"x": [0, np.nan], "y": [0, 1]}, "non-finite"),
        ({"x": [0, 1], "y": [0, np.inf]}, "non-finite"),
        ({"x": [0, 1], "y": [0, 1], "theta": [0.0, np.nan]}, "'theta'"),
        ({"x": [0, 1, 2], "y": [0, 1, 2], "t": [0.0, 0.2, 0.1]}, "time decreases at sample 2"),
        ({"x": ["a", "b"], "y": [0, 1]}, "not numeric"),
    ],
)
def test_trajectory_rejects_bad_columns(kwargs, match):
    with pytest.raises(InputError, match=match):
        Trajectory(**kwargs)


def test_duration_is_last_minus_first_time():
    tr = Trajectory(x=[0, 1, 2], y=[0, 0, 0], t=[2.5, 3.0, 10.25])
    assert tr.duration == pytest.approx(7.75)
    assert Trajectory(x=[], y=[], t=[]).duration is None


def test_sparse_logs_what_the_seed_logger_logs():
    n = 1234
    tr = Trajectory(x=np.arange(n, dtype=float), y=-np.arange(n, dtype=float), t=np.arange(n) / 30)
    sp = tr.sparse()
    expected = seed_logger(list(zip(tr.x, tr.y, tr.t, strict=True)))
    assert len(sp) == len(expected) == n // 100
    np.testing.assert_array_equal(sp.x, [p[0] for p in expected])
    np.testing.assert_array_equal(sp.y, [p[1] for p in expected])
    np.testing.assert_array_equal(sp.t, [p[2] for p in expected])
    assert sp.x[0] == 99.0  # the 100th message, 0-based index 99
    assert sp.theta is None


def test_sparse_keeps_every_column_and_handles_short_and_every_one():
    tr = seed_like_run()
    sp = tr.sparse(7)
    for name in ("t", "x", "y", "theta", "v", "omega"):
        np.testing.assert_array_equal(getattr(sp, name), getattr(tr, name)[6::7])
    assert len(tr.sparse(len(tr) + 1)) == 0  # the seed writes an empty file then
    np.testing.assert_array_equal(tr.sparse(1).xy, tr.xy)


@pytest.mark.parametrize("every", [0, -3, 2.5, True])
def test_sparse_rejects_bad_every(every):
    with pytest.raises(InputError, match="positive integer"):
        Trajectory(x=[0.0], y=[0.0]).sparse(every)


def test_as_trajectory_column_rule():
    assert as_trajectory([[1, 2], [3, 4]]).t is None
    tr = as_trajectory([[0.0, 1, 2], [0.1, 3, 4]])
    np.testing.assert_array_equal(tr.t, [0.0, 0.1])
    np.testing.assert_array_equal(tr.x, [1, 3])
    same = Trajectory(x=[0], y=[0])
    assert as_trajectory(same) is same
    with pytest.raises(InputError, match=r"shape \(N, 2\)"):
        as_trajectory(np.zeros((3, 4)))
    with pytest.raises(InputError, match=r"shape \(N, 2\)"):
        as_trajectory([1.0, 2.0])


# --- save_csv / load_csv ------------------------------------------------------------------


def test_save_xy_is_byte_identical_to_the_seed(tmp_path):
    tr = seed_like_run()
    ours = save_csv(tmp_path / "ours.csv", tr)
    seed = tmp_path / "seed.csv"
    # what the seed's closed_loop.py does with its list of [x, y]
    np.savetxt(seed, np.array([[x, y] for x, y in zip(tr.x, tr.y, strict=True)]), fmt="%f",
               delimiter=",")
    assert ours == tmp_path / "ours.csv"
    assert ours.read_bytes() == seed.read_bytes()
    first = ours.read_text().splitlines()[1]
    assert first == f"{tr.x[1]:f},{tr.y[1]:f}"  # %f: 6 decimals, no header


def test_save_xy_of_an_empty_trajectory_is_an_empty_file_like_the_seed(tmp_path):
    p = save_csv(tmp_path / "e.csv", Trajectory(x=[], y=[]))
    seed = tmp_path / "seed.csv"
    np.savetxt(seed, np.array([]), fmt="%f", delimiter=",")
    assert p.read_bytes() == seed.read_bytes() == b""


def test_seed_visualize_reads_our_xy_file(tmp_path):
    tr = seed_like_run()
    p = save_csv(tmp_path / "trajectory.csv", tr)
    arr = np.loadtxt(p, delimiter=",")  # visualize.py's read
    np.testing.assert_allclose(arr, tr.xy, atol=5e-7)


def test_xy_round_trip_full_rate_and_sparse(tmp_path):
    tr = seed_like_run()
    for traj in (tr, tr.sparse()):
        back = load_csv(save_csv(tmp_path / "t.csv", traj))
        assert back.t is None and back.theta is None
        assert len(back) == len(traj)
        np.testing.assert_allclose(back.xy, traj.xy, atol=5e-7)  # %f rounds to 1e-6


def test_full_round_trip_keeps_every_column(tmp_path):
    tr = seed_like_run()
    p = save_csv(tmp_path / "full.csv", tr, columns="full")
    assert p.read_text().splitlines()[0] == "t,x,y,theta,v,omega"
    back = load_csv(p)
    for name in ("t", "x", "y", "theta", "v", "omega"):
        np.testing.assert_allclose(getattr(back, name), getattr(tr, name), atol=1e-9)


def test_full_leaves_missing_columns_out(tmp_path):
    tr = Trajectory(x=[0.0, 1.0], y=[0.5, 0.25], t=[0.0, 0.1])
    p = save_csv(tmp_path / "f.csv", tr, columns="full")
    lines = p.read_text().splitlines()
    assert lines[0] == "t,x,y"
    assert [float(v) for v in lines[2].split(",")] == [0.1, 1.0, 0.25]
    back = load_csv(p)
    assert back.theta is None and back.v is None
    np.testing.assert_allclose(back.t, tr.t)


def test_save_rejects_bad_columns_and_unwritable_path(tmp_path):
    tr = Trajectory(x=[0.0], y=[0.0])
    with pytest.raises(InputError, match="columns='csv'"):
        save_csv(tmp_path / "a.csv", tr, columns="csv")
    with pytest.raises(InputError, match="cannot write"):
        save_csv(tmp_path / "no" / "such" / "dir.csv", tr)


def test_seed_sparse_fixture_loads():
    tr = load_csv(SEED_SPARSE)
    assert tr.t is None
    assert len(tr) == len(SEED_SPARSE.read_text().splitlines())
    np.testing.assert_allclose(tr.xy, np.loadtxt(SEED_SPARSE, delimiter=","))


def test_fixture_is_the_seed_log_of_the_run(tmp_path):
    sparse = seed_like_run().sparse()
    p = save_csv(tmp_path / "s.csv", sparse)
    assert p.read_bytes() == SEED_SPARSE.read_bytes()


def write(tmp_path, text, name="trajectory.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    "text",
    [
        "t,x,y\n0,1,2\n0.5,3,4\n",
        "y,t,x\n2,0,1\n4,0.5,3\n",
        "X , Y , Time\n1,2,0\n3,4,0.5\n",
        "# t,x,y\n0,1,2\n0.5,3,4\n",
        "0,1,2\n\n0.5,3,4\n",
        "\ufefft,x,y\n0,1,2\n0.5,3,4\n",
    ],
)
def test_load_header_time_column_any_order(tmp_path, text):
    tr = load_csv(write(tmp_path, text))
    np.testing.assert_array_equal(tr.t, [0.0, 0.5])
    np.testing.assert_array_equal(tr.x, [1.0, 3.0])
    np.testing.assert_array_equal(tr.y, [2.0, 4.0])


def test_load_two_columns_are_x_y_and_comments_are_skipped(tmp_path):
    tr = load_csv(write(tmp_path, "# made by hand\n1.5, -2\n\n3,4\n"))
    assert tr.t is None
    np.testing.assert_array_equal(tr.xy, [[1.5, -2.0], [3.0, 4.0]])


def test_load_full_header_with_aliases(tmp_path):
    tr = load_csv(write(tmp_path, "time,x,y,yaw,v,w\n0,0,0,0.1,0.2,0.3\n"))
    assert (tr.theta[0], tr.v[0], tr.omega[0]) == (0.1, 0.2, 0.3)


def test_missing_file(tmp_path):
    p = tmp_path / "nope.csv"
    with pytest.raises(InputError, match=r"nope\.csv: no such file"):
        load_csv(p)


def test_directory(tmp_path):
    with pytest.raises(InputError, match="is a directory"):
        load_csv(tmp_path)


@pytest.mark.parametrize(
    ("text", "line", "what"),
    [
        ("", 1, "empty"),
        ("\n\n  \n", 1, "empty"),
        ("x,y\n", 2, "no sample after the header"),
        ("0,0\n1,0\nabc,0\n", 3, "'abc' is not a number"),
        ("0,0\n1,0\n2,0,7\n", 3, "3 values, expected 2"),
        ("0,0\n1\n", 2, "1 values, expected 2"),
        ("0,0\n1,\n", 2, r"column 2 \(y\) is empty"),
        ("0,0\n1,0\n2,0\n3,0\nnan,0\n", 5, "'nan', not a finite"),
        ("0,0\n1,inf\n", 2, "'inf', not a finite"),
        ("0,0\n1,0\n2,0\n3,NaN\n", 4, "'NaN', not a finite"),
        ("1,2,3,4\n", 1, "4 values; without a header"),
        ("5\n", 1, "1 values; without a header"),
        ("hello world\n1,2\n", 1, "unknown column name"),
        ("x,z\n1,2\n", 1, "unknown column name.*'z'"),
        ("1.0,abc\n", 1, "'abc' is not a number"),
        ("t,x\n0,1\n", 1, "must name an x and a y"),
        ("x,y,x\n0,1,2\n", 1, "'x' appears twice"),
        ("t,x,y\n0,0,0\n1,1,1\n0.5,2,2\n", 4, "earlier than the previous"),
        ("0,0,0\n0.1,1,1\n0.1;2;2\n", 3, "1 values, expected 3"),
    ],
)
def test_bad_files_name_file_and_line(tmp_path, text, line, what):
    p = write(tmp_path, text, name="bad_traj.csv")
    with pytest.raises(InputError) as info:
        load_csv(p)
    msg = str(info.value)
    assert str(p) in msg
    assert f"line {line}:" in msg
    assert re.search(what, msg), msg


def test_binary_file(tmp_path):
    p = tmp_path / "b.csv"
    p.write_bytes(b"0,0\n1,1\n\xff\xfe\x00\x01garbage\n")
    with pytest.raises(InputError, match=r"b\.csv: line 3: not UTF-8"):
        load_csv(p)


# --- plot ---------------------------------------------------------------------------------


@pytest.fixture
def plt():
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as pyplot

    yield pyplot
    pyplot.close("all")


def test_plot_has_the_seed_look_and_the_waypoints(plt):
    from matplotlib.patches import Circle
    from matplotlib.ticker import NullLocator

    tr = seed_like_run()
    ax = plot_trajectory(tr)
    assert ax.get_aspect() == 1.0
    assert ax.get_xlim() == (-1.0, 5.0) and ax.get_ylim() == (-1.0, 5.0)
    assert ax.get_xlabel() == "x (m)" and ax.get_ylabel() == "y (m)"
    assert not isinstance(ax.xaxis.get_minor_locator(), NullLocator)
    assert ax.xaxis.get_major_ticks()[0].gridline.get_visible()
    assert ax.xaxis.get_minor_ticks()[0].gridline.get_visible()
    path = ax.lines[0]
    np.testing.assert_array_equal(path.get_xydata(), tr.xy)
    assert path.get_linewidth() == 2
    circles = [p for p in ax.patches if isinstance(p, Circle)]
    assert len(circles) == len(SQUARE)
    for c, w in zip(circles, SQUARE, strict=True):
        assert c.center == pytest.approx(w) and c.radius == TOLERANCE
    assert [t.get_text() for t in ax.texts] == [str(k) for k in range(1, len(SQUARE) + 1)]
    ax.figure.canvas.draw()  # renders under Agg


def test_plot_on_given_axes_without_waypoints_and_kwargs(plt):
    _, ax0 = plt.subplots()
    tr = Trajectory(x=[0, 1, 2], y=[0, 1, 0])
    ax = plot_trajectory(tr, ax=ax0, show_waypoints=False, label="run 1", color="red",
                         linewidth=1)
    assert ax is ax0
    assert len(ax.lines) == 1 and not ax.patches
    assert ax.lines[0].get_color() == "red" and ax.lines[0].get_linewidth() == 1
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["run 1"]


def test_plot_widens_the_limits_for_a_path_that_leaves_the_square(plt):
    ax = plot_trajectory(Trajectory(x=[0.0, 8.0], y=[0.0, -3.0]))
    lo, hi = ax.get_xlim()
    assert lo <= -3.0 and hi >= 8.0


def test_plot_rejects_bad_waypoints_and_tolerance(plt):
    tr = Trajectory(x=[0.0], y=[0.0])
    with pytest.raises(InputError, match="waypoints"):
        plot_trajectory(tr, waypoints=[1, 2, 3])
    with pytest.raises(InputError, match="tolerance"):
        plot_trajectory(tr, tolerance=0.0)

"""Tests of turtlesim2d.grading on hand-made trajectories whose verdict follows from geometry."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

from turtlesim2d.errors import InputError
from turtlesim2d.grading import grade
from turtlesim2d.trajectory import Trajectory, load_csv

from seed_numbers import (
    POINTS_AUTOGRADED,
    POINTS_ON_TIME,
    POINTS_PER_VERTEX,
    SQUARE,
    TIME_LIMIT,
    TOLERANCE,
)

SEED_SPARSE = Path(__file__).parent / "data" / "seed_sparse.csv"
ORIGIN = (0.0, 0.0)


def path_through(corners, spacing=0.01, speed=0.2, t0=0.0, with_time=True):
    """Samples along the polyline through ``corners`` (each corner sampled exactly).

    Consecutive samples are at most ``spacing`` apart; time runs at constant ``speed``.
    Returns the trajectory and the arc length of each corner.
    """
    c = np.asarray(corners, dtype=float)
    pts, arcs, s = [c[:1]], [0.0], 0.0
    for a, b in itertools.pairwise(c):
        length = float(np.hypot(*(b - a)))
        k = max(1, math.ceil(length / spacing))
        u = np.arange(1, k + 1)[:, None] / k
        pts.append(a + u * (b - a))
        s += length
        arcs.append(s)
    p = np.vstack(pts)
    seg = np.hypot(*np.diff(p, axis=0).T)
    arc = np.concatenate(([0.0], np.cumsum(seg)))
    t = t0 + arc / speed if with_time else None
    return Trajectory(x=p[:, 0], y=p[:, 1], t=t), arcs


def reached_flags(g):
    return [v.reached for v in g.vertices]


def expected_score(n_reached, on_time):
    return n_reached * POINTS_PER_VERTEX + (POINTS_ON_TIME if on_time else 0.0)


# --- the plain square -----------------------------------------------------------------


def test_square_through_every_vertex_gets_full_marks_and_the_times():
    speed, spacing = 0.2, 0.01
    tr, arcs = path_through([ORIGIN, *SQUARE], spacing=spacing, speed=speed)
    g = grade(tr)
    assert reached_flags(g) == [True] * 4
    assert g.vertices_reached == 4
    assert g.score == POINTS_AUTOGRADED
    assert not g.timed_out and g.exited and g.on_time
    assert g.mission_time == pytest.approx(arcs[-1] / speed)
    assert g.warnings == ()
    for v, target, s in zip(g.vertices, SQUARE, arcs[1:], strict=True):
        assert v.target == target
        assert v.min_distance == pytest.approx(0.0, abs=1e-12)
        # first sample closer than the tolerance on the approach leg
        # the first sample closer than the tolerance, on the approach leg
        assert (s - TOLERANCE) / speed - 1e-9 <= v.time <= (s - TOLERANCE + spacing) / speed + 1e-9
        assert math.dist(tr.xy[v.index], target) < TOLERANCE
        assert math.dist(tr.xy[v.index - 1], target) >= TOLERANCE
        assert v.closest_time == pytest.approx(s / speed)
    assert g.table().splitlines()[-1] == (
        f"4/4 vertices, on time: {POINTS_AUTOGRADED:.1f}/{POINTS_AUTOGRADED:g} points"
    )


def test_times_are_seconds_since_the_first_sample():
    tr, arcs = path_through([ORIGIN, *SQUARE], speed=0.25, t0=1000.0)
    g = grade(tr)
    assert g.mission_time == pytest.approx(arcs[-1] / 0.25)
    assert g.vertices[3].closest_time == pytest.approx(arcs[-1] / 0.25)


def test_array_input_grades_like_a_trajectory():
    tr, _ = path_through([ORIGIN, *SQUARE], spacing=0.05)
    a = grade(tr).to_dict()
    b = grade(np.column_stack([tr.t, tr.x, tr.y])).to_dict()
    assert a == b
    c = grade(tr.xy)
    assert c.vertices_reached == 4 and c.mission_time is None


# --- the start, the order -------------------------------------------------------------


def test_start_only_counts_nothing_not_even_the_origin():
    rng = np.random.default_rng(3)
    n = 600
    jitter = rng.uniform(-0.03, 0.03, size=(n, 2))  # never 0.1 m from the start
    tr = Trajectory(x=jitter[:, 0], y=jitter[:, 1], t=np.arange(n) / 10)
    g = grade(tr)
    assert g.vertices_reached == 0
    assert reached_flags(g) == [False] * 4
    assert g.start_index is None
    assert g.vertices[3].target == ORIGIN and not g.vertices[3].reached
    assert g.vertices[3].time is None
    assert any("never moved" in w for w in g.warnings)
    # it exited on time, which the rubric's 10 points ask for; no vertex point
    assert g.score == expected_score(0, on_time=True)
    d = g.to_dict()
    assert d["vertices_reached"] == 0
    assert d["vertices"][3]["reached"] is False and d["vertices"][3]["min_distance"] is None


def test_start_is_no_visit_but_a_return_to_the_origin_is():
    tr, arcs = path_through([ORIGIN, (1.0, 0.0), ORIGIN], speed=0.2)
    g = grade(tr)
    assert reached_flags(g) == [False, False, False, True]
    last = g.vertices[3]
    assert last.time == pytest.approx((arcs[-1] - TOLERANCE) / 0.2, abs=0.01 / 0.2)
    assert last.index > g.start_index > 0
    assert math.dist(tr.xy[g.start_index], ORIGIN) >= TOLERANCE
    assert math.dist(tr.xy[g.start_index - 1], ORIGIN) < TOLERANCE


def test_a_start_away_from_the_origin_is_no_visit_either():
    # starts on [4, 0], drives to [4, 4] and stays: [4, 0] was the start, not a visit;
    # [4, 4] is searched from where the robot left the start, and counts
    tr, _ = path_through([(4.0, 0.0), (4.0, 4.0)])
    g = grade(tr)
    assert reached_flags(g) == [False, True, False, False]
    assert g.vertices[0].min_distance >= TOLERANCE
    assert g.vertices[1].window_start == g.start_index


def test_a_missed_vertex_does_not_block_the_later_ones():
    # out to [4, 0] and straight back: [4, 4] and [0, 4] missed, [0, 0] still counts
    tr, _ = path_through([ORIGIN, (4.0, 0.0), ORIGIN])
    g = grade(tr)
    assert reached_flags(g) == [True, False, False, True]
    assert g.score == expected_score(2, on_time=True)
    assert g.vertices[1].min_distance == pytest.approx(4.0, abs=0.01)
    assert g.vertices[2].min_distance == pytest.approx(4.0, abs=1e-9)
    # [4, 4] and [0, 4] were searched from the sample after [4, 0] was reached
    assert g.vertices[1].window_start == g.vertices[0].index + 1
    assert g.vertices[2].window_start == g.vertices[0].index + 1
    assert g.vertices[3].window_start == g.vertices[0].index + 1


def test_vertices_out_of_order_diagonal_first():
    # [4,4] is visited before [4,0]; after [4,0] the path goes diagonally to [0,4]
    tr, _ = path_through([ORIGIN, (4.0, 4.0), (4.0, 0.0), (0.0, 4.0), ORIGIN])
    g = grade(tr)
    assert reached_flags(g) == [True, False, True, True]
    assert g.vertices_reached == 3
    # searched only after [4,0]: the closest approach is the diagonal, 4/sqrt(2) away,
    # although the path went right through [4,4] earlier
    assert g.vertices[1].min_distance == pytest.approx(2 * math.sqrt(2), abs=0.01)
    assert g.vertices[1].polyline_distance == pytest.approx(2 * math.sqrt(2), abs=1e-9)
    assert g.vertices[0].index < g.vertices[2].index < g.vertices[3].index
    assert g.score == expected_score(3, on_time=True)


def test_square_driven_clockwise():
    tr, _ = path_through([ORIGIN, (0.0, 4.0), (4.0, 4.0), (4.0, 0.0), ORIGIN])
    g = grade(tr)
    assert reached_flags(g) == [True, False, False, True]
    # [4,4] is searched from the sample after [4,0] was reached, on the leg from [4,4]
    first = tr.xy[g.vertices[0].index + 1]
    assert g.vertices[1].min_distance == pytest.approx(math.dist(first, SQUARE[1]))
    assert 4.0 - TOLERANCE < g.vertices[1].min_distance <= 4.0 - TOLERANCE + 0.02
    assert g.vertices[2].min_distance == pytest.approx(4.0, abs=1e-9)
    assert g.score == expected_score(2, on_time=True)


def test_trajectory_ending_on_a_vertex_leaves_the_next_windows_empty():
    # the last leg stops at the first sample closer than the tolerance to [0, 4]
    tr, _ = path_through([ORIGIN, (4.0, 0.0), (4.0, 4.0), (0.095, 4.0)])
    g = grade(tr)
    assert reached_flags(g) == [True, True, True, False]
    last = g.vertices[3]
    # the last sample reached [0,4]: nothing after it to search
    assert g.vertices[2].index == len(tr) - 1
    assert last.min_distance == math.inf and last.closest_time is None
    assert g.to_dict()["vertices"][3]["min_distance"] is None


# --- the tolerance ----------------------------------------------------------------------


def chamfered_square(miss):
    """The square with the corner at [4,4] cut so that it passes ``miss`` from it."""
    a = miss * math.sqrt(2)  # a chamfer x + y = 8 - a lies a / sqrt(2) from [4, 4]
    corners = [ORIGIN, (4.0, 0.0), (4.0, 4.0 - a), (4.0 - a, 4.0), (0.0, 4.0), ORIGIN]
    return path_through(corners, spacing=0.001)[0]


@pytest.mark.parametrize(
    ("miss", "counted"), [(0.15, False), (0.101, False), (0.099, True), (0.05, True)]
)
def test_a_vertex_missed_by_more_than_the_tolerance_does_not_count(miss, counted):
    g = grade(chamfered_square(miss))
    v = g.vertices[1]
    assert v.target == SQUARE[1]
    assert v.reached is counted
    assert v.polyline_distance == pytest.approx(miss, abs=1e-9)
    assert miss - 1e-9 <= v.min_distance <= miss + 1e-3
    assert reached_flags(g) == [True, counted, True, True]
    assert g.score == expected_score(3 + counted, on_time=True)
    assert (v.time is None) is not counted
    assert g.warnings == ()  # dense samples: no sparse-log warning


def test_exactly_at_the_tolerance_is_not_within_it():
    # 0.125 and 3.875 are exact in binary: the distance is exactly the tolerance
    tr = Trajectory(x=[0.0, 1.0, 3.875, 1.0], y=[0.0, 0.0, 0.0, 0.0])
    g = grade(tr, tolerance=0.125)
    assert g.vertices[0].min_distance == 0.125
    assert not g.vertices[0].reached
    assert grade(tr, tolerance=0.125 + 2**-20).vertices[0].reached


def test_one_sample_counts_for_one_vertex_only():
    # the sample at x=1.02 is within 0.1 m of both waypoints: it counts for the first only
    tr = Trajectory(x=[0.0, 0.5, 1.02, 2.0, 3.0], y=[0.0] * 5)
    g = grade(tr, waypoints=[(1.0, 0.0), (1.05, 0.0)])
    assert reached_flags(g) == [True, False]
    assert g.vertices[0].index == 2
    assert g.vertices[1].window_start == 3
    assert g.vertices[1].min_distance == pytest.approx(0.95)


def test_tolerance_is_a_parameter():
    tr = chamfered_square(0.15)
    assert grade(tr, tolerance=0.2).vertices[1].reached
    assert not grade(tr, tolerance=0.12).vertices[1].reached


# --- time ---------------------------------------------------------------------------------


def test_timeout_loses_the_time_points_and_what_came_after_the_limit():
    speed = 0.06  # 16 m in ~267 s, over the 240 s limit
    tr, arcs = path_through([ORIGIN, *SQUARE], speed=speed, spacing=0.01)
    reach_times = [(s - TOLERANCE) / speed for s in arcs[1:]]
    assert reach_times[2] < TIME_LIMIT < reach_times[3]
    g = grade(tr)
    assert g.timed_out and not g.on_time
    assert g.mission_time == pytest.approx(arcs[-1] / speed)
    assert reached_flags(g) == [True, True, True, False]  # [0,0] only after the limit
    assert g.score == expected_score(3, on_time=False)
    assert any("over the" in w and "not searched" in w for w in g.warnings)
    assert "timed out" in g.table().splitlines()[-1]
    assert g.to_dict()["timed_out"] is True
    # the same run with a longer limit is on time
    g2 = grade(tr, time_limit=300.0)
    assert not g2.timed_out and g2.score == POINTS_AUTOGRADED


def test_timeout_and_exit_given_by_the_caller():
    tr, _ = path_through([ORIGIN, *SQUARE])
    g = grade(tr, timed_out=True)
    assert g.timed_out and g.vertices_reached == 4
    assert g.score == expected_score(4, on_time=False)
    g = grade(tr, exited=False)
    assert not g.timed_out and not g.exited
    assert g.score == expected_score(4, on_time=False)
    assert "did not exit" in g.table().splitlines()[-1]
    g = grade(tr, mission_time=TIME_LIMIT + 1)
    assert g.timed_out and g.score == expected_score(4, on_time=False)


def test_xy_file_without_time_cannot_be_checked_for_time():
    tr, _ = path_through([ORIGIN, *SQUARE], with_time=False)
    g = grade(tr)
    assert g.mission_time is None and not g.timed_out and not g.time_checked
    assert any("could not be checked" in w for w in g.warnings)
    assert all(v.time is None and v.closest_time is None for v in g.vertices)
    assert g.vertices_reached == 4
    assert "time not checked" in g.table().splitlines()[-1]
    g = grade(tr, mission_time=100.0)
    assert not g.timed_out and g.time_checked and g.warnings == ()
    assert grade(tr, mission_time=TIME_LIMIT + 10).timed_out


# --- sparse logs and the polyline ---------------------------------------------------------


def test_vertex_passed_between_two_samples_is_flagged():
    x = np.arange(0.0, 6.0, 0.35)  # ... 3.85, 4.20 ...: 0.15 m and 0.2 m from [4, 0]
    tr = Trajectory(x=x, y=np.zeros_like(x))
    g = grade(tr)
    v = g.vertices[0]
    assert not v.reached
    assert v.min_distance == pytest.approx(np.abs(x - 4.0).min())
    assert v.polyline_distance == pytest.approx(0.0, abs=1e-12)
    assert g.max_sample_gap == pytest.approx(0.35)
    assert any("0.350 m apart" in w for w in g.warnings)
    assert any(w.startswith("vertex 1 [4.00, 0.00]") for w in g.warnings)


def seg_dist(p, a, b):
    """Point-to-segment distance, written out plainly (reference for the grader)."""
    (px, py), (ax, ay), (bx, by) = p, a, b
    dx, dy = bx - ax, by - ay
    if dx == 0 and dy == 0:
        return math.hypot(px - ax, py - ay)
    u = max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy)))
    return math.hypot(px - (ax + u * dx), py - (ay + u * dy))


def reference_grade(xy, waypoints, tol):
    """The documented rule as plain loops: (index, min distance, polyline distance) a vertex."""
    n = len(xy)
    w = next((k for k in range(n) if math.dist(xy[k], xy[0]) >= tol), n)
    out = []
    for v in waypoints:
        dists = [math.dist(xy[k], v) for k in range(w, n)]
        idx = next((w + j for j, d in enumerate(dists) if d < tol), None)
        best = min(dists, default=math.inf)
        segs = [seg_dist(v, xy[k], xy[k + 1]) for k in range(w, n - 1)]
        poly = min(segs) if segs else best
        out.append((idx, best, poly))
        if idx is not None:
            w = idx + 1
    return out


def test_seed_sparse_log_warns_and_reports_the_polyline():
    tr = load_csv(SEED_SPARSE)
    assert tr.t is None
    g = grade(tr)
    gaps = np.hypot(*np.diff(tr.xy, axis=0).T)
    assert g.max_sample_gap == pytest.approx(gaps.max())
    assert g.max_sample_gap > TOLERANCE
    assert any("apart, more than" in w and "100 odometry messages" in w for w in g.warnings)
    assert any("could not be checked" in w for w in g.warnings)
    ref = reference_grade([tuple(p) for p in tr.xy], SQUARE, TOLERANCE)
    for v, (idx, best, poly) in zip(g.vertices, ref, strict=True):
        assert v.index == idx and v.reached is (idx is not None)
        assert v.min_distance == pytest.approx(best, abs=1e-12)
        assert v.polyline_distance == pytest.approx(poly, abs=1e-12)
        assert v.polyline_distance <= v.min_distance + 1e-12
    assert "polyline" in g.table()


@pytest.mark.parametrize("seed", range(30))
def test_grader_agrees_with_a_plain_reference(seed):
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(SQUARE))[: rng.integers(1, len(SQUARE) + 1)]
    corners = [ORIGIN] + [tuple(np.add(SQUARE[i], rng.normal(0, 0.08, 2))) for i in order]
    if rng.random() < 0.5:
        corners.append(tuple(rng.normal(0, 0.08, 2)))
    spacing = float(rng.choice([0.02, 0.09, 0.3]))
    tr, _ = path_through(corners, spacing=spacing, with_time=False)
    # drop some samples at random so that the spacing is uneven
    keep = np.sort(rng.choice(len(tr), size=max(2, int(len(tr) * 0.8)), replace=False))
    keep[0] = 0
    tr = Trajectory(x=tr.x[keep], y=tr.y[keep])
    g = grade(tr, mission_time=120.0)
    ref = reference_grade([tuple(p) for p in tr.xy], SQUARE, TOLERANCE)
    for v, (idx, best, poly) in zip(g.vertices, ref, strict=True):
        assert v.index == idx
        assert v.reached is (idx is not None)
        assert v.min_distance == pytest.approx(best, abs=1e-12)
        assert v.polyline_distance == pytest.approx(poly, abs=1e-12)
    n = sum(idx is not None for idx, _, _ in ref)
    assert g.vertices_reached == n
    assert g.score == expected_score(n, on_time=True)


# --- output ------------------------------------------------------------------------------


def test_to_dict_is_json_with_the_stable_names():
    g = grade(chamfered_square(0.15))
    d = json.loads(json.dumps(g.to_dict(), allow_nan=False))
    assert d["vertices_reached"] == g.vertices_reached == 3
    assert d["score"] == g.score
    assert d["timed_out"] is False
    assert len(d["vertices"]) == len(SQUARE)
    for dv, v, target in zip(d["vertices"], g.vertices, SQUARE, strict=True):
        assert dv["target"] == list(target)
        assert dv["reached"] is v.reached
        assert dv["min_distance"] == pytest.approx(v.min_distance)
        assert dv["time"] == v.time
        assert isinstance(dv["polyline_distance"], float)
    assert d["vertices"][1]["reached"] is False and d["vertices"][1]["time"] is None
    assert d["points"] == {"vertices": 3 * POINTS_PER_VERTEX, "on_time": POINTS_ON_TIME}


def test_table_has_a_row_per_vertex_the_rule_and_the_verdict():
    g = grade(chamfered_square(0.15))
    text = g.table()
    lines = text.splitlines()
    rows = [line for line in lines if line[:2].strip() in {"1", "2", "3", "4"}]
    assert len(rows) == 4
    for row, v in zip(rows, g.vertices, strict=True):
        assert f"[{v.target[0]:.2f}, {v.target[1]:.2f}]" in row
        assert ("yes" if v.reached else "NO") in row.split()
        assert f"{v.min_distance:.3f}" in row
    assert "searched only after" in text
    assert lines[-1] == (
        f"3/4 vertices, on time: {expected_score(3, True):.1f}/{POINTS_AUTOGRADED:g} points"
    )
    assert str(g) == text


def test_other_waypoints():
    tr, _ = path_through([ORIGIN, (1.0, 1.0), (2.0, 0.0)])
    g = grade(tr, waypoints=[(1.0, 1.0), (2.0, 0.0)])
    assert g.vertices_reached == 2
    assert g.max_score == 2 * POINTS_PER_VERTEX + POINTS_ON_TIME
    assert g.score == 2 * POINTS_PER_VERTEX + POINTS_ON_TIME


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"tolerance": 0.0}, "tolerance"),
        ({"tolerance": float("nan")}, "tolerance"),
        ({"time_limit": -1.0}, "time_limit"),
        ({"mission_time": -5.0}, "mission_time"),
        ({"waypoints": [1.0, 2.0]}, "waypoints"),
        ({"waypoints": [[0.0, np.nan]]}, "waypoints"),
    ],
)
def test_bad_parameters(kwargs, match):
    tr, _ = path_through([ORIGIN, (1.0, 0.0)])
    with pytest.raises(InputError, match=match):
        grade(tr, **kwargs)


def test_empty_trajectory_is_bad_input():
    with pytest.raises(InputError, match="no samples"):
        grade(Trajectory(x=[], y=[]))
    with pytest.raises(InputError, match="no samples"):
        grade(np.zeros((0, 2)))

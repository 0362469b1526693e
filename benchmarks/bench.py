"""The kit against python-control, measured side by side in one run (not a test).

    python benchmarks/bench.py [--quick] [--no-notebooks] [-o benchmarks/results.json]

What each side computes
-----------------------
* **peer**: the seed's turn-then-drive square (wrapped PD on heading, P on distance, the same
  gains and tolerances as the kit) as one python-control discrete system
  (``control.nlsys(..., dt=0.1)``, seven states: pose, the PD's memory, waypoint, phase)
  stepped by ``control.input_output_response`` over the mission's length; the robot is an
  ideal 10 Hz unicycle (exact arc steps, no wheel dynamics).
* **kit, like for like**: the same loop with the kit's own pieces (``Navigator.step`` and
  ``arc_step``), 10 Hz, the same ideal unicycle; it must give the same poses.
* **kit, default**: ``run_mission()``, the ``gazebo`` profile: 30 Hz plugin updates on the
  1 kHz grid, the wheel ramp with its stale accumulator, traction-limited pieces (up to 3 arcs an
  update), full-rate ground truth and an Odometry message at every update: about three times
  the updates of the peer's loop and more work in each. It runs compiled
  (``turtlesim2d.kernel``); ``run_mission(engine="python")``, the reference in plain Python
  that gives the same numbers, is timed too.
* **batch**: ``run_batch`` over the 100 x 100 (Kp, Kd) grid the sweep uses by default
  (Kp 0.5..20, Kd -2..8), gazebo and burger profiles, on 1 and 2 threads, as missions/s and
  per-mission cost against the peer's one mission. Half the gazebo grid times out at 240 s
  (2400 ticks each), so its missions are ~3 times longer than the peer's; hence also the
  peer's mean cost over missions drawn at random from the grid (each for its own length).
* **memory**: the peak resident memory of a process that flies the gazebo grid, less that of
  the same process flying one mission (numba allocates outside Python's tracemalloc), and the
  size of the batch's own arrays.

Timings are the best of several runs (process CPU time for the single missions, wall time for
the rest), all in this one process, one after the other.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import control as ct  # noqa: E402

import turtlesim2d  # noqa: E402
from turtlesim2d.angles import wrap_angle  # noqa: E402
from turtlesim2d.assignment import SQUARE  # noqa: E402
from turtlesim2d.batch import run_batch  # noqa: E402
from turtlesim2d.mission import DEFAULT_GAINS, Gains, Navigator, run_mission  # noqa: E402
from turtlesim2d.model import arc_step  # noqa: E402

T = 0.1
TWO_PI = 2.0 * math.pi
GAINS = DEFAULT_GAINS


def best(fn, repeat: int, clock=time.process_time):
    """Return (best time, last result) of ``repeat`` calls."""
    return interleaved({"fn": fn}, repeat, calls=1, clock=clock)["fn"]


def interleaved(fns: dict, rounds: int, calls: int = 5, clock=time.process_time) -> dict:
    """Return {name: (best time a call, last result)}, the functions taking turns.

    Each round times ``calls`` calls of each function in a row (warm, as ``timeit`` does) and
    the functions take turns round after round, so that a slow spell of the shared machine
    falls on every side alike and the ratios between them hold.
    """
    times: dict = {k: [] for k in fns}
    results: dict = {}
    for _ in range(rounds):
        for name, fn in fns.items():
            t0 = clock()
            for _ in range(calls):
                results[name] = fn()
            times[name].append((clock() - t0) / calls)
    return {k: (min(v), results[k]) for k, v in times.items()}


def wrap(a: float) -> float:  # the peer's own wrap (the kit uses turtlesim2d.wrap_angle)
    r = math.remainder(a, TWO_PI)
    return r - TWO_PI if r >= math.pi else r


# -- the two like-for-like missions ---------------------------------------------------------


def kit_unicycle(gains: Gains = GAINS, max_steps: int = 2400):
    """The seed's loop with the kit's Navigator on an ideal 10 Hz unicycle, to the stop."""
    nav = Navigator(SQUARE, gains)
    x = y = th = 0.0
    poses = []
    for _ in range(max_steps):
        if nav.phase == "done":
            break
        v, w = nav.step(x, y, wrap_angle(th))
        x, y, th = arc_step(x, y, th, v, w, T)
        poses.append((x, y, th))
    return np.array(poses)


def peer_system(gains: Gains = GAINS):
    """The same loop as a python-control discrete nonlinear system."""
    wps = [tuple(map(float, p)) for p in SQUARE]
    kp, kd, kv, vmax = gains.kp, gains.kd, gains.kv, gains.max_speed
    align, stop = gains.align_tolerance, gains.stop_tolerance

    def update(t, s, u, params):
        x, y, th, eprev, idx, phase, first = s
        idx, phase = int(idx), int(phase)
        v = w = 0.0
        if phase != 2:
            tx, ty = wps[idx]
            dx, dy = tx - x, ty - y
            dist = math.hypot(dx, dy)
            if phase == 1 and dist < stop:
                idx += 1
                phase = 2 if idx == len(wps) else 0
                first, eprev = 1.0, 0.0
            else:
                if first:
                    eprev, first = 0.0, 0.0
                e = wrap(math.atan2(dy, dx) - wrap(th))
                w = kp * e + kd * (e - eprev)
                eprev = e
                if phase == 0 and abs(e) < align:
                    phase = 1
                if phase == 1:
                    v = min(kv * dist, vmax)
        x, y, th = arc_step(x, y, th, v, w, T)
        return [x, y, th, eprev, idx, phase, first]

    return ct.nlsys(update, None, dt=T, states=7, inputs=0, outputs=7, name="square")


def peer_mission(system, steps: int):
    times = np.arange(steps + 1) * T
    return ct.input_output_response(system, times, 0, X0=[0, 0, 0, 0, 0, 0, 1])


# -- pieces of the benchmark ----------------------------------------------------------------


def single_missions(repeat: int) -> dict:
    steps = len(kit_unicycle())
    system = peer_system()
    run_mission()  # compile (or load numba's cache) before timing
    timed = interleaved(
        {
            "peer": lambda: peer_mission(system, steps),
            "kit": kit_unicycle,
            "gazebo": run_mission,
            "burger": lambda: run_mission(profile="burger"),
        },
        repeat,
    )
    (peer_time, response), (kit_time, poses) = timed["peer"], timed["kit"]
    (gz_time, gz), (bg_time, bg) = timed["gazebo"], timed["burger"]
    peer_poses = response.states[:3, 1:].T
    agree = float(np.max(np.abs(peer_poses - poses)))
    gz_py_time, gz_py = best(lambda: run_mission(engine="python"), max(2, repeat // 2))
    bg_py_time, _ = best(lambda: run_mission(engine="python", profile="burger"), 2)
    same = bool(np.array_equal(gz.trajectory.x, gz_py.trajectory.x)) and bool(
        np.array_equal(gz.trajectory.y, gz_py.trajectory.y)
    )
    return {
        "mission_steps_10hz": steps,
        "peer_python_control_s": peer_time,
        "peer_per_step_us": peer_time / steps * 1e6,
        "kit_like_for_like_s": kit_time,
        "like_for_like_ratio": peer_time / kit_time,
        "like_for_like_max_pose_difference": agree,
        "kit_default_gazebo_s": gz_time,
        "kit_default_gazebo_mission_s": gz.mission_time,
        "kit_default_gazebo_updates": len(gz.trajectory) - 1,
        "default_gazebo_ratio": peer_time / gz_time,
        "kit_burger_s": bg_time,
        "kit_burger_mission_s": bg.mission_time,
        "burger_ratio": peer_time / bg_time,
        "kit_python_reference_gazebo_s": gz_py_time,
        "python_reference_gazebo_ratio": peer_time / gz_py_time,
        "kit_python_reference_burger_s": bg_py_time,
        "compiled_equals_python_reference": same,
    }


def grid(n: int):
    return np.meshgrid(np.linspace(0.5, 20.0, n), np.linspace(-2.0, 8.0, n))


def batches(n: int, peer_mission_s: float) -> dict:
    KP, KD = grid(n)
    out = {}
    for profile, workers in (("gazebo", 1), ("gazebo", 2), ("burger", 1), ("burger", 2)):
        walls, cpus = [], []
        for _ in range(3):  # best of three: the machine is shared and noisy
            t0 = time.perf_counter()
            c0 = time.process_time()
            r = run_batch(KP, KD, profile=profile, workers=workers)
            walls.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
        wall, cpu = min(walls), min(cpus)
        per_mission = wall / KP.size
        out[f"{profile}_workers{workers}"] = {
            "missions": KP.size,
            "wall_s": wall,
            "wall_s_all_runs": walls,
            "process_cpu_s": cpu,
            "missions_per_s": KP.size / wall,
            "per_mission_us": per_mission * 1e6,
            "peer_per_mission_over_ours": peer_mission_s / per_mission,
            "mission_ticks": r.stats["mission_ticks"],
            "core_ns_per_mission_tick": wall * r.stats["workers"] / r.stats["mission_ticks"] * 1e9,
            "passed": int(r.passed.sum()),
            "timed_out": int(r.timed_out.sum()),
            "workers": r.stats["workers"],
            "state_MB": r.stats["state_bytes_estimate"] / 1e6,
        }
    return out


def peer_on_grid(n: int, sample: int, seed: int = 0) -> dict:
    """The peer's mean cost over ``sample`` missions drawn from the grid (CPU time).

    Each drawn (Kp, Kd) runs through ``input_output_response`` for its own mission's length
    (the like-for-like loop's ticks to the stop, 2400 for a time-out), as the single-mission
    comparison does for the default gains.
    """
    KP, KD = grid(n)
    rng = np.random.default_rng(seed)
    picks = rng.choice(KP.size, size=min(sample, KP.size), replace=False)
    total, steps, timeouts = 0.0, 0, 0
    for i in picks:
        g = dataclasses.replace(GAINS, kp=float(KP.flat[i]), kd=float(KD.flat[i]))
        k = len(kit_unicycle(g))
        system = peer_system(g)
        t0 = time.process_time()
        peer_mission(system, k)
        total += time.process_time() - t0
        steps += k
        timeouts += k >= 2400
    return {
        "sampled_missions": int(picks.size),
        "mean_steps": steps / picks.size,
        "timed_out_share": timeouts / picks.size,
        "peer_per_mission_s": total / picks.size,
    }


_MEMORY_PROBE = """
import resource, sys
import numpy as np
from turtlesim2d.batch import run_batch
n = int(sys.argv[1])
KP, KD = np.meshgrid(np.linspace(0.5, 20.0, n), np.linspace(-2.0, 8.0, n))
r = run_batch(KP, KD, profile="gazebo", workers=1)
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, r.passed.sum())
"""


def batch_memory(n: int) -> dict:
    def peak(k: int) -> float:
        out = subprocess.run(
            [sys.executable, "-c", _MEMORY_PROBE, str(k)],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        )
        return int(out.stdout.split()[0]) / 1e3  # kB -> MB

    base, full = peak(1), peak(n)
    return {
        "one_mission_process_max_rss_MB": base,
        "gazebo_grid_process_max_rss_MB": full,
        "gazebo_grid_extra_MB": full - base,
        "per_mission_kB": (full - base) * 1e3 / (n * n),
    }


def grade_script_in_process(repeat: int) -> dict:
    try:
        from turtlesim2d.runtime import grade_script
    except ImportError:
        return {"available": False, "note": "turtlesim2d.runtime is not available"}
    script = ROOT / "tests" / "scripts" / "correct_pd.py"
    if not script.exists():
        return {"available": False, "note": f"{script} is missing"}
    wall, result = best(lambda: grade_script(script), repeat, clock=time.perf_counter)
    return {
        "available": True,
        "script": str(script.relative_to(ROOT)),
        "wall_s": wall,
        "verdict": result.verdict,
    }


#: The last commit before graded scripts ran in a box (the simulator in their process).
BEFORE_BOX = "7a611d8"

_GRADE_TIMER = """
import hashlib, json, sys, time
sys.path.insert(0, sys.argv[1])
import turtlesim2d
assert turtlesim2d.__file__.startswith(sys.argv[1]), turtlesim2d.__file__
from turtlesim2d.runtime import grade_script
script = sys.argv[2]
grade_script(script)  # warm: numba's cache, and the warm keeper where there is one
walls = []
for _ in range(int(sys.argv[3])):
    t = time.perf_counter()
    r = grade_script(script)
    walls.append(time.perf_counter() - t)
h = hashlib.sha256()
for k in ("t", "x", "y", "theta", "v", "omega"):
    h.update(getattr(r.truth, k).tobytes())
print(json.dumps({"walls": walls, "truth": h.hexdigest(), "verdict": r.grade.verdict}))
"""


def grade_before_after(rounds: int = 4, per_round: int = 3) -> dict:
    """Grade correct_pd.py with the kit before the box and now, taking turns."""
    script = ROOT / "tests" / "scripts" / "correct_pd.py"
    tmp = Path(tempfile.mkdtemp(prefix="turtlesim2d-before-"))
    try:
        archive = subprocess.run(["git", "archive", BEFORE_BOX], cwd=ROOT, capture_output=True,
                                 check=False)
        if archive.returncode != 0:
            return {"available": False, "note": f"git archive {BEFORE_BOX} failed"}
        subprocess.run(["tar", "-x", "-C", str(tmp)], input=archive.stdout, check=True)
        sides = {"before": tmp, "after": ROOT}
        walls: dict[str, list[float]] = {k: [] for k in sides}
        seen: dict[str, set] = {k: set() for k in sides}
        for _ in range(rounds):
            for name, root in sides.items():
                out = subprocess.run(
                    [sys.executable, "-c", _GRADE_TIMER, str(root), str(script), str(per_round)],
                    capture_output=True, text=True, check=True,
                )
                got = json.loads(out.stdout)
                walls[name] += got["walls"]
                seen[name].add((got["truth"], got["verdict"]))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    stats = {k: {"min_s": min(v), "median_s": float(np.median(v)), "n": len(v)}
             for k, v in walls.items()}
    return {
        "available": True,
        "before_commit": BEFORE_BOX,
        **stats,
        "same_result": len(seen["before"] | seen["after"]) == 1,
        "verdict": next(iter(seen["after"]))[1],
    }


def notebook_suite() -> dict:
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "notebooks/"]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    tail = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else proc.stderr[-300:]
    return {
        "command": " ".join(["python", *cmd[1:]]),
        "wall_s": wall,
        "returncode": proc.returncode,
        "summary": tail,
        "notebooks": sorted(p.name for p in (ROOT / "notebooks").glob("*.ipynb")),
    }


# -- report ---------------------------------------------------------------------------------


def against_goals(s: dict, b: dict, n: int) -> dict:
    """The issue's three speed goals, each with its measured figure and whether it is met."""
    two = b["gazebo_workers2"]
    ratio = s["default_gazebo_ratio"]
    share = two["peer_per_mission_over_ours"]
    lines = [
        f"one mission >= 10x the peer: {ratio:.1f}x (default gazebo run_mission) -> "
        + ("met" if ratio >= 10 else "missed"),
        f"per-mission cost on 2 threads <= 1/500 of the peer's: 1/{share:.0f} of its one "
        f"mission, 1/{two['peer_on_grid_per_mission_over_ours']:.0f} of its grid mission -> "
        + ("met" if share >= 500 else "missed")
        + f" (1/500 of this peer's one mission is "
        f"{s['peer_python_control_s'] / 500 * 1e6:.0f} us)",
    ]
    if n == 100:
        lines.append(
            f"100 x 100 grid about 1.5 s on 2 threads: {two['wall_s']:.2f} s best of 3 "
            f"(runs {', '.join(f'{t:.2f}' for t in two['wall_s_all_runs'])}) -> "
            + ("met" if two["wall_s"] <= 1.5 else "missed")
        )
    return {
        "single_ratio": ratio,
        "grid_share_of_peer": 1.0 / share,
        "grid_wall_s_2_threads": two["wall_s"] if n == 100 else None,
        "lines": lines,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a 30 x 30 grid, fewer repeats")
    parser.add_argument("--no-notebooks", action="store_true", help="skip the nbval run")
    parser.add_argument("-o", "--output", default=str(ROOT / "benchmarks" / "results.json"))
    args = parser.parse_args(argv)
    n = 30 if args.quick else 100
    repeat = 3 if args.quick else 7

    results: dict = {
        "machine": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "control": ct.__version__,
            "turtlesim2d": turtlesim2d.__version__,
            "cpus": os.cpu_count(),
            "load_average_start": os.getloadavg(),
        },
        "grid": n,
    }
    print(
        f"turtlesim2d benchmark, {time.strftime('%Y-%m-%d %H:%M')}, {os.cpu_count()} CPUs, "
        f"load {os.getloadavg()[0]:.2f}"
    )

    s = single_missions(repeat)
    results["single_mission"] = s
    print(
        f"\n1. One square mission (CPU time a call, best of {repeat} rounds of 5 calls; the four"
        " take turns)"
    )
    print(
        f"   peer: python-control nlsys(dt=0.1) + input_output_response, "
        f"{s['mission_steps_10hz']} steps: {s['peer_python_control_s'] * 1e3:8.2f} ms "
        f"({s['peer_per_step_us']:.1f} us a step)"
    )
    print(
        f"   kit, like for like (Navigator + arc_step, 10 Hz unicycle): "
        f"{s['kit_like_for_like_s'] * 1e3:8.2f} ms   ratio {s['like_for_like_ratio']:5.1f}x"
        f"   (poses agree to {s['like_for_like_max_pose_difference']:.1e})"
    )
    print(
        f"   kit, default run_mission() gazebo ({s['kit_default_gazebo_updates']} 30 Hz updates,"
        f" {s['kit_default_gazebo_mission_s']:.1f} s): {s['kit_default_gazebo_s'] * 1e3:8.2f} ms"
        f"   ratio {s['default_gazebo_ratio']:5.1f}x"
    )
    print(
        f"   kit, run_mission(profile='burger') ({s['kit_burger_mission_s']:.1f} s simulated): "
        f"{s['kit_burger_s'] * 1e3:8.2f} ms   ratio {s['burger_ratio']:5.1f}x"
    )
    print(
        f"   (the same in plain Python, engine='python': gazebo "
        f"{s['kit_python_reference_gazebo_s'] * 1e3:.2f} ms, ratio "
        f"{s['python_reference_gazebo_ratio']:.1f}x; burger "
        f"{s['kit_python_reference_burger_s'] * 1e3:.2f} ms; compiled == python: "
        f"{s['compiled_equals_python_reference']})"
    )

    b = batches(n, s["peer_python_control_s"])
    results["batch"] = b
    pg = peer_on_grid(n, 12 if args.quick else 40)
    results["peer_on_grid"] = pg
    for r in b.values():
        r["peer_on_grid_per_mission_over_ours"] = pg["peer_per_mission_s"] / (
            r["per_mission_us"] * 1e-6
        )
    print(f"\n2. The {n} x {n} (Kp, Kd) grid, run_batch (wall time, best of 3)")
    for key, r in b.items():
        print(
            f"   {key:16s} {r['wall_s']:6.2f} s  {r['missions_per_s']:8.0f} missions/s  "
            f"{r['per_mission_us']:7.1f} us a mission = 1/{r['peer_per_mission_over_ours']:.0f}"
            f" of the peer's one mission, 1/{r['peer_on_grid_per_mission_over_ours']:.0f} of its"
            f" grid mission; {r['core_ns_per_mission_tick']:.0f} core-ns a mission-tick; "
            f"{r['passed']} pass, {r['timed_out']} time out"
        )
    print(
        f"   (the peer on {pg['sampled_missions']} missions drawn from the grid: "
        f"{pg['peer_per_mission_s'] * 1e3:.1f} ms a mission, {pg['mean_steps']:.0f} steps on "
        f"average, {pg['timed_out_share']:.0%} time out on its ideal unicycle)"
    )

    mem = batch_memory(n)
    results["memory"] = mem
    print(
        f"\n3. Memory of the gazebo grid (max RSS of a process, one thread): "
        f"{mem['gazebo_grid_process_max_rss_MB']:.0f} MB, "
        f"{mem['gazebo_grid_extra_MB']:.1f} MB more than for one mission "
        f"({mem['per_mission_kB']:.2f} kB a mission); the batch's own arrays (results, "
        f"per-thread sample buffers): {b['gazebo_workers1']['state_MB']:.1f} MB"
    )

    g = grade_script_in_process(3)
    results["grade_script"] = g
    if g["available"]:
        print(
            f"\n4. Grading {g['script']} in-process (turtlesim2d.runtime.grade_script): "
            f"{g['wall_s']:.2f} s wall; {g['verdict']}"
        )
    else:
        print(f"\n4. Grading a script in-process: not available ({g['note']})")
    ba = grade_before_after()
    results["grade_before_after_box"] = ba
    if ba["available"]:
        b4, now = ba["before"], ba["after"]
        print(
            f"   before the box ({ba['before_commit']}, the simulator in the script's process) "
            f"and now, taking turns, {now['n']} grades each: min {b4['min_s']:.3f} s -> "
            f"{now['min_s']:.3f} s, median {b4['median_s']:.3f} s -> {now['median_s']:.3f} s "
            f"(now/before {now['median_s'] / b4['median_s']:.2f}); same ground truth and "
            f"verdict: {ba['same_result']}"
        )
    else:
        print(f"   before/after the box: not available ({ba['note']})")

    if args.no_notebooks:
        results["notebooks"] = {"skipped": True}
        print("\n5. Notebook suite under nbval: skipped (--no-notebooks)")
    else:
        nb = notebook_suite()
        results["notebooks"] = nb
        print(
            f"\n5. Notebook suite under nbval ({len(nb['notebooks'])} notebooks, "
            f"`{nb['command']}`): {nb['wall_s']:.1f} s wall, exit {nb['returncode']}: "
            f"{nb['summary']}"
        )

    goals = against_goals(s, b, n)
    results["goals"] = goals
    print("\n6. Against the goals of issue 5")
    for line in goals["lines"]:
        print(f"   {line}")

    results["machine"]["load_average_end"] = os.getloadavg()
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2, allow_nan=False) + "\n")
    print(f"\nwrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Grade under Gradescope's default limits (768 MB of memory, half a vCPU) and print figures.

    sudo .venv/bin/python benchmarks/gradescope_limits.py [--runs 3]

Not a test. It builds the autograder zip, lays out a folder like /autograder with the
correct solution submitted, and runs the zip's run_autograder inside a cgroup (v1 or v2)
limited to 768 MB and to 50 ms of CPU every 100 ms, then prints the wall time of each run,
the peak memory of the cgroup and the score; and the same without limits, for comparison.
Needs root (to make the cgroup); it says so and exits 2 otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from turtlesim2d import autograder as ag  # noqa: E402

MEMORY = 768 * 1024 * 1024
QUOTA_US, PERIOD_US = 50_000, 100_000
V1 = Path("/sys/fs/cgroup")


def make_cgroup(name: str) -> tuple[list[Path], Path]:
    """Make the cgroup; return the files to write a pid into, and the peak-memory file."""
    v2 = (V1 / "cgroup.controllers").exists()
    if v2:
        group = V1 / name
        group.mkdir(exist_ok=True)
        (group / "memory.max").write_text(str(MEMORY))
        (group / "cpu.max").write_text(f"{QUOTA_US} {PERIOD_US}")
        return [group / "cgroup.procs"], group / "memory.peak"
    mem, cpu = V1 / "memory" / name, V1 / "cpu" / name
    for g in (mem, cpu):
        g.mkdir(exist_ok=True)
    (mem / "memory.limit_in_bytes").write_text(str(MEMORY))
    (mem / "memory.max_usage_in_bytes").write_text("0")
    (cpu / "cpu.cfs_period_us").write_text(str(PERIOD_US))
    (cpu / "cpu.cfs_quota_us").write_text(str(QUOTA_US))
    return [mem / "cgroup.procs", cpu / "cgroup.procs"], mem / "memory.max_usage_in_bytes"


def layout(tmp: Path) -> Path:
    zip_path = tmp / "autograder.zip"
    ag.build(zip_path)
    root = tmp / "autograder"
    (root / "source").mkdir(parents=True)
    with zipfile.ZipFile(zip_path) as z:
        z.extractall(root / "source")
    for name in ("run_autograder", "setup.sh"):
        os.chmod(root / "source" / name, 0o755)
    (root / "submission").mkdir()
    shutil.copyfile(ROOT / "tests" / "scripts" / "correct_pd.py",
                    root / "submission" / "closed_loop.py")
    return root


def one_run(root: Path, procs: list[Path] | None) -> tuple[float, dict]:
    env = {**os.environ, "AUTOGRADER_ROOT": str(root), "TURTLESIM2D_PYTHON": sys.executable}
    enter = "".join(f"echo $$ > {p}; " for p in procs or [])
    t0 = time.perf_counter()
    subprocess.run(["sh", "-c", f"{enter}exec {root / 'source' / 'run_autograder'}"], env=env,
                   check=True, capture_output=True)
    wall = time.perf_counter() - t0
    return wall, json.loads((root / "results" / "results.json").read_text())


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=3)
    args = p.parse_args()
    if os.geteuid() != 0:
        print("gradescope_limits: needs root, to make a cgroup (sudo ...)", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="turtlesim2d-gs-") as tmp:
        root = layout(Path(tmp))
        free = [one_run(root, None)[0] for _ in range(args.runs)]
        procs, peak = make_cgroup(f"turtlesim2d-gs-{os.getpid()}")
        limited, data = [], {}
        for _ in range(args.runs):
            wall, data = one_run(root, procs)
            limited.append(wall)
        peak_mb = int(peak.read_text()) / 2**20 if peak.exists() else float("nan")
        for g in {f.parent for f in procs}:
            try:
                g.rmdir()
            except OSError:
                pass
    tests = {t["name"]: t for t in data["tests"]}
    print("One Gradescope grade of tests/scripts/correct_pd.py (the zip's run_autograder: the "
          "grade, the closed-loop check, 12 robustness variants)")
    print(f"  no limits:                  {', '.join(f'{w:.1f}' for w in free)} s wall")
    print(f"  768 MB, half a vCPU:        {', '.join(f'{w:.1f}' for w in limited)} s wall; "
          f"peak memory of the cgroup {peak_mb:.0f} MB; score {data['score']:g}")
    print(f"  ({len(tests)} tests; Gradescope's default timeout is 600 s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

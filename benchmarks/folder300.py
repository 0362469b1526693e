"""Grade a folder of 300 submissions (copies of ten fixtures) on 1 and 2 workers; print times.

    .venv/bin/python benchmarks/folder300.py

Not a test: the issue's "300 nominal grades in under 60 s on this 2-core machine".
"""

import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from turtlesim2d.runtime import grade_folder  # noqa: E402

FIXTURES = ("correct_pd", "seed_sample", "crash_halfway", "import_fails", "python2_only",
            "nonzero_last", "robust_fast_late_brake", "robust_slow_margin", "turtlebot2_topics",
            "open_loop_timed")


def main() -> int:
    with tempfile.TemporaryDirectory(prefix="turtlesim2d-300-") as tmp:
        folder = Path(tmp)
        for i in range(300):
            sub = folder / f"submission_{i:03d}"
            sub.mkdir()
            shutil.copyfile(ROOT / "tests" / "scripts" / f"{FIXTURES[i % 10]}.py",
                            sub / "closed_loop.py")
        grade_folder(folder / "submission_000")  # warm: the warm keeper, numba's cache
        for workers in (1, 2):
            t0 = time.perf_counter()
            results = grade_folder(folder, workers=workers)
            wall = time.perf_counter() - t0
            points = sum(r.grade.score for r in results)
            print(f"{len(results)} submissions on {workers} worker(s): {wall:.1f} s wall "
                  f"({wall / len(results) * 1000:.0f} ms a submission), {points:g} points in all")
    return 0


if __name__ == "__main__":
    sys.exit(main())

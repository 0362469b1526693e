"""In-process against --ros on every fixture script: per-vertex differences, printed.

Not a test (tests/test_runtime_ros.py asserts the same within 1 mm and 0.1 s on the fixtures
that sleep); this prints the figures: ``.venv/bin/python benchmarks/modes_agree.py``.
"""

import math
import sys
import time
from pathlib import Path

from turtlesim2d.runtime import grade_script
from turtlesim2d.runtime.ros import ros_problem

SCRIPTS = Path(__file__).resolve().parents[1] / "tests" / "scripts"


def cell(a, b):
    if not (math.isfinite(a.min_distance) and math.isfinite(b.min_distance)):
        return f"{'-':>17}"
    dd = abs(a.min_distance - b.min_distance) * 1000
    if a.time is None or b.time is None:
        dt = "-" if a.time is None and b.time is None else "one only"
    else:
        dt = f"{abs(a.time - b.time):.3f}"
    return f"{dd:8.3f} mm {dt:>5} s"


def main(names):
    problem = ros_problem()
    if problem:
        print(problem)
        return 2
    names = names or sorted(p.stem for p in SCRIPTS.glob("*.py"))
    head = f"{'fixture':<24}{'status (both)':<16}{'time in-proc / ros (s)':<24}"
    head += "".join(f"{'v' + str(k) + ' |d dist|, |d t|':>19}" for k in range(1, 5))
    print(head)
    print("-" * len(head))
    for name in names:
        t0 = time.monotonic()
        a = grade_script(SCRIPTS / f"{name}.py")
        b = grade_script(SCRIPTS / f"{name}.py", ros=True)
        status = a.status if a.status == b.status else f"{a.status}/{b.status}"
        times = f"{a.mission_time:.3f} / {b.mission_time:.3f}"
        cells = "".join(f"{cell(x, y):>19}" for x, y in zip(a.grade.vertices, b.grade.vertices,
                                                           strict=True))
        print(f"{name:<24}{status:<16}{times:<24}{cells}   ({time.monotonic() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

"""The benchmark compares like with like: its python-control peer flies the kit's own loop.

(No timing here: speed is measured by ``benchmarks/bench.py``, which prints its figures.)
"""

import dataclasses
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from turtlesim2d.mission import DEFAULT_GAINS

pytest.importorskip("control")

_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench.py"
_SPEC = importlib.util.spec_from_file_location("bench", _PATH)
bench = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(bench)


@pytest.mark.parametrize(
    ("kp", "kd"),
    [(DEFAULT_GAINS.kp, DEFAULT_GAINS.kd), (3.0, 0.5), (12.0, -1.0), (0.8, 6.0)],
)
def test_peer_flies_the_kits_loop(kp, kd):
    # the same poses from python-control's input_output_response as from the kit's
    # Navigator + arc_step, tick for tick, to the stop (or the 240 s limit)
    gains = dataclasses.replace(DEFAULT_GAINS, kp=kp, kd=kd)
    poses = bench.kit_unicycle(gains)
    response = bench.peer_mission(bench.peer_system(gains), len(poses))
    np.testing.assert_array_equal(response.states[:3, 1:].T, poses)


def test_grid_sample_of_the_peer_is_reproducible():
    a = bench.peer_on_grid(5, 3, seed=1)
    b = bench.peer_on_grid(5, 3, seed=1)
    assert a["sampled_missions"] == 3
    assert a["mean_steps"] == b["mean_steps"]  # the same missions drawn
    assert 0 < a["mean_steps"] <= 2400

"""Many square missions at once: :func:`~turtlesim2d.mission.run_mission` for arrays of gains.

:func:`run_batch` flies the same mission for N gain sets (and, with :class:`~turtlesim2d.faults.
Faults`, N noise seeds) and grades each run, with the semantics of :mod:`turtlesim2d.mission`
and :mod:`turtlesim2d.model`:

* the 10 Hz turn-then-drive navigator (wrapped heading PD, P on distance capped at
  ``max_speed``, ``align_tolerance``, ``stop_tolerance``, the stop at the end, the 240 s limit);
* the robot: the 30 Hz plugin updates on the 1 kHz physics grid, both profiles and every
  :class:`~turtlesim2d.model.Profile` option (``wheel_rule``, ``traction_limit``,
  ``command_latency``, ...);
* the faults that act on the robot or its odometry, as :class:`~turtlesim2d.faults.FaultyBurger`
  applies them: odometry noise and dropped messages (the same per-seed streams), the wheels'
  ground-speed scale and a slip episode. (Command and odometry *latency* are not batched: use
  ``run_mission(robot=FaultyBurger(...))`` for those.)

For each mission it returns what :class:`~turtlesim2d.mission.MissionResult` holds about the
outcome (when and how close each waypoint was reached, mission time, timed out, stopped) and
what :func:`~turtlesim2d.grading.grade` says of the full-rate ground truth (vertices reached in
order, closest approach per vertex, score), without keeping any trajectory.

How close to :func:`run_mission`
--------------------------------
Identical. Each mission is flown by :mod:`turtlesim2d.kernel`, the compiled transcription of
the model, the navigator and the grader, which repeats their floating-point operations in
their order (the tests compare every field value for value with ``run_mission`` and
``grade``, on random gains under both profiles, with faults, and on awkward waypoint lists).
Chaotic, unstable gains included: the batch is the single mission, not an approximation.

Cost
----
The missions run in parallel on numba's threads (``workers``, all cores by default), each
thread flying its share one after another: a finished mission stops costing time at once.
Memory is the per-mission results and, per thread, one run's samples (3 x 7200 floats, 170 kB
for 240 s); with noise or drops add each mission's random numbers (7200 x 4 values, about
200 kB a mission) for the 256 missions of a group at a time.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from turtlesim2d.assignment import (
    CONTROL_RATE,
    POINTS_ON_TIME,
    POINTS_PER_VERTEX,
    SQUARE,
    TIME_LIMIT,
    TOLERANCE,
)
from turtlesim2d.errors import InputError
from turtlesim2d.faults import Faults
from turtlesim2d.mission import DEFAULT_GAINS, STOPPED_SPEED, Gains, validate_waypoints
from turtlesim2d.model import BURGER, NS_PER_S, Geometry, Profile, get_profile

__all__ = ["BatchResult", "run_batch"]

#: Missions a call of the compiled batch flies (the progress bar moves between calls; with
#: noise or drops, each group's random numbers are drawn before it flies).
GROUP = 256
#: Without random numbers the missions go in this many calls (the bar moves between them).
_PARTS = 10


# ---------------------------------------------------------------------------------------------
# Result
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class BatchResult:
    """The outcome of :func:`run_batch`: one row per mission.

    Attributes
    ----------
    kp, kd, kv, max_speed : numpy.ndarray
        The gains of each mission, shape (N,).
    seed : numpy.ndarray or None
        The fault seed of each mission (None without faults).
    waypoints : tuple of (float, float)
        The waypoints, in order.
    profile : Profile
        The robot profile.
    faults : Faults or None
        The faults (their ``seed`` is replaced by each mission's ``seed``).
    mission_time : numpy.ndarray
        Simulated time at the end of each run (s), as ``MissionResult.mission_time``.
    timed_out, stopped : numpy.ndarray of bool
        As ``MissionResult.timed_out`` and ``MissionResult.stopped``.
    visit_time : numpy.ndarray
        Shape (N, M): when the navigator reached each waypoint (s), NaN if it did not
        (``WaypointVisit.time``).
    visit_distance : numpy.ndarray
        Shape (N, M): true distance at that moment (m), or the closest approach of the whole
        run if the waypoint was not reached (``WaypointVisit.distance``).
    vertex_reached : numpy.ndarray of bool
        Shape (N, M): the grader's verdict per vertex (in order, 0.1 m, the start is no visit).
    vertex_distance : numpy.ndarray
        Shape (N, M): the grader's closest approach in each vertex's search window (m), inf for
        an empty window (``VertexResult.min_distance``).
    vertex_time : numpy.ndarray
        Shape (N, M): when the grader counted each vertex (s), NaN if not.
    tolerance : float
        The grader's tolerance (m).
    stats : dict
        Wall time, mission-ticks simulated, workers and memory of the run.
    """

    kp: np.ndarray
    kd: np.ndarray
    kv: np.ndarray
    max_speed: np.ndarray
    seed: np.ndarray | None
    waypoints: tuple[tuple[float, float], ...]
    profile: Profile
    faults: Faults | tuple[Faults, ...] | None
    mission_time: np.ndarray
    timed_out: np.ndarray
    stopped: np.ndarray
    visit_time: np.ndarray
    visit_distance: np.ndarray
    vertex_reached: np.ndarray
    vertex_distance: np.ndarray
    vertex_time: np.ndarray
    tolerance: float = TOLERANCE
    stats: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.kp.shape[0])

    @property
    def vertices_reached(self) -> np.ndarray:
        """Vertices the grader counted, per mission (``Grade.vertices_reached``)."""
        return self.vertex_reached.sum(axis=1)

    @property
    def on_time(self) -> np.ndarray:
        """True where the mission finished by itself within the time limit."""
        return ~self.timed_out

    @property
    def score(self) -> np.ndarray:
        """Autograded points per mission (``Grade.score``: 12.5 a vertex + 10 on time)."""
        return self.vertices_reached * POINTS_PER_VERTEX + np.where(
            self.on_time, POINTS_ON_TIME, 0.0
        )

    @property
    def max_score(self) -> float:
        """Points available (60 for the square)."""
        return len(self.waypoints) * POINTS_PER_VERTEX + POINTS_ON_TIME

    @property
    def worst_error(self) -> np.ndarray:
        """The largest of the grader's closest approaches over the vertices, per mission (m)."""
        return self.vertex_distance.max(axis=1)

    @property
    def passed(self) -> np.ndarray:
        """True where every vertex counted and the mission ended on time."""
        return self.vertex_reached.all(axis=1) & self.on_time

    def row(self, i: int) -> dict[str, Any]:
        """Return mission ``i`` as a JSON-ready dict.

        Parameters
        ----------
        i : int
            Mission index.

        Returns
        -------
        dict
            Gains, time, flags, visits and the grader's per-vertex results.
        """
        i = int(i)

        def f(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        return {
            "kp": float(self.kp[i]),
            "kd": float(self.kd[i]),
            "kv": float(self.kv[i]),
            "max_speed": float(self.max_speed[i]),
            "seed": None if self.seed is None else int(self.seed[i]),
            "mission_time": float(self.mission_time[i]),
            "timed_out": bool(self.timed_out[i]),
            "stopped": bool(self.stopped[i]),
            "visits": [
                {"time": f(t), "distance": f(d)}
                for t, d in zip(self.visit_time[i], self.visit_distance[i], strict=True)
            ],
            "vertices": [
                {"reached": bool(r), "min_distance": f(d), "time": f(t)}
                for r, d, t in zip(
                    self.vertex_reached[i],
                    self.vertex_distance[i],
                    self.vertex_time[i],
                    strict=True,
                )
            ],
            "vertices_reached": int(self.vertices_reached[i]),
            "score": float(self.score[i]),
        }


# ---------------------------------------------------------------------------------------------
# Public entry point
# ---------------------------------------------------------------------------------------------


def _gain_array(name: str, value: ArrayLike) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number or an array of numbers, not {value!r}") from None
    if arr.size and not np.all(np.isfinite(arr)):
        bad = arr.ravel()[~np.isfinite(arr.ravel())][0]
        raise InputError(f"{name} must be finite everywhere, found {bad}")
    return arr


def _fault_list(faults: object) -> list[Faults] | None:
    """Check ``faults`` (None, a Faults, or one per mission) and return them as a list."""
    if faults is None:
        return None
    items = [faults] if isinstance(faults, Faults) else None
    if items is None:
        try:
            items = list(faults)  # type: ignore[call-overload]
        except TypeError:
            raise InputError(
                f"faults must be a turtlesim2d.faults.Faults or a list of them, not {faults!r}"
            ) from None
    for f in items:
        if not isinstance(f, Faults):
            raise InputError(
                f"faults must be a turtlesim2d.faults.Faults or a list of them, not {f!r}"
            )
        if (
            f.command_latency
            or f.command_latency_ticks
            or f.odometry_latency
            or (f.odometry_latency_ticks)
            or f.has_bias
        ):
            raise InputError(
                "run_batch does not vectorise command or odometry latency, nor an odometry "
                "bias: run those missions with run_mission(robot=FaultyBurger(profile, "
                "faults=...))"
            )
    if not items:
        raise InputError("faults is an empty list: give one Faults or one per mission")
    episodes = {f.slip if f.slip is not None and f.slip.duration > 0 else None for f in items}
    if len(episodes) > 1:
        raise InputError(
            "every mission of a batch must have the same slip episode (or none); run "
            "different episodes as separate batches"
        )
    return items


def run_batch(
    kp: ArrayLike,
    kd: ArrayLike,
    *,
    kv: ArrayLike = DEFAULT_GAINS.kv,
    max_speed: ArrayLike = DEFAULT_GAINS.max_speed,
    waypoints: Sequence[tuple[float, float]] = SQUARE,
    profile: str | Profile = "gazebo",
    dt: float = 1.0 / CONTROL_RATE,
    time_limit: float = TIME_LIMIT,
    faults: Faults | Sequence[Faults] | None = None,
    seeds: ArrayLike | None = None,
    align_tolerance: float = DEFAULT_GAINS.align_tolerance,
    stop_tolerance: float = DEFAULT_GAINS.stop_tolerance,
    tolerance: float = TOLERANCE,
    geometry: Geometry = BURGER,
    workers: int | None = None,
    progress: bool | Callable[[int], None] = False,
    **profile_options: object,
) -> BatchResult:
    """Fly the waypoint mission for many gain sets (and fault seeds) at once.

    Parameters
    ----------
    kp, kd : array_like
        Heading PD gains, broadcast against each other and ``kv``, ``max_speed``, ``seeds``;
        the result has one row per element of the broadcast shape (flattened, C order).
    kv : array_like, optional
        Distance P gain(s) (m/s per m).
    max_speed : array_like, optional
        Cap(s) on the forward speed command (m/s).
    waypoints : sequence of (x, y), optional
        Waypoints (m); the assignment's square by default.
    profile : str or Profile, optional
        ``"gazebo"`` (default) or ``"burger"``, or a :class:`~turtlesim2d.model.Profile`.
    dt : float, optional
        Control period (s).
    time_limit : float, optional
        Simulated time after which a run is ended (s).
    faults : Faults or sequence of Faults, optional
        Noise, drops and slip for every mission, or one :class:`~turtlesim2d.faults.Faults`
        per mission (then they may differ in noise, wheel scale, drop probability and seed,
        but must share one slip episode). Latency is not batched.
    seeds : array_like of int, optional
        Fault seed of each mission, broadcast with the gains (default: each Faults' seed).
    align_tolerance, stop_tolerance : float, optional
        The navigator's thresholds (rad, m).
    tolerance : float, optional
        The grader's tolerance (m).
    geometry : Geometry, optional
        Wheel geometry and limits.
    workers : int, optional
        Threads to fly the missions on (default: all of numba's, one per core).
    progress : bool or callable, optional
        True shows a tqdm bar (missions done); a callable receives increments of missions done.
    **profile_options
        Profile options to change (see :func:`~turtlesim2d.model.get_profile`).

    Returns
    -------
    BatchResult
        One row per mission.

    Raises
    ------
    InputError
        For non-finite gains, bad waypoints, profile, faults with latency, or tolerances.

    Examples
    --------
    >>> r = run_batch([2.0, 25.0], 0.5, profile="burger")
    >>> r.vertices_reached.tolist(), r.timed_out.tolist()
    ([4, 4], [False, False])
    """
    import numba

    from turtlesim2d import kernel

    t_start = time.perf_counter()
    prof = get_profile(profile, **profile_options)
    wp = np.array(validate_waypoints(waypoints), dtype=float)
    if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
        raise InputError(f"dt must be a positive number of seconds, not {dt!r}")
    if not (isinstance(time_limit, int | float) and math.isfinite(time_limit) and time_limit > 0):
        raise InputError(f"time_limit must be a positive number of seconds, not {time_limit!r}")
    Gains(align_tolerance=align_tolerance, stop_tolerance=stop_tolerance)  # validates
    if not (isinstance(tolerance, int | float) and math.isfinite(tolerance) and tolerance > 0):
        raise InputError(f"tolerance must be a positive number of metres, not {tolerance!r}")
    cores = numba.config.NUMBA_NUM_THREADS
    if workers is None:
        workers = cores
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"workers must be a whole number >= 1, not {workers!r}")
    workers = min(workers, cores)
    fault_list = _fault_list(faults)
    arrays = [
        _gain_array(n, a) for n, a in (("kp", kp), ("kd", kd), ("kv", kv), ("max_speed", max_speed))
    ]
    seed_arr = None
    if seeds is not None:
        seed_arr = np.asarray(seeds)
        if seed_arr.size and (
            not np.issubdtype(seed_arr.dtype, np.integer) or (seed_arr < 0).any()
        ):
            raise InputError("seeds must be whole numbers >= 0")
        arrays.append(seed_arr)
    if fault_list is not None and len(fault_list) > 1:
        arrays.append(np.zeros(len(fault_list)))  # one mission per Faults
    try:
        shaped = np.broadcast_arrays(*arrays)
    except ValueError:
        shapes = ", ".join(str(np.shape(a)) for a in arrays)
        raise InputError(
            f"kp, kd, kv, max_speed (and seeds, faults) must broadcast to one shape, got {shapes}"
        ) from None
    flat = [np.ascontiguousarray(a).ravel() for a in shaped]
    kp_f, kd_f, kv_f, vmax_f = (a.astype(float) for a in flat[:4])
    if np.any(vmax_f <= 0):
        raise InputError("max_speed must be positive")
    n = kp_f.shape[0]
    if fault_list is not None and len(fault_list) not in (1, n):
        raise InputError(
            f"give one Faults or one per mission: got {len(fault_list)} for {n} missions"
        )
    # each mission's faults, with its seed
    per_mission: list[Faults] | None = None
    seeds_f: np.ndarray | None = None
    if fault_list is not None:
        items = fault_list * n if len(fault_list) == 1 else fault_list
        if seed_arr is not None:
            seeds_f = flat[4].astype(np.int64)
            items = [f.with_seed(int(sd)) for f, sd in zip(items, seeds_f, strict=True)]
        else:
            seeds_f = np.array([f.seed for f in items], dtype=np.int64)
        per_mission = items
    elif seed_arr is not None:
        seeds_f = flat[4].astype(np.int64)

    fcfg, icfg = kernel.configure(
        prof,
        geometry,
        dt=float(dt),
        time_limit=float(time_limit),
        align_tolerance=float(align_tolerance),
        stop_tolerance=float(stop_tolerance),
        stopped_speed=STOPPED_SPEED,
        tolerance=float(tolerance),
        faults=None if per_mission is None else per_mission[0],
    )
    clock = kernel.schedule(fcfg, icfg)
    size, _, rows = kernel.buffer_sizes(icfg)
    M = wp.shape[0]
    # per mission: gains, wheel scales, and whether slip, noise, drops act
    table = np.zeros((n, 9))
    table[:, 0], table[:, 1], table[:, 2], table[:, 3] = kp_f, kd_f, kv_f, vmax_f
    table[:, 4:6] = 1.0
    if per_mission is not None:
        table[:, 4:6] = [f.wheel_scale for f in per_mission]
        table[:, 6] = [f.has_slip for f in per_mission]
        table[:, 7] = [f.has_noise for f in per_mission]
        table[:, 8] = [f.drop_probability > 0 for f in per_mission]
    random = bool(table[:, 7].any() or table[:, 8].any())
    results = np.zeros((n, 5), dtype=np.int64)
    visits = np.empty((n, 2, M))
    grades = np.empty((n, 3, M))
    wx, wy = np.ascontiguousarray(wp[:, 0]), np.ascontiguousarray(wp[:, 1])
    no_noise = np.zeros((GROUP, 0, 3))
    no_drops = np.zeros((GROUP, 0), dtype=np.bool_)

    bar = None
    callback: Callable[[int], None] | None = None
    if progress is True:
        from tqdm.auto import tqdm

        bar = tqdm(total=n, unit="mission", desc="missions", leave=False)
        callback = bar.update
    elif callable(progress):
        callback = progress
    previous_threads = numba.get_num_threads()
    numba.set_num_threads(workers)
    try:
        # groups big enough to keep the threads busy, small enough for the bar to move
        step = GROUP if random else max(GROUP, -(-n // _PARTS))
        for a in range(0, n, step):
            b = min(n, a + step)
            if random:
                assert per_mission is not None
                drawn = [kernel.streams(f, rows) for f in per_mission[a:b]]
                noise = np.zeros((b - a, rows if table[a:b, 7].any() else 0, 3))
                drop = np.zeros((b - a, rows if table[a:b, 8].any() else 0), dtype=np.bool_)
                for j, (nz, dr) in enumerate(drawn):
                    if nz.shape[0]:
                        noise[j] = nz
                    if dr.shape[0]:
                        drop[j] = dr
            else:
                noise, drop = no_noise[: b - a], no_drops[: b - a]
            kernel.fly_batch(
                table[a:b],
                wx,
                wy,
                fcfg,
                icfg,
                clock,
                noise,
                drop,
                size,
                results[a:b],
                visits[a:b],
                grades[a:b],
            )
            if callback is not None:
                callback(b - a)
    finally:
        numba.set_num_threads(previous_threads)
        if bar is not None:
            bar.close()
    bad = np.flatnonzero(results[:, 0] != kernel.OK)
    if bad.size:  # a non-finite command or angle: the reference raises its error
        i = int(bad[0])
        from turtlesim2d.faults import FaultyBurger
        from turtlesim2d.mission import run_mission

        robot = None
        if per_mission is not None:
            robot = FaultyBurger(prof, faults=per_mission[i], geometry=geometry)
        run_mission(
            [tuple(w) for w in wp],
            kp=kp_f[i],
            kd=kd_f[i],
            kv=kv_f[i],
            max_speed=vmax_f[i],
            profile=prof,
            dt=dt,
            time_limit=time_limit,
            robot=robot,
            engine="python",
        )
        raise InputError(f"mission {i} could not be flown (status {int(results[i, 0])})")
    end_ns = results[:, 1]
    wall = time.perf_counter() - t_start
    stats = {
        "missions": n,
        "wall_time_s": wall,
        "missions_per_s": n / wall if wall > 0 else math.inf,
        "mission_ticks": int(results[:, 4].sum()),
        "workers": workers,
        # inputs and results (9 + 5 columns, 2 + 3 + 4 values a waypoint), one run's samples
        # and boxes per running thread, one group's random numbers
        "state_bytes_estimate": int(
            n * 8 * (9 + 5 + 9 * M)
            + min(workers, n, 64) * 8 * (3 * size + 4 * (size // kernel.BOX + 1))
            + (GROUP * rows * 4 * 8 if random else 0)
        ),
    }
    reached = grades[:, 0, :] > 0.5
    return BatchResult(
        kp=kp_f,
        kd=kd_f,
        kv=kv_f,
        max_speed=vmax_f,
        seed=seeds_f,
        waypoints=tuple((float(x), float(y)) for x, y in wp),
        profile=prof,
        faults=faults if faults is None or isinstance(faults, Faults) else tuple(fault_list),
        mission_time=end_ns / NS_PER_S,
        timed_out=results[:, 3] == 1,
        stopped=results[:, 2] == 1,
        visit_time=visits[:, 0, :].copy(),
        visit_distance=visits[:, 1, :].copy(),
        vertex_reached=reached,
        vertex_distance=grades[:, 1, :].copy(),
        vertex_time=np.where(reached, grades[:, 2, :], np.nan),
        tolerance=float(tolerance),
        stats=stats,
    )

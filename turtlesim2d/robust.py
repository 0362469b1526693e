"""How sure is a verdict? Grade the same gains or script under an ensemble of plausible Gazebos.

A kinematic model cannot be Gazebo. Where a controller passes with margin, every plausible
model of the autograder's simulator agrees; where it passes by luck, small details decide:
whether the wheel plugin's stale accumulator is modelled, whether a command takes effect one
plugin update later, how fast the wheels regain traction at Gazebo's mu = 0.1. This module
runs the same gains (or the same student script) under a small ensemble of such
:class:`Variant` s plus a few seeded odometry-noise draws, grades every run with the seed's
rubric, and reports the nominal verdict together with its robustness::

    4/4 under 12 of 12 variants
    fragile: 4/4 under 10 of 12; [4,4] is missed by up to 0.18 m when the wheels do not slip
    (1 of 12); also [0,4] missed under 2, [0,0] missed under 2, on time under 10 of 12

The default ensemble (:func:`ensemble`, 12 variants; each option's source is in
``docs/model-variants.md``):

* the nominal ``gazebo`` profile: the plugin's wheel rule as its code runs, traction limit
  0.9 m/s^2, no command latency;
* the 2 x 2 x 2 combinations of wheel rule {plugin, simplified}, command latency
  {0, 1 plugin update} and traction {0.9 m/s^2, no slip} other than the nominal (7);
* the plugin rule with the traction limit fitted for speeding up, 0.78 m/s^2;
* three draws of odometry noise (5 mm, 5 mm, 0.005 rad a message) on the nominal profile,
  seeded from ``seed``.

A variant *agrees* with the nominal verdict when it reaches exactly the same vertices and
has the same on-time-and-exit verdict. The verdict is *robust* when every variant agrees,
*fragile* otherwise. Each variant is graded on its own ground truth (the grader judges where
the robot really went, noise or not). Results are in the ensemble's order whatever the
number of worker processes, so a seed always gives the same answer.

Examples
--------
>>> r = robust_mission()
>>> r.summary
'4/4 under 12 of 12 variants'
>>> r.robust, [v.passed for v in r.vertices]
(True, [12, 12, 12, 12])
"""

from __future__ import annotations

import math
import multiprocessing
import os
import textwrap
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from turtlesim2d.assignment import SQUARE, TIME_LIMIT
from turtlesim2d.errors import InputError
from turtlesim2d.faults import Faults, FaultyBurger
from turtlesim2d.grading import Grade
from turtlesim2d.mission import DEFAULT_GAINS, MissionResult, run_mission
from turtlesim2d.model import PROFILES, Burger, Profile, get_profile
from turtlesim2d.trajectory import Trajectory

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = [
    "NOMINAL_TRACTION",
    "ODOM_NOISE",
    "Robustness",
    "Variant",
    "VariantResult",
    "VertexSpread",
    "ensemble",
    "plot_robustness",
    "robust_mission",
    "robust_run",
    "robust_script",
    "robustness_markdown",
    "robustness_table",
]

#: The ``gazebo`` profile's traction limit (m/s^2), the nominal variant's.
NOMINAL_TRACTION: float = 0.9

#: Standard deviations of the odometry-noise draws: x, y (m) and theta (rad), a message.
ODOM_NOISE: tuple[float, float, float] = (0.005, 0.005, 0.005)

#: Traction limit fitted for speeding up (m/s^2), the ensemble's "slips more" variant.
TRACTION_LOW: float = 0.78


@dataclass(frozen=True)
class Variant:
    """One plausible behaviour of the autograder's Gazebo, as options of the ``gazebo`` profile.

    Parameters
    ----------
    wheel_rule : {"plugin", "simplified", "none"}
        The wheel ramp (see :class:`~turtlesim2d.model.Profile`).
    command_latency : int
        Plugin updates by which a command is late (0 or 1).
    traction_limit : float or None
        Traction limit of each wheel (m/s^2); None for wheels that never slip.
    odom_noise : (float, float, float)
        Standard deviation of the odometry noise on x, y (m) and theta (rad); zeros for
        none.
    noise_seed : int or None
        Seed of the noise draw (None when there is no noise).
    draw : int
        Number of the noise draw in its ensemble (1, 2, ...; 0 without noise), for the
        name only.

    Examples
    --------
    >>> Variant().name, Variant().is_nominal
    ('plugin, slip 0.9', True)
    >>> Variant(wheel_rule="simplified", traction_limit=None).describe()
    'the wheel ramp has no stale accumulator and the wheels do not slip'
    """

    wheel_rule: str = "plugin"
    command_latency: int = 0
    traction_limit: float | None = NOMINAL_TRACTION
    odom_noise: tuple[float, float, float] = (0.0, 0.0, 0.0)
    noise_seed: int | None = None
    draw: int = 0

    def __post_init__(self) -> None:
        # Let the profile check the model options, so a bad variant fails where it is made.
        get_profile("gazebo", **self.options)
        noise = tuple(float(s) for s in self.odom_noise)
        if len(noise) != 3 or not all(math.isfinite(s) and s >= 0 for s in noise):
            raise InputError(
                f"odom_noise must be three standard deviations >= 0, not {self.odom_noise!r}"
            )
        object.__setattr__(self, "odom_noise", noise)
        if self.has_noise and self.noise_seed is None:
            raise InputError("a variant with odometry noise needs a noise_seed")

    @property
    def options(self) -> dict[str, Any]:
        """The ``gazebo`` profile options this variant sets."""
        return {
            "wheel_rule": self.wheel_rule,
            "command_latency": self.command_latency,
            "traction_limit": self.traction_limit,
        }

    @property
    def has_noise(self) -> bool:
        """True when the odometry is noisy."""
        return any(s > 0 for s in self.odom_noise)

    @property
    def is_nominal(self) -> bool:
        """True for the ``gazebo`` profile as it is, without noise."""
        base = PROFILES["gazebo"]
        return (
            not self.has_noise
            and self.wheel_rule == base.wheel_rule
            and self.command_latency == base.command_latency
            and self.traction_limit == base.traction_limit
        )

    @property
    def faults(self) -> Faults | None:
        """The odometry noise as :class:`~turtlesim2d.faults.Faults`, or None."""
        if not self.has_noise:
            return None
        assert self.noise_seed is not None
        return Faults(odom_noise=self.odom_noise, seed=self.noise_seed)

    @property
    def name(self) -> str:
        """A short name, e.g. ``plugin, latency 1, no slip`` or ``plugin, slip 0.9, noise 2``."""
        parts = [self.wheel_rule]
        if self.command_latency:
            parts.append(f"latency {self.command_latency}")
        parts.append("no slip" if self.traction_limit is None else f"slip {self.traction_limit:g}")
        if self.has_noise:
            parts.append(f"noise {self.draw}" if self.draw else "noise")
        return ", ".join(parts)

    def describe(self) -> str:
        """Say how this variant differs from the nominal model, for "... when <this>"."""
        base = PROFILES["gazebo"]
        parts = []
        if self.wheel_rule != base.wheel_rule:
            parts.append(
                {
                    "simplified": "the wheel ramp has no stale accumulator",
                    "none": "the wheels take their set speed at once",
                }.get(self.wheel_rule, f"the wheel rule is {self.wheel_rule}")
            )
        if self.command_latency != base.command_latency:
            n = self.command_latency
            parts.append(f"commands take effect {n} plugin update{'s' if n > 1 else ''} later")
        if self.traction_limit != base.traction_limit:
            if self.traction_limit is None:
                parts.append("the wheels do not slip")
            elif base.traction_limit is not None and self.traction_limit < base.traction_limit:
                parts.append(f"the wheels slip more (traction {self.traction_limit:g} m/s^2)")
            else:
                parts.append(f"the wheels slip less (traction {self.traction_limit:g} m/s^2)")
        if self.has_noise:
            sx, sy, st = self.odom_noise
            draw = f" (draw {self.draw})" if self.draw else ""
            parts.append(
                f"odometry is noisy{draw}: {max(sx, sy) * 1000:g} mm, {st:g} rad a message"
            )
        return " and ".join(parts) if parts else "the model is the nominal one"

    def profile(self, base: str | Profile = "gazebo") -> Profile:
        """Return the robot profile of this variant.

        Parameters
        ----------
        base : str or Profile, optional
            The profile the options are applied to (``gazebo`` by default).

        Returns
        -------
        Profile
            ``base`` with this variant's wheel rule, latency and traction limit.
        """
        return get_profile(base, **self.options)

    def robot(self, base: str | Profile = "gazebo", *, record: bool = True) -> Burger:
        """Return a new simulated robot under this variant (with its noise, if any).

        Parameters
        ----------
        base : str or Profile, optional
            The profile the options are applied to (``gazebo`` by default).
        record : bool, optional
            Keep the ground truth for ``history()`` (default True).

        Returns
        -------
        Burger
            A :class:`~turtlesim2d.model.Burger`, or a
            :class:`~turtlesim2d.faults.FaultyBurger` when the odometry is noisy.
        """
        profile = self.profile(base)
        faults = self.faults
        if faults is None:
            return Burger(profile, record=record)
        return FaultyBurger(profile, faults=faults, record=record)

    def to_dict(self) -> dict[str, Any]:
        """Return the variant as plain JSON-ready types."""
        return {
            "name": self.name,
            "description": self.describe(),
            "profile_options": self.options,
            "odom_noise": list(self.odom_noise) if self.has_noise else None,
            "noise_seed": self.noise_seed,
        }


def ensemble(
    seed: int = 0,
    *,
    noise_draws: int = 3,
    odom_noise: tuple[float, float, float] = ODOM_NOISE,
) -> tuple[Variant, ...]:
    """Return the default ensemble of plausible Gazebo behaviours, the nominal one first.

    Parameters
    ----------
    seed : int, optional
        Seed of the odometry-noise draws (whole number >= 0).
    noise_draws : int, optional
        How many noise draws to add (default 3, giving 12 variants in all).
    odom_noise : (float, float, float), optional
        Standard deviations of the noise: x, y (m) and theta (rad), a message.

    Returns
    -------
    tuple of Variant
        The nominal variant, the other 7 combinations of wheel rule {plugin, simplified},
        command latency {0, 1} and traction {0.9, no slip}, the plugin rule at traction
        0.78 m/s^2, then the noise draws.

    Raises
    ------
    InputError
        For a negative or non-integer seed or number of draws.

    Examples
    --------
    >>> variants = ensemble(7)
    >>> len(variants), variants[0].is_nominal, variants[-1].name
    (12, True, 'plugin, slip 0.9, noise 3')
    >>> [v.noise_seed for v in ensemble(7)[-3:]] == [v.noise_seed for v in variants[-3:]]
    True
    """
    seed = _whole("seed", seed)
    noise_draws = _whole("noise_draws", noise_draws)
    out = [Variant()]
    for rule in ("plugin", "simplified"):
        for latency in (0, 1):
            for traction in (NOMINAL_TRACTION, None):
                v = Variant(wheel_rule=rule, command_latency=latency, traction_limit=traction)
                if not v.is_nominal:
                    out.append(v)
    out.append(Variant(traction_limit=TRACTION_LOW))
    if noise_draws:
        states = np.random.SeedSequence(seed).generate_state(noise_draws)
        out.extend(
            Variant(odom_noise=odom_noise, noise_seed=int(s), draw=k)
            for k, s in enumerate(states, start=1)
        )
    return tuple(out)


def _whole(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
        raise InputError(f"{name} must be a whole number >= 0, not {value!r}")
    return int(value)


# -- results ---------------------------------------------------------------------------


@dataclass(frozen=True)
class VariantResult:
    """The verdict under one variant.

    Attributes
    ----------
    variant : Variant
        The variant.
    grade : Grade
        The seed's rubric applied to the run's ground truth.
    trajectory : Trajectory or None
        The run's ground truth (None when not kept).
    run_result : object or None
        What the runner returned, when it is more than a grade: the
        :class:`~turtlesim2d.runtime.ScriptResult` of a script's run (its report, status,
        the script's own log); None for missions.
    """

    variant: Variant
    grade: Grade
    trajectory: Trajectory | None = field(default=None, repr=False)
    run_result: Any = field(default=None, repr=False, compare=False)

    @property
    def reached(self) -> tuple[bool, ...]:
        """Which vertices were reached, in order."""
        return tuple(v.reached for v in self.grade.vertices)

    def to_dict(self, nominal: VariantResult | None = None) -> dict[str, Any]:
        """Return a JSON-ready summary of this run.

        Parameters
        ----------
        nominal : VariantResult, optional
            The nominal run, to say whether this one agrees with it.

        Returns
        -------
        dict
            The variant, vertices reached, per-vertex reached and closest approach, score,
            mission time, on-time verdict (and ``agrees`` when ``nominal`` is given).
        """
        g = self.grade
        d = self.variant.to_dict()
        d.update(
            vertices_reached=g.vertices_reached,
            reached=list(self.reached),
            min_distances=[_finite(v.min_distance) for v in g.vertices],
            score=g.score,
            on_time=g.on_time,
            mission_time=g.mission_time,
        )
        if nominal is not None:
            d["agrees"] = _agrees(self, nominal)
        return d


def _agrees(a: VariantResult, b: VariantResult) -> bool:
    return a.reached == b.reached and a.grade.on_time == b.grade.on_time


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _vertex_name(target: tuple[float, float]) -> str:
    return f"[{target[0]:g},{target[1]:g}]"


@dataclass(frozen=True)
class VertexSpread:
    """How one vertex fared across the ensemble.

    Attributes
    ----------
    target : tuple of float
        The vertex (m).
    passed : int
        Variants that reached it (in order, as the rubric counts).
    n_variants : int
        Variants tried.
    worst_distance : float
        The largest closest approach over the variants (m); ``inf`` when some variant's
        search window was empty.
    worst_variant : Variant
        The variant that gave it.
    nominal_reached : bool
        Whether the nominal variant reached it.
    nominal_distance : float
        The nominal variant's closest approach (m).
    """

    target: tuple[float, float]
    passed: int
    n_variants: int
    worst_distance: float
    worst_variant: Variant
    nominal_reached: bool
    nominal_distance: float

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-ready dict (an infinite distance becomes None)."""
        return {
            "target": [float(self.target[0]), float(self.target[1])],
            "passed": self.passed,
            "n_variants": self.n_variants,
            "worst_distance": _finite(self.worst_distance),
            "worst_variant": self.worst_variant.name,
            "nominal_reached": self.nominal_reached,
            "nominal_distance": _finite(self.nominal_distance),
        }


@dataclass(frozen=True)
class Robustness:
    """A verdict and how sure it is: the grades of one controller under every variant.

    Attributes
    ----------
    results : tuple of VariantResult
        One result per variant, in the ensemble's order; the first is the nominal one.
    seed : int or None
        Seed of the ensemble's noise draws (None for a hand-made ensemble).
    subject : str
        What was graded (the gains, or the script's path).
    wall_time : float
        Wall-clock time the ensemble took (s); not part of :meth:`to_dict`, so that the
        JSON of a seed is always the same.
    """

    results: tuple[VariantResult, ...]
    seed: int | None = None
    subject: str = ""
    wall_time: float = field(default=0.0, compare=False)

    def __post_init__(self) -> None:
        if not self.results:
            raise InputError("an ensemble needs at least one variant")

    @property
    def nominal(self) -> VariantResult:
        """The nominal variant's result (the first)."""
        return self.results[0]

    @property
    def grade(self) -> Grade:
        """The nominal verdict."""
        return self.nominal.grade

    @property
    def n_variants(self) -> int:
        """Variants tried, the nominal one included."""
        return len(self.results)

    @property
    def agreeing(self) -> tuple[VariantResult, ...]:
        """The results that reach the same vertices, and are on time alike, as the nominal."""
        return tuple(r for r in self.results if _agrees(r, self.nominal))

    @property
    def disagreeing(self) -> tuple[VariantResult, ...]:
        """The results that differ from the nominal verdict."""
        return tuple(r for r in self.results if not _agrees(r, self.nominal))

    @property
    def robust(self) -> bool:
        """True when every variant agrees with the nominal verdict."""
        return len(self.agreeing) == self.n_variants

    @property
    def vertices(self) -> tuple[VertexSpread, ...]:
        """Per vertex: how many variants reached it, the worst distance and its variant."""
        out = []
        nominal = self.nominal.grade.vertices
        for k, nv in enumerate(nominal):
            passed = sum(r.grade.vertices[k].reached for r in self.results)
            # The worst is the largest closest approach; ties go to the earliest variant.
            worst = max(self.results, key=lambda r, k=k: r.grade.vertices[k].min_distance)
            out.append(
                VertexSpread(
                    target=nv.target,
                    passed=passed,
                    n_variants=self.n_variants,
                    worst_distance=worst.grade.vertices[k].min_distance,
                    worst_variant=worst.variant,
                    nominal_reached=nv.reached,
                    nominal_distance=nv.min_distance,
                )
            )
        return tuple(out)

    @property
    def verdict(self) -> str:
        """The nominal verdict in short, e.g. ``4/4``."""
        g = self.grade
        return f"{g.vertices_reached}/{len(g.vertices)}"

    @property
    def reasons(self) -> tuple[str, ...]:
        """Why the verdict is fragile, one phrase per vertex (or time) that varies."""
        n = self.n_variants
        out = []
        for k, spread in enumerate(self.vertices):
            name = _vertex_name(spread.target)
            if spread.nominal_reached and spread.passed < n:
                missing = [r for r in self.results if not r.grade.vertices[k].reached]
                worst = max(missing, key=lambda r, k=k: r.grade.vertices[k].min_distance)
                d = worst.grade.vertices[k].min_distance
                by = f"by up to {d:.2f} m" if math.isfinite(d) else "entirely (never approached)"
                out.append(
                    f"{name} is missed {by} when {worst.variant.describe()} "
                    f"({n - spread.passed} of {n})"
                )
            elif not spread.nominal_reached and spread.passed > 0:
                hit = next(r for r in self.results if r.grade.vertices[k].reached)
                out.append(
                    f"{name} is reached under {spread.passed} of {n} "
                    f"(e.g. when {hit.variant.describe()})"
                )
        nominal_on_time = self.grade.on_time
        late = [r for r in self.results if r.grade.on_time != nominal_on_time]
        if late:
            what = "loses" if nominal_on_time else "earns"
            out.append(
                f"it {what} the on-time-and-exit points under {len(late)} of {n} "
                f"(e.g. when {late[0].variant.describe()})"
            )
        if not out and not self.robust:  # same counts, other vertices
            other = self.disagreeing[0]
            out.append(f"other vertices count when {other.variant.describe()}")
        return tuple(out)

    @property
    def summary(self) -> str:
        """One line: ``4/4 under 12 of 12 variants`` or ``fragile: 4/4 under 5 of 12; ...``.

        A fragile verdict names the first vertex (or the time) that varies, by how much and
        under which variant; later vertices that also vary are listed with their counts (a
        miss early on often drags the later vertices with it). :attr:`reasons` has them all.
        """
        n, k = self.n_variants, len(self.agreeing)
        if self.robust:
            return f"{self.verdict} under {n} of {n} variants"
        first = self.reasons[0]
        text = f"fragile: {self.verdict} under {k} of {n}; {first}"
        others = []
        for spread in self.vertices:
            name = _vertex_name(spread.target)
            if first.startswith(name) or spread.passed in (0, n):
                continue
            missed = n - spread.passed if spread.nominal_reached else spread.passed
            word = "missed" if spread.nominal_reached else "reached"
            others.append(f"{name} {word} under {missed}")
        on_time = sum(r.grade.on_time for r in self.results)
        if 0 < on_time < n and not first.startswith("it "):
            others.append(f"on time under {on_time} of {n}")
        if others:
            text += "; also " + ", ".join(others)
        return text

    @property
    def margin(self) -> float:
        """The tolerance minus the worst closest approach of a vertex the nominal run reached.

        Positive: every variant came at least this much inside the tolerance at every vertex
        the nominal run counts. ``-inf`` when a variant never came near one.
        """
        worst = [s.worst_distance for s in self.vertices if s.nominal_reached] or [math.inf]
        return self.grade.tolerance - max(worst)

    def table(self) -> str:
        """Return the per-variant table, the per-vertex spread and the summary line.

        Returns
        -------
        str
            One row per variant: its name, vertices reached, the closest approach of each
            vertex (``*`` marks a miss) and whether it agrees with the nominal; then the
            number of variants reaching each vertex and the worst distance; then the
            nominal verdict and :attr:`summary`.
        """
        return robustness_table(self)

    def to_dict(self) -> dict[str, Any]:
        """Return the ``robustness`` JSON object.

        Returns
        -------
        dict
            ``summary``, ``robust``, ``seed``, ``n_variants``, ``agreeing``, ``vertices``
            (per vertex: ``passed``, ``worst_distance``, ``worst_variant``) and ``variants``
            (per variant: its options and verdict). Plain types only.
        """
        return {
            "summary": self.summary,
            "robust": self.robust,
            "verdict": self.verdict,
            "seed": self.seed,
            "subject": self.subject,
            "n_variants": self.n_variants,
            "agreeing": len(self.agreeing),
            "margin": _finite(self.margin),
            "reasons": list(self.reasons),
            "vertices": [s.to_dict() for s in self.vertices],
            "variants": [r.to_dict(self.nominal) for r in self.results],
        }

    def __str__(self) -> str:
        return self.table()


def robustness_table(results: Robustness | Mapping[str, Robustness]) -> str:
    """Return the robustness of one controller, or several side by side, as text.

    Parameters
    ----------
    results : Robustness or mapping of str to Robustness
        One ensemble's result (a table of its variants), or several by label (one row per
        controller: nominal verdict, agreement, worst distance per vertex, summary).

    Returns
    -------
    str
        A fixed-width table.

    Raises
    ------
    InputError
        For an empty mapping or something that is not a :class:`Robustness`.

    Examples
    --------
    >>> print(robustness_table(robust_mission(noise_draws=0)))  # doctest: +ELLIPSIS
    variant                   vertices  [4,0]   [4,4]   [0,4]   [0,0]   time     agrees
    ...
    4/4 under 9 of 9 variants
    """
    if isinstance(results, Robustness):
        return _variant_table(results)
    if not isinstance(results, Mapping) or not results:
        raise InputError("robustness_table needs a Robustness or a non-empty {label: Robustness}")
    for label, r in results.items():
        if not isinstance(r, Robustness):
            raise InputError(f"robustness_table: {label!r} is not a Robustness")
    return _comparison_table(results)


def robustness_markdown(results: Robustness | Mapping[str, Robustness]) -> str:
    """Return the robustness as a Markdown table, for a notebook or the report.

    Parameters
    ----------
    results : Robustness or mapping of str to Robustness
        One ensemble's result (one row per variant), or several by label (one row per
        controller).

    Returns
    -------
    str
        A Markdown table (closest approach of each vertex in m, ✗ for a miss) followed by
        the summary line(s).

    Raises
    ------
    InputError
        For an empty mapping or something that is not a :class:`Robustness`.

    Examples
    --------
    >>> text = robustness_markdown(robust_mission(variants=ensemble()[:2]))
    >>> print(text.splitlines()[0])
    | variant | vertices | [4,0] | [4,4] | [0,4] | [0,0] | time (s) | agrees |
    >>> text.splitlines()[-1]
    '**4/4 under 2 of 2 variants**'
    """
    if isinstance(results, Robustness):
        items = None
        first = results
    else:
        if not isinstance(results, Mapping) or not results:
            raise InputError(
                "robustness_markdown needs a Robustness or a non-empty {label: Robustness}"
            )
        for label, r in results.items():
            if not isinstance(r, Robustness):
                raise InputError(f"robustness_markdown: {label!r} is not a Robustness")
        items = results
        first = next(iter(results.values()))
    names = [_vertex_name(v.target) for v in first.grade.vertices]

    def cell(value: float, reached: bool) -> str:
        text = "never" if not math.isfinite(value) else f"{value:.3f}"
        return text if reached else f"{text} ✗"

    if items is None:
        r = results
        assert isinstance(r, Robustness)
        lines = [
            "| variant | vertices | " + " | ".join(names) + " | time (s) | agrees |",
            "|---|---|" + "---:|" * len(names) + "---:|---|",
        ]
        for x in r.results:
            g = x.grade
            t = "-" if g.mission_time is None else f"{g.mission_time:.1f}"
            t += "" if g.on_time else " ✗"
            lines.append(
                f"| {x.variant.name} | {g.vertices_reached}/{len(g.vertices)} | "
                + " | ".join(cell(v.min_distance, v.reached) for v in g.vertices)
                + f" | {t} | {'yes' if _agrees(x, r.nominal) else '**no**'} |"
            )
        lines.append(
            "| **reached by** | | "
            + " | ".join(f"{s.passed}/{s.n_variants}" for s in r.vertices)
            + " | | |"
        )
        return "\n".join(lines) + f"\n\n**{r.summary}**"
    lines = [
        "| controller | nominal | agree | " + " | ".join(names) + " | robust |",
        "|---|---|---|" + "---:|" * len(names) + "---|",
    ]
    for label, r in items.items():
        lines.append(
            f"| {label} | {r.verdict} | {len(r.agreeing)}/{r.n_variants} | "
            + " | ".join(cell(s.worst_distance, s.passed == s.n_variants) for s in r.vertices)
            + f" | {'yes' if r.robust else '**no**'} |"
        )
    text = "\n".join(lines) + "\n\nWorst closest approach of each vertex over the variants (m).\n"
    return text + "".join(f"\n- {label}: {r.summary}" for label, r in items.items())


def _dist(value: float, reached: bool) -> str:
    text = "never" if not math.isfinite(value) else f"{value:.3f}"
    return text if reached else text + "*"


def _variant_table(r: Robustness) -> str:
    names = [_vertex_name(v.target) for v in r.grade.vertices]
    width = max(24, *(len(x.variant.name) for x in r.results)) + 2
    head = f"{'variant':<{width}}{'vertices':<10}" + "".join(f"{n:<8}" for n in names)
    head += f"{'time':<9}agrees"
    lines = [head, "-" * len(head)]
    for x in r.results:
        g = x.grade
        row = f"{x.variant.name:<{width}}{g.vertices_reached}/{len(g.vertices):<8}"
        row += "".join(f"{_dist(v.min_distance, v.reached):<8}" for v in g.vertices)
        t = "-" if g.mission_time is None else f"{g.mission_time:.1f}"
        t += "" if g.on_time else "!"
        row += f"{t:<9}{'yes' if _agrees(x, r.nominal) else 'NO'}"
        lines.append(row)
    lines.append("-" * len(head))
    spreads = r.vertices
    lines.append(
        f"{'reached by':<{width + 10}}"
        + "".join(f"{f'{s.passed}/{s.n_variants}':<8}" for s in spreads)
    )
    lines.append(
        f"{'worst distance (m)':<{width + 10}}"
        + "".join(f"{_dist(s.worst_distance, True):<8}" for s in spreads)
    )
    lines.append(
        f"distances are closest approaches (m), * = missed (tolerance {r.grade.tolerance:g} m); "
        "time ! = not on time or no exit"
    )
    for k, s in enumerate(spreads, start=1):
        lines.append(f"  worst at vertex {k}: {s.worst_variant.name}")
    times = [x.grade.mission_time for x in r.results if x.grade.mission_time is not None]
    if times:
        slow = max(
            (x for x in r.results if x.grade.mission_time is not None),
            key=lambda x: x.grade.mission_time,
        )
        lines.append(
            f"mission time {min(times):.1f} to {max(times):.1f} s (limit "
            f"{r.grade.time_limit:g} s), slowest: {slow.variant.name}"
        )
    lines.append(f"nominal ({r.nominal.variant.name}): {r.grade.verdict}")
    lines.extend(
        textwrap.fill(reason, len(head), initial_indent="  ", subsequent_indent="    ")
        for reason in r.reasons
    )
    lines.append(r.summary)
    return "\n".join(lines)


def _comparison_table(results: Mapping[str, Robustness]) -> str:
    first = next(iter(results.values()))
    names = [_vertex_name(v.target) for v in first.grade.vertices]
    width = max(12, *(len(label) for label in results)) + 2
    head = f"{'controller':<{width}}{'nominal':<9}{'agree':<8}" + "".join(f"{n:<8}" for n in names)
    head += "robust"
    lines = [head, "-" * len(head), f"{'':<{width + 17}}worst distance of each vertex (m)"]
    for label, r in results.items():
        row = f"{label:<{width}}{r.verdict:<9}{f'{len(r.agreeing)}/{r.n_variants}':<8}"
        row += "".join(
            f"{_dist(s.worst_distance, s.passed == s.n_variants):<8}" for s in r.vertices
        )
        row += "yes" if r.robust else "NO"
        lines.append(row)
    lines.append("-" * len(head))
    lines.append("* = missed under some variant")
    lines.extend(f"{label}: {r.summary}" for label, r in results.items())
    return "\n".join(lines)


# -- running the ensemble --------------------------------------------------------------


@dataclass(frozen=True)
class _MissionTask:
    """Fly the kit's mission under one variant (a picklable callable for the worker pool)."""

    waypoints: tuple[tuple[float, float], ...]
    kp: float
    kd: float
    kv: float
    max_speed: float
    dt: float
    time_limit: float
    wrap_heading: bool
    keep_trajectory: bool

    def __call__(self, variant: Variant) -> VariantResult:
        result = run_mission(
            self.waypoints,
            kp=self.kp,
            kd=self.kd,
            kv=self.kv,
            max_speed=self.max_speed,
            dt=self.dt,
            time_limit=self.time_limit,
            wrap_heading=self.wrap_heading,
            robot=variant.robot(),
        )
        return VariantResult(
            variant, result.grade(), result.trajectory if self.keep_trajectory else None
        )


@dataclass(frozen=True)
class _RunTask:
    """Any ``run(robot) -> MissionResult | Grade`` under one variant."""

    run: Callable[[Burger], Any]
    keep_trajectory: bool

    def __call__(self, variant: Variant) -> VariantResult:
        out = self.run(variant.robot())
        if isinstance(out, MissionResult):
            return VariantResult(
                variant, out.grade(), out.trajectory if self.keep_trajectory else None
            )
        if isinstance(out, Grade):
            return VariantResult(variant, out)
        raise InputError(
            f"the run function must return a MissionResult or a Grade, not {type(out).__name__}"
        )


@dataclass(frozen=True)
class _ScriptTask:
    """Run a student's script under one variant with :func:`turtlesim2d.runtime.grade_script`.

    Each run is already its own subprocess, so threads are enough to run two at once.
    """

    path: str
    options: tuple[tuple[str, Any], ...]
    keep_trajectory: bool
    nominal: Any = None  # a ScriptResult of the nominal variant, graded already

    def __call__(self, variant: Variant) -> VariantResult:
        from turtlesim2d.runtime import grade_script

        if self.nominal is not None and variant == Variant():
            result = self.nominal
        else:
            result = grade_script(
                self.path,
                profile="gazebo",
                faults=variant.faults,
                **variant.options,
                **dict(self.options),
            )
        return VariantResult(
            variant, result.grade, result.truth if self.keep_trajectory else None, result
        )


def _context() -> multiprocessing.context.BaseContext:
    # fork is fastest but unsafe (and deprecated from Python 3.12) in a process with threads,
    # such as a Jupyter kernel; forkserver forks from a clean server; Windows has spawn only.
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def _workers(workers: int | None, n: int, default: int) -> int:
    if workers is None:
        workers = default
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"workers must be a whole number >= 1, not {workers!r}")
    return max(1, min(workers, n))


def _run_ensemble(
    task: Callable[[Variant], VariantResult],
    variants: Sequence[Variant] | None,
    seed: int,
    *,
    workers: int,
    subject: str,
    threads: bool = False,
) -> Robustness:
    start = time.perf_counter()
    if variants is None:
        chosen = ensemble(seed)
    else:
        chosen = tuple(variants)
        if not chosen:
            raise InputError("the list of variants is empty")
        for v in chosen:
            if not isinstance(v, Variant):
                raise InputError(f"variants must be turtlesim2d.robust.Variant, not {v!r}")
    if workers <= 1:
        results = [task(v) for v in chosen]
    elif threads:
        # map() returns the results in the ensemble's order whatever finishes first.
        with ThreadPoolExecutor(max_workers=workers) as pool:
            results = list(pool.map(task, chosen))
    else:
        with ProcessPoolExecutor(max_workers=workers, mp_context=_context()) as pool:
            results = list(pool.map(task, chosen))
    return Robustness(
        results=tuple(results),
        seed=seed if variants is None else None,
        subject=subject,
        wall_time=time.perf_counter() - start,
    )


def robust_mission(
    waypoints: Sequence[tuple[float, float]] = SQUARE,
    *,
    kp: float = DEFAULT_GAINS.kp,
    kd: float = DEFAULT_GAINS.kd,
    kv: float = DEFAULT_GAINS.kv,
    max_speed: float = DEFAULT_GAINS.max_speed,
    dt: float = 0.1,
    time_limit: float = TIME_LIMIT,
    wrap_heading: bool = True,
    seed: int = 0,
    noise_draws: int = 3,
    variants: Sequence[Variant] | None = None,
    workers: int | None = None,
    keep_trajectories: bool = True,
) -> Robustness:
    """Fly the kit's mission with the same gains under every variant and grade each run.

    Parameters
    ----------
    waypoints : sequence of (x, y), optional
        Waypoints (m); the assignment's square by default.
    kp, kd : float, optional
        Heading PD gains (per tick, as in the seed).
    kv : float, optional
        Distance P gain (m/s per m).
    max_speed : float, optional
        Cap on the forward speed command (m/s).
    dt : float, optional
        Control period (s).
    time_limit : float, optional
        Simulated time after which a run is ended (s).
    wrap_heading : bool, optional
        Wrap the heading error (default; see :class:`~turtlesim2d.mission.Navigator`).
    seed : int, optional
        Seed of the noise draws of the default ensemble.
    noise_draws : int, optional
        Noise draws in the default ensemble (3 gives 12 variants).
    variants : sequence of Variant, optional
        Variants to use instead of :func:`ensemble` (the first is taken as the nominal).
    workers : int, optional
        Worker processes; 1 (the default) runs in this process, which is fastest for the
        kit's mission (about 10 ms a run).
    keep_trajectories : bool, optional
        Keep each run's ground truth (for :func:`plot_robustness`).

    Returns
    -------
    Robustness
        The nominal verdict and its robustness.

    Raises
    ------
    InputError
        For bad gains, waypoints, seed or variants.

    Examples
    --------
    Gains far outside the 0.22 m/s the real robot allows, with a high heading gain, pass
    under the nominal model but not under all of them:

    >>> r = robust_mission(kp=8.0, kd=2.0, max_speed=1.0)
    >>> r.robust, r.verdict, len(r.agreeing) < r.n_variants
    (False, '4/4', True)
    """
    seed = _whole("seed", seed)
    if variants is None:
        variants = ensemble(seed, noise_draws=noise_draws)
    task = _MissionTask(
        tuple(tuple(p) for p in waypoints),  # type: ignore[misc]
        kp,
        kd,
        kv,
        max_speed,
        dt,
        time_limit,
        wrap_heading,
        keep_trajectories,
    )
    n = len(variants)
    subject = f"mission Kp={kp:g}, Kd={kd:g}, Kv={kv:g}, max speed {max_speed:g} m/s"
    out = _run_ensemble(task, variants, seed, workers=_workers(workers, n, 1), subject=subject)
    return _with_seed(out, seed)


def _with_seed(r: Robustness, seed: int) -> Robustness:
    return Robustness(r.results, seed=seed, subject=r.subject, wall_time=r.wall_time)


def robust_run(
    run: Callable[[Burger], MissionResult | Grade],
    *,
    seed: int = 0,
    noise_draws: int = 3,
    variants: Sequence[Variant] | None = None,
    workers: int | None = None,
    keep_trajectories: bool = True,
    subject: str = "",
) -> Robustness:
    """Grade any controller that drives a simulated robot, under every variant.

    Parameters
    ----------
    run : callable
        ``run(robot)`` drives the given :class:`~turtlesim2d.model.Burger` (e.g.
        ``lambda robot: run_mission(robot=robot, kp=4)``) and returns its
        :class:`~turtlesim2d.mission.MissionResult` or a :class:`~turtlesim2d.grading.Grade`.
    seed : int, optional
        Seed of the noise draws of the default ensemble.
    noise_draws : int, optional
        Noise draws in the default ensemble.
    variants : sequence of Variant, optional
        Variants to use instead of :func:`ensemble`.
    workers : int, optional
        Worker processes (default 1); more needs a ``run`` that can be pickled (a function
        defined at a module's top level).
    keep_trajectories : bool, optional
        Keep each run's ground truth.
    subject : str, optional
        What is graded, for the report.

    Returns
    -------
    Robustness
        The nominal verdict and its robustness.

    Raises
    ------
    InputError
        For a ``run`` that is not callable or returns something else, or bad variants.

    Examples
    --------
    >>> r = robust_run(lambda robot: run_mission(robot=robot, kp=3.0), noise_draws=0)
    >>> r.summary
    '4/4 under 9 of 9 variants'
    """
    if not callable(run):
        raise InputError(f"run must be a function of the robot, not {run!r}")
    seed = _whole("seed", seed)
    if variants is None:
        variants = ensemble(seed, noise_draws=noise_draws)
    task = _RunTask(run, keep_trajectories)
    n = len(variants)
    out = _run_ensemble(task, variants, seed, workers=_workers(workers, n, 1), subject=subject)
    return _with_seed(out, seed)


def robust_script(
    path: str | Path,
    *,
    seed: int = 0,
    noise_draws: int = 3,
    variants: Sequence[Variant] | None = None,
    workers: int | None = None,
    keep_trajectories: bool = False,
    nominal: Any = None,
    **options: Any,
) -> Robustness:
    """Run a student's unmodified ``closed_loop.py`` under every variant and grade each run.

    Each run goes through :func:`turtlesim2d.runtime.grade_script` (its own subprocess, so
    no run's module state leaks into the next) with the variant's profile options and noise;
    ``workers`` runs go at once (both cores by default). A two-minute mission takes about
    0.6 s a run, so the default ensemble takes about 4 s on two cores.

    Parameters
    ----------
    path : str or Path
        The script.
    seed : int, optional
        Seed of the noise draws of the default ensemble.
    noise_draws : int, optional
        Noise draws in the default ensemble.
    variants : sequence of Variant, optional
        Variants to use instead of :func:`ensemble`.
    workers : int, optional
        Runs at once; by default as many as there are cores, at most 2 (the kit's machine)
        and at most one per variant.
    keep_trajectories : bool, optional
        Keep each run's ground truth (for :func:`plot_robustness`; off by default).
    nominal : ScriptResult, optional
        The script's grade on the ``gazebo`` profile with these ``options``, made already:
        it stands for the nominal variant instead of running the script once more.
    **options
        Passed to :func:`turtlesim2d.runtime.grade_script` (``time_limit``,
        ``wall_limit``).

    Returns
    -------
    Robustness
        The nominal verdict and its robustness.

    Raises
    ------
    InputError
        For a missing script, bad variants, or what the runtime rejects.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such script; give the path of the student's closed_loop.py")
    fixed = {"profile", "faults", "ros", "outdir", *Variant().options}
    for bad in sorted(fixed & set(options)):
        raise InputError(
            f"robust_script sets {bad!r} itself from each variant (in-process, gazebo profile)"
        )
    seed = _whole("seed", seed)
    if variants is None:
        variants = ensemble(seed, noise_draws=noise_draws)
    task = _ScriptTask(str(p.resolve()), tuple(sorted(options.items())), keep_trajectories,
                       nominal)
    n = len(variants)
    default = min(2, os.cpu_count() or 1)
    out = _run_ensemble(
        task, variants, seed, workers=_workers(workers, n, default), subject=str(p), threads=True
    )
    return _with_seed(out, seed)


def plot_robustness(
    result: Robustness,
    *,
    ax: Axes | None = None,
    title: str | None = None,
) -> Axes:
    """Draw every variant's path on one axes: agreeing runs grey, the others red, nominal blue.

    Parameters
    ----------
    result : Robustness
        An ensemble's result with trajectories kept.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; None makes a new figure.
    title : str, optional
        Axes title; by default the summary, wrapped.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.

    Raises
    ------
    InputError
        When the result holds no trajectories.
    """
    from turtlesim2d.trajectory import plot_trajectory

    if not isinstance(result, Robustness):
        raise InputError(f"plot_robustness needs a Robustness, not {type(result).__name__}")
    if result.nominal.trajectory is None:
        raise InputError("this result kept no trajectories: run it with keep_trajectories=True")
    waypoints = [v.target for v in result.grade.vertices]
    tol = result.grade.tolerance
    ax = plot_trajectory(
        result.nominal.trajectory,
        waypoints=waypoints,
        tolerance=tol,
        ax=ax,
        color="C0",
        label=f"nominal: {result.verdict}",
        zorder=3,
    )
    shown_bad = shown_good = False
    for r in result.results[1:]:
        if r.trajectory is None:
            continue
        bad = not _agrees(r, result.nominal)
        label = None
        if bad and not shown_bad:
            label, shown_bad = "disagrees", True
        elif not bad and not shown_good:
            label, shown_good = "agrees", True
        plot_trajectory(
            r.trajectory,
            waypoints=waypoints,
            tolerance=tol,
            ax=ax,
            show_waypoints=False,
            color="C3" if bad else "0.6",
            linewidth=1,
            label=label,
            zorder=2 if bad else 1,
        )
    # Every path in view (plot_trajectory sizes the axes to the last path it drew), but no
    # more than 2 m around the waypoints: a run that circles off far away stays a red stub.
    xs = [np.asarray(r.trajectory.x) for r in result.results if r.trajectory is not None]
    ys = [np.asarray(r.trajectory.y) for r in result.results if r.trajectory is not None]
    wp = np.asarray(waypoints, dtype=float)
    lo = max(min(-1.0, *(float(a.min()) - 0.3 for a in xs + ys)), float(wp.min()) - 2.0)
    hi = min(max(5.0, *(float(a.max()) + 0.3 for a in xs + ys)), float(wp.max()) + 2.0)
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_title(title if title is not None else textwrap.fill(result.summary, 60), fontsize=9)
    return ax

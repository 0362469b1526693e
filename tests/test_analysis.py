"""The heading loop's transfer functions, poles, margins and stability region."""

from __future__ import annotations

import io
import math

import matplotlib

matplotlib.use("Agg")

import control as ct
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.path import Path

from turtlesim2d import analysis as an
from turtlesim2d.errors import InputError

from seed_numbers import CONTROL_RATE

T = 1 / CONTROL_RATE  # the seed's rospy.Rate(10)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def test_sample_time_is_the_seeds_10_hz():
    assert an.SAMPLE_TIME == pytest.approx(T)


def test_plant_and_controller_are_the_seeds():
    p = an.plant()
    assert p.dt == pytest.approx(T)
    np.testing.assert_allclose(p.num[0][0], [0.1])
    np.testing.assert_allclose(p.den[0][0], [1.0, -1.0])
    c = an.pd_controller(8, 2)
    # C(z) = Kp + Kd (1 - 1/z): at z = 1 only Kp is left, at z = -1 Kp + 2 Kd.
    assert complex(c(1.0)).real == pytest.approx(8.0)
    assert complex(c(-1.0)).real == pytest.approx(12.0)


def test_controller_tf_matches_the_seed_update_law():
    """Feeding an error sequence through C(z) gives the seed's Kp e + Kd (e - e_prev)."""
    kp, kd = 3.0, 1.5
    rng = np.random.default_rng(1)
    e = rng.normal(size=30)
    t = np.arange(30) * T
    out = ct.forced_response(an.pd_controller(kp, kd), T=t, U=e).outputs
    e_prev = np.concatenate([[0.0], e[:-1]])
    np.testing.assert_allclose(out, kp * e + kd * (e - e_prev), atol=1e-12)


def test_poles_for_kp8_kd2_are_plus_minus_0447():
    poles = an.closed_loop_poles(8, 2)
    np.testing.assert_allclose(poles, [-math.sqrt(0.2), math.sqrt(0.2)], atol=1e-12)
    ct_poles = np.sort_complex(an.closed_loop(8, 2).poles())
    np.testing.assert_allclose(ct_poles, poles, atol=1e-9)


@pytest.mark.parametrize("kp, kd", [(1, 0), (4, 1), (8, 2), (15, -6), (30, -9), (18, 2)])
def test_poles_agree_with_python_control_and_char_poly(kp, kd):
    poles = an.closed_loop_poles(kp, kd)
    np.testing.assert_allclose(np.sort_complex(an.closed_loop(kp, kd).poles()), poles, atol=1e-9)
    np.testing.assert_allclose(np.sort_complex(np.roots(an.characteristic_polynomial(kp, kd))),
                               poles, atol=1e-9)


def test_jury_region_matches_np_roots_on_a_grid():
    kp = np.linspace(-5, 45, 101)
    kd = np.linspace(-12, 12, 97)
    KP, KD = np.meshgrid(kp, kd)
    stable = an.is_stable(KP, KD)
    rho = an.spectral_radius(KP, KD)
    by_roots = np.array([[max(abs(np.roots(an.characteristic_polynomial(a, b))))
                          for a, b in zip(row_p, row_d, strict=True)]
                         for row_p, row_d in zip(KP, KD, strict=True)])
    np.testing.assert_allclose(rho, by_roots, atol=1e-9)
    clear = np.abs(by_roots - 1.0) > 1e-9  # points on the boundary itself are not compared
    assert clear.sum() > 0.95 * clear.size
    np.testing.assert_array_equal(stable[clear], (by_roots < 1.0)[clear])
    assert stable.any() and not stable.all()


def test_jury_triangle_is_the_stable_set():
    corners = an.jury_region()
    np.testing.assert_allclose(corners, [[0, -10], [40, -10], [0, 10]])
    rng = np.random.default_rng(7)
    pts = np.column_stack([rng.uniform(-5, 45, 4000), rng.uniform(-12, 12, 4000)])
    inside = Path(corners).contains_points(pts)
    rho = an.spectral_radius(pts[:, 0], pts[:, 1])
    clear = np.abs(rho - 1.0) > 1e-6
    np.testing.assert_array_equal(inside[clear], an.is_stable(pts[:, 0], pts[:, 1])[clear])


def test_jury_limits_scale_with_the_sample_time():
    # At 20 Hz the Kp + 2 Kd < 2 / T edge moves to 40.
    assert an.is_stable(35, 2, T=0.05)
    assert not an.is_stable(35, 2, T=0.1)


def test_gain_margin_is_1_667_where_python_control_says_inf():
    m = an.margins(8, 2)
    assert m.gain_margin == pytest.approx(5 / 3, rel=1e-9)
    assert m.gain_margin_db == pytest.approx(20 * math.log10(5 / 3), rel=1e-9)
    assert m.phase_crossover == pytest.approx(math.pi / T)
    # The pitfall the function is there for: python-control finds no phase crossover.
    assert m.python_control_gain_margin > 1e6
    assert m.stability_margin == pytest.approx(0.4, abs=1e-6)


@pytest.mark.parametrize("kp, kd", [(8, 2), (2, 0), (4, 1), (12, 3), (30, -9), (20, -5)])
def test_gain_margin_puts_a_pole_on_the_unit_circle(kp, kd):
    gm = an.margins(kp, kd).gain_margin
    assert an.spectral_radius(kp * gm, kd * gm) == pytest.approx(1.0, abs=1e-7)
    assert an.is_stable(kp * gm * 0.999, kd * gm * 0.999)
    assert not an.is_stable(kp * gm * 1.001, kd * gm * 1.001)


def test_gain_margin_finds_an_interior_crossing():
    """With Kd < 0 the complex poles leave the circle first, away from the Nyquist frequency."""
    gm, w = an.gain_margin(an.loop_transfer(30, -9))
    assert gm == pytest.approx(1 / 0.9, rel=1e-9)
    assert 0 < w < math.pi / T * 0.99
    poles = an.closed_loop_poles(30 * gm, -9 * gm)
    assert np.all(np.abs(poles.imag) > 0.1)


def test_gain_margin_of_the_bare_plant_and_of_a_loop_that_never_crosses():
    # T/(z-1) is -T/2 at z = -1: gain margin 2/T = 20 (a P controller with Kp < 20 is stable).
    gm, w = an.gain_margin(an.plant())
    assert gm == pytest.approx(20.0) and w == pytest.approx(math.pi / T)
    # 0.1 (z+1)/(z-1) is purely imaginary on the unit circle: no phase crossover at all.
    gm, w = an.gain_margin(ct.tf([0.1, 0.1], [1, -1], dt=0.1))
    assert math.isinf(gm) and math.isnan(w)


def test_phase_margin_is_consistent_with_the_frequency_response():
    for kp, kd in [(8, 2), (2, 0), (4, 1)]:
        m = an.margins(kp, kd)
        z = np.exp(1j * m.gain_crossover * T)
        value = complex(an.loop_transfer(kp, kd)(z))
        assert abs(value) == pytest.approx(1.0, rel=1e-6)
        assert 180 + math.degrees(np.angle(value)) == pytest.approx(m.phase_margin, abs=1e-6)
    assert an.margins(8, 2).phase_margin == pytest.approx(73.74, abs=0.01)


def test_step_response_kp8_kd2_sequence():
    r = an.step_response(8, 2, step=1.0, duration=0.6)
    np.testing.assert_allclose(r.heading, [0, 1, 0.8, 1, 0.96, 1, 0.992], atol=1e-12)
    # First command: the derivative kick (Kp + Kd) e, from previous_error = 0.
    assert r.omega[0] == pytest.approx(10.0)
    assert r.overshoot == pytest.approx(0.0, abs=1e-12)
    assert r.settling_time() == pytest.approx(0.5)


def test_overshoot_of_an_underdamped_gain_set():
    # Kd < 0 gives complex poles: the heading overshoots.
    r = an.step_response(20, -6, step=1.0, duration=5.0)
    assert r.overshoot > 0.1
    assert r.heading[-1] == pytest.approx(1.0, abs=1e-3)


def test_saturated_equals_linear_without_a_limit():
    for kp, kd in [(8, 2), (3, 0.5), (20, -6)]:
        lin = an.step_response(kp, kd, duration=4.0)
        sat = an.saturated_step_response(kp, kd, omega_max=math.inf, duration=4.0)
        np.testing.assert_allclose(sat.heading, lin.heading, atol=1e-9)
        np.testing.assert_allclose(sat.omega, lin.omega, atol=1e-9)


def test_saturation_slows_the_90_degree_turn():
    lin = an.step_response(8, 2)
    sat = an.saturated_step_response(8, 2, omega_max=2.84)
    assert np.max(np.abs(sat.omega)) == pytest.approx(2.84)
    # Clamped, it can turn at most 0.284 rad per tick: at least 6 ticks for 90 degrees.
    assert np.all(np.diff(sat.heading) <= 0.284 + 1e-12)
    assert sat.settling_time() >= 0.5 + 1e-9
    assert sat.settling_time() > lin.settling_time()
    assert sat.heading[-1] == pytest.approx(math.pi / 2, abs=1e-3)


def test_saturation_turns_an_unstable_loop_into_a_bounded_chatter():
    # Kp + 2 Kd = 22 > 20: linearly unstable; clamped, a limit cycle of about T*omega_max/2.
    assert not an.is_stable(18, 2)
    sat = an.saturated_step_response(18, 2, omega_max=2.84, duration=10.0)
    tail = sat.heading[-40:] - sat.step
    assert np.max(np.abs(tail)) == pytest.approx(0.142, abs=0.01)
    assert np.max(np.abs(tail)) > 0.1  # it never settles


def test_root_locus_map_matches_the_closed_loop_poles():
    kps = np.array([0.0, 2.0, 8.0, 15.0, 25.0])
    loci = an.root_locus(2.0, kps)
    assert loci.shape == (5, 2)
    for kp, row in zip(kps, loci, strict=True):
        np.testing.assert_allclose(np.sort_complex(row), an.closed_loop_poles(kp, 2.0), atol=1e-9)


def test_plots_draw_something():
    ax = an.plot_root_locus(2.0, mark=(8.0,))
    assert len(ax.get_lines()) >= 3
    ax = an.plot_stability_region(mark=((8, 2),), n=50)
    assert ax.get_xlabel().startswith("Kp")
    ax_h, ax_w = an.plot_step_responses([(8, 2), (2, 0)], omega_max=2.84)
    assert len(ax_h.get_lines()) == 3  # two responses and the set point
    assert max(np.max(np.abs(line.get_ydata())) for line in ax_w.get_lines()) == pytest.approx(2.84)


@pytest.mark.parametrize(
    "call",
    [
        lambda: an.plant(T=0),
        lambda: an.pd_controller(float("nan"), 1),
        lambda: an.closed_loop_poles("fast", 1),
        lambda: an.step_response(8, 2, duration=-1),
        lambda: an.saturated_step_response(8, 2, omega_max=0),
        lambda: an.gain_margin(ct.tf([1], [1, 1])),
    ],
)
def test_bad_input_raises_input_error(call):
    with pytest.raises(InputError):
        call()


def test_simulated_turn_reaches_the_set_point_and_logs_each_tick():
    sim = an.simulated_turn(2, 0.5, duration=4.0)
    assert len(sim.t) == 41
    assert sim.heading[0] == pytest.approx(0.0)
    assert sim.heading[-1] == pytest.approx(math.pi / 2, abs=0.01)
    # The first command is the seed's (Kp + Kd) e from previous_error = 0.
    assert sim.omega[0] == pytest.approx(2.5 * math.pi / 2)


def test_burger_turn_matches_the_clamped_linear_loop():
    """No wheel ramp on the real-robot profile: the clamped linear loop predicts it to ~2 deg."""
    cmp = an.compare_turn(8, 2, profile="burger")
    assert cmp["rms_clamped"] < math.radians(4)
    assert cmp["rms"] > 3 * cmp["rms_clamped"]  # the unclamped prediction is far off
    assert np.max(np.abs(cmp["simulated"].omega)) > 2.84  # the PD asks for more than it gets


def test_gazebo_wheel_ramp_makes_brisk_gains_overshoot():
    """Linear theory: no overshoot for Kp=8, Kd=2. Gazebo's 1 m/s^2 wheel ramp adds lag."""
    cmp = an.compare_turn(8, 2, profile="gazebo")
    assert cmp["overshoot_linear"] == pytest.approx(0.0, abs=1e-9)
    assert cmp["overshoot_simulated"] > 0.3
    gentle = an.compare_turn(1, 0, profile="gazebo")
    assert gentle["rms"] < math.radians(5)
    assert gentle["rms"] < cmp["rms"] / 5


def test_stability_region_labels_never_overlap_or_cover_a_marker():
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from matplotlib.transforms import Bbox

    from turtlesim2d.plotting import label_points

    marks = ((1.0, 0.0), (2.0, 0.5), (4.0, 1.0), (8.0, 2.0), (10.0, 0.0), (15.0, 2.0),
             (12.0, 4.0), (0.5, 0.0))
    for size in ((6.5, 4.5), (4.0, 3.0)):
        fig = Figure(figsize=size, layout="constrained")
        ax = an.plot_stability_region(mark=marks, ax=fig.add_subplot())
        fig.savefig(io.BytesIO(), format="png")
        (labels,) = [a for a in ax.get_children() if hasattr(a, "boxes")]
        boxes = labels.boxes
        assert len(boxes) == len(marks)
        for i, a in enumerate(boxes):
            assert ax.bbox.x0 <= a.x0 and a.x1 <= ax.bbox.x1
            assert ax.bbox.y0 <= a.y0 and a.y1 <= ax.bbox.y1
            for b in boxes[i + 1 :]:
                assert not a.overlaps(b), size
            for x, y in ax.transData.transform(np.asarray(marks)):
                assert not a.overlaps(Bbox.from_bounds(x - 3, y - 3, 6, 6)), size
    with pytest.raises(InputError, match="one label per point"):
        label_points(ax, [(1.0, 2.0)], [])


def test_step_response_legend_is_below_the_curves():
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.5, 5.0), layout="constrained")
    canvas = FigureCanvasAgg(fig)
    axes = fig.subplots(2, 1, sharex=True)
    an.plot_step_responses([(1.0, 0.0), (2.0, 0.5), (15.0, 2.0)], axes=axes)
    canvas.draw()
    renderer = canvas.get_renderer()
    legend = axes[1].get_legend()
    assert axes[0].get_legend() is None and len(legend.texts) == 3
    assert legend.get_window_extent(renderer).y1 <= axes[1].bbox.y0

"""The science of the studies (rollsphere.studies): convergence order with unequal refinement
ratios, Richardson extrapolation, Pareto front, stability classification, validation table."""
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rollsphere import studies

PAPER = Path(__file__).resolve().parents[1] / "config" / "scenes" / "paper.yaml"


def synthetic(h, f_star=2.0, c=0.7, p=2.0):
    return f_star + c * np.asarray(h, dtype=float) ** p


@pytest.mark.parametrize("p", [0.5, 1.0, 2.0, 3.0, 4.5])
@pytest.mark.parametrize("levels", [(1 / 16, 1 / 24, 1 / 32), (1 / 12, 1 / 16, 1 / 24),
                                    (0.5, 0.25, 0.125), (0.4, 0.31, 0.05)])
def test_observed_order_recovers_a_known_order_for_any_ratios(p, levels):
    f = synthetic(levels, p=p)
    assert studies.observed_order(levels, f) == pytest.approx(p, rel=1e-9)
    r = studies.richardson(levels, f)
    assert r.kind == "monotone"
    assert r.order == pytest.approx(p, rel=1e-9)
    assert r.extrapolated == pytest.approx(2.0, rel=1e-10)


def test_constant_ratio_matches_the_closed_form():
    h = [0.4, 0.2, 0.1]
    f = [1.3, 1.1, 1.04]
    closed = math.log((f[1] - f[0]) / (f[2] - f[1])) / math.log(2.0)
    assert studies.observed_order(h, f) == pytest.approx(closed, rel=1e-12)


def test_order_is_independent_of_level_order_sign_and_offset():
    h = np.array([1 / 16, 1 / 24, 1 / 32])
    f = -5.0 - 3.0 * h ** 1.7
    shuffled = [2, 0, 1]
    assert studies.observed_order(h[shuffled], f[shuffled]) == pytest.approx(1.7, rel=1e-9)
    assert studies.richardson(h, f).extrapolated == pytest.approx(-5.0, rel=1e-10)


def test_richardson_uses_the_three_finest_of_four_levels():
    h = np.array([1 / 12, 1 / 16, 1 / 24, 1 / 32])
    f = synthetic(h, p=2.0)
    f[0] += 0.5  # the coarsest level is off the asymptotic range: it must not matter
    r = studies.richardson(h, f)
    assert r.order == pytest.approx(2.0, rel=1e-9)
    assert r.extrapolated == pytest.approx(2.0, rel=1e-10)
    # GCI of the finest level: 1.25 |f3 - f2| / (r^p - 1) / |f3|
    f2, f3 = f[2], f[3]
    assert r.gci_fine == pytest.approx(1.25 * abs(f3 - f2) / ((32 / 24) ** 2 - 1) / abs(f3))


def test_oscillatory_divergent_exact_and_degenerate_cases():
    h = [0.3, 0.2, 0.1]
    osc = studies.richardson(h, [1.0, 1.2, 1.1])
    assert osc.kind == "oscillatory" and math.isnan(osc.order) and math.isnan(osc.extrapolated)
    assert osc.reference == 1.1  # the finest level stands in
    div = studies.richardson([0.4, 0.2, 0.1], [1.0, 1.1, 1.3])  # differences grow: p = -1
    assert div.kind == "divergent" and div.order == pytest.approx(-1.0)
    assert math.isnan(div.extrapolated) and div.reference == 1.3
    exact = studies.richardson(h, [2.0, 2.0, 2.0])
    assert exact.kind == "exact" and exact.reference == 2.0
    deg = studies.richardson(h, [1.0, 1.5, 1.5])
    assert deg.kind == "degenerate" and deg.reference == 1.5
    assert studies.richardson(h, [1.0, math.nan, 1.0]).kind == "degenerate"


def test_bad_levels_are_rejected():
    with pytest.raises(ValueError, match="three levels"):
        studies.observed_order([0.2, 0.1], [1.0, 1.1])
    with pytest.raises(ValueError, match="distinct"):
        studies.richardson([0.2, 0.2, 0.1], [1.0, 1.1, 1.2])
    with pytest.raises(ValueError, match="at least three"):
        studies.richardson([0.2, 0.1], [1.0, 1.1])


def test_convergence_table_errors_and_orders():
    cpd = np.array([12, 16, 24, 32.0])
    h = 1 / cpd
    levels = pd.DataFrame({"h": h, "a": 1.0 + 0.3 * h ** 2, "b": -2.0 + 5.0 * h ** 1.0})
    errors, orders = studies.convergence(levels, "h", ["a", "b"])
    o = orders.set_index("quantity")
    assert o.loc["a", "order"] == pytest.approx(2.0, rel=1e-8)
    assert o.loc["b", "order"] == pytest.approx(1.0, rel=1e-8)
    assert o.loc["b", "extrapolated"] == pytest.approx(-2.0, rel=1e-10)
    # coarse to fine, errors against f*
    assert list(errors["h"]) == sorted(h, reverse=True)
    np.testing.assert_allclose(errors["a_error"], 0.3 * errors["h"] ** 2, rtol=1e-6, atol=1e-15)
    np.testing.assert_allclose(errors["b_rel_error"], 5.0 * errors["h"] / 2.0, rtol=1e-8)


def test_combined_reference_adds_the_temporal_error():
    # f(h, dt) = 1 + h^2 + dt: space sweep at dt = 0.1 extrapolates to 1.1, time sweep at h = 0.2
    # to 1.04; the shared run (h = 0.2, dt = 0.1) is 1.14; the continuum value is 1.
    assert studies.combined_reference(1.1, 1.04, 1.14) == pytest.approx(1.0)
    assert studies.combined_reference(1.1, math.nan, 1.14) == 1.1


def test_pareto_front():
    cost = [1, 2, 3, 4, 5, 2, np.nan]
    err = [0.5, 0.2, 0.3, 0.1, 0.1, 0.2, 0.01]
    front = studies.pareto_front(cost, err)
    # (3, 0.3) dominated by (2, 0.2); (5, 0.1) by (4, 0.1); the two (2, 0.2) tie and both stay
    assert front.tolist() == [True, True, False, True, False, True, False]


def test_summary_paths_and_measured_values():
    s = {"bulk_velocity": 0.7, "particles": [{"velocity": [0.5, -0.02, 0.0],
                                             "angular_velocity": [0, 0, -1.7]}],
         "reference": {"u_ref": 2.0}, "name": "x", "flag": True}
    assert studies.summary_value(s, "particles.0.velocity.1") == -0.02
    assert studies.summary_value(s, "particles.1.velocity.0") is None
    assert studies.summary_value(s, "name") is None and studies.summary_value(s, "flag") is None
    assert studies.summary_value(s, "nope.x") is None
    assert studies.measured_value(s, "omega_p") == -1.7
    assert studies.measured_value(s, "abs(particles.0.velocity.1)") == 0.02
    assert studies.measured_value(s, "-u_p / reference.u_ref") == -0.25
    assert studies.measured_value(s, "terminal velocity") is None
    q = studies.run_quantities(s, ["u_p", "F_hx"])
    assert q["u_p"] == 0.5 and math.isnan(q["F_hx"])
    # a top-level name that holds a dot (a run.h5 measure merged into the summary)
    assert studies.measured_value(dict(s, **{"e_0.1D": 0.38}), "e_0.1D") == 0.38
    assert studies.measured_value(dict(s, **{"e_0.1D": 0.38}), "-e_0.1D / 2") == -0.19


def test_validation_rows():
    s = {"particles": [{"velocity": [0.0, -0.1, 0.0]}]}
    entries = [
        {"quantity": "abs(particles.0.velocity.1)", "value": 0.102, "tolerance": 0.05, "source": "S"},
        {"quantity": "particles.0.velocity.1", "value": -0.2, "tolerance": 0.01, "relative": False,
         "source": "S"},
        {"quantity": "restitution coefficient", "value": 0.9, "tolerance": 0.1, "source": "S"},
        {"quantity": "u_p", "value": 0.0, "source": "S"},
    ]
    rows = studies.validation_rows("scene", entries, s)
    assert [r["status"] for r in rows] == ["pass", "fail", "not measured", "measured"]
    assert rows[0]["deviation"] == pytest.approx(0.002 / 0.102)
    assert rows[1]["deviation"] == pytest.approx(0.1)
    assert math.isnan(rows[2]["measured"])


def test_classify():
    ok = np.zeros((1, 3))
    assert studies.classify(False, ok, ok, 10.0) == "stable"
    assert studies.classify(True, ok, ok, 10.0) == "unstable"
    assert studies.classify(False, [[np.nan, 0, 0]], ok, 10.0) == "unstable"
    assert studies.classify(False, ok, [[0, 0, np.inf]], 10.0) == "unstable"
    assert studies.classify(False, [[11.0, 0, 0]], ok, 10.0) == "unstable"
    assert studies.classify(False, ok, [[0, 0, 50.0]], 10.0) == "stable"  # omega is not a velocity
    assert studies.classify(False, ok, ok, 10.0, failed=True) == "failed"


def test_stability_overrides_and_a_short_case():
    from rollsphere.scene import load_scene

    sets = studies.stability_overrides(6, 0.5, 2.1, "integrated")
    assert "gravity={}" in sets and "particles.0.position_in_diameters=[1, 1, 1]" in sets
    scene = load_scene(PAPER, sets)
    assert not np.any(scene["gravity"])
    res = studies.stability_case(scene, steps=3)
    assert res["status"] == "stable" and res["steps"] == 3 and math.isfinite(res["max_velocity"])
    # a light sphere with a rigid inner fluid is violently unstable (Uhlmann's scheme)
    light = load_scene(PAPER, studies.stability_overrides(6, 0.5, 0.3, "rigid"))
    res = studies.stability_case(light, steps=20)
    assert res["status"] == "unstable" and res["steps"] < 20 and res["message"]


def test_free_text_validation_quantities():
    s = {"particles": [{"velocity": [-0.98, 0.01, 0.0], "angular_velocity": [0, 0, -0.04]}],
         "blow_up": 0}
    m = studies.measured_value
    assert m(s, "terminal_velocity = -particles[0].velocity_x at t_end (frame of the walls)") == 0.98
    assert m(s, "blow_up = 1 if the run ends with BlowUpError (exit status 3), else 0") == 0
    assert m(s, "particles[0].velocity_y") == 0.01
    assert m(s, "particles.0.velocity.0 / 2") == -0.49
    for text in ("omega_ratio = particles[0].angular_velocity_z / (-G/2) at t_end, G = (u_top)/ly",
                 "particles[0].velocity_x / U_wall at t_end", "wall_deficit = 1 - omega_ratio",
                 "e_0.1D", "2", "-3 / 4"):
        assert m(s, text) is None, text


def test_a_monotone_order_below_one_half_is_no_reference_for_the_errors():
    """f* of an observed order 0.2 lies far beyond the levels (the last difference times
    1/(1.5^0.2 - 1) = 11.8 at a ratio of 1.5): the order and f* are reported, the errors are taken
    against the finest level, as for the non-monotone kinds. At order 1 f* stays the reference."""
    levels = (1 / 16, 1 / 24, 1 / 36)
    slow = studies.richardson(levels, synthetic(levels, p=0.2))
    assert slow.kind == "monotone" and slow.order == pytest.approx(0.2, rel=1e-9)
    assert slow.extrapolated == pytest.approx(2.0, rel=1e-10)
    assert slow.reference == synthetic(levels, p=0.2)[-1]
    fast = studies.richardson(levels, synthetic(levels, p=1.0))
    assert fast.reference == pytest.approx(2.0, rel=1e-10)

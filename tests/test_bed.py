"""Beds as scenes (issue 17): the settled bed is a function of the scene, its grains rest without
overlap, bad bed sections are refused naming the key; the partner clearance by cell lists equals
the all-pairs rule; the lubrication's stability limit; a bed run restarts bitwise."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rollsphere.dynamics.collisions import CollisionParams, integrate
from rollsphere.dynamics.collisions.model import CollisionModel
from rollsphere.dynamics.ibm import PARTNER_CLEARANCE, ImmersedBoundary
from rollsphere.discrete.grid import Grid
from rollsphere.scene import bed as bedmod
from rollsphere.scene.load import SceneError
from rollsphere.io.runfile import read_run
from rollsphere.scene.resolve import load_scene

from test_restart import assert_bitwise_equal

REPO = Path(__file__).resolve().parents[1]
SCENE = str(REPO / "config/scenes/bed.yaml")
# 16 grains on a 4 D x 4 D floor at 6 cells per diameter: about one layer
SMALL = ["domain.size_in_diameters=[4,6,4]", "grid.cells_per_diameter=6", "bed.count=16",
         "bed.diameter=0.16666666666666666", "bed.settle.loose_fraction=0.2"]


def small_scene(*extra):
    return load_scene(SCENE, SMALL + list(extra))


@pytest.fixture(scope="module")
def small_bed():
    return bedmod.build_bed(small_scene())


def test_bed_is_settled_and_resting(small_bed):
    b, s = small_bed, small_scene()
    r = b["diameter"] / 2
    assert b["position"].shape == (16, 3)
    assert b["max_speed"] < s["bed"]["settle"]["rest_speed"]
    # resting contacts overlap by the gravity floor's 1e-3 R_p under a grain's weight, a few
    # times that under a column of grains; nothing more
    assert 0.0 < b["max_overlap"] < 5e-3
    assert np.all(b["position"][:, 1] > r * (1 - 5e-3))
    # every grain rests on the wall or on others: none floats above the loose column's floor
    assert b["bed_height"] < 3 * b["diameter"].max()
    # the fixed layer: grains closer than 0.1 R_p to the wall
    low = b["position"][:, 1] - r < bedmod.FIXED_GAP * r
    assert low.any() and np.array_equal(b["motion"] == "fixed", low)


def test_bed_is_a_function_of_the_scene(small_bed):
    bedmod._CACHE.clear()
    again = bedmod.build_bed(small_scene())
    assert np.array_equal(again["position"], small_bed["position"])
    other = bedmod.build_bed(small_scene("bed.seed=2"))
    assert not np.allclose(other["position"], small_bed["position"])


def test_bed_diameter_spread_is_uniform_within_bounds():
    s = small_scene("bed.diameter_spread=0.2", "bed.count=12", "grid.cells_per_diameter=8")
    d = bedmod.build_bed(s)["diameter"]
    d0 = s["bed"]["diameter"]
    assert np.all(d >= 0.8 * d0) and np.all(d <= 1.2 * d0) and d.std() > 0.02 * d0


@pytest.mark.parametrize("sets, key", [
    (["bed.count=400"], "bed.count"),
    (["bed.diameter_spread=0.4"], "bed.diameter_spread"),  # 3.6 cells per diameter
    (["gravity={vector: [0, 0, 0]}"], "bed: the grains settle"),
    (["gravity={vector: [0, 1, 0]}"], "bed: the grains settle"),
    (["particles=[{diameter: 0.1, density_ratio: 2, position: [0.1, 0.1, 0.1]}]"], "bed: give either"),
    (["bed.density_ratio=1.0", "gravity.reference_density_ratio=2.5"], "bed.density_ratio"),
    (["bed.settle.max_time=0.5"], "bed.settle.max_time"),
])
def test_bad_bed_is_refused_naming_the_key(sets, key):
    with pytest.raises(SceneError) as err:
        s = small_scene(*sets)
        bedmod.build_bed(s)
    msg = str(err.value)
    assert key in msg and "allowed" in msg and "\n" not in msg


def brute_force_active(ib, x):
    """The partner clearance by all pairs: a marker is off within R_q + 3 h of another centre."""
    g = ib.grid
    d = ib.xm[:, None, :] - x[None, :, :]
    d[..., 0] -= g.lx * np.round(d[..., 0] / g.lx)
    d[..., 2] -= g.lz * np.round(d[..., 2] / g.lz)
    near = (d ** 2).sum(axis=2) < (ib.radius[None, :] + PARTNER_CLEARANCE * ib.h) ** 2
    near[np.arange(len(ib.owner)), ib.owner] = False
    c = ib.wall_clearance * ib.h
    wall = (ib.xm[:, 1] >= c) & (ib.xm[:, 1] <= g.ly - c)
    return wall & ~near.any(axis=1)


def test_partner_clearance_by_cell_lists_equals_all_pairs(small_bed):
    s = small_scene()
    g = Grid(s["grid"]["nx"], s["grid"]["ny"], s["grid"]["nz"], s["domain"]["lx"],
             s["domain"]["ly"], s["domain"]["lz"])
    rng = np.random.default_rng(5)
    x = small_bed["position"].copy()
    ib = ImmersedBoundary(g, small_bed["diameter"] / 2, 1.0)
    for trial in range(3):  # the settled bed, then jittered copies (crossing the periodic faces)
        ib.place(x, np.zeros_like(x), np.zeros_like(x))
        expected = brute_force_active(ib, x)
        assert np.array_equal(ib.active, expected)
        assert 0 < (~ib.active).sum() < ib.active.size
        x = x + rng.normal(0, 0.3, x.shape) * small_bed["diameter"][:, None]
        x[:, 0] %= g.lx
        x[:, 2] %= g.lz
        x[:, 1] = np.clip(x[:, 1], 0.2, 0.8)


def _pair_at_gap(stability, gap_over_r, n_sub, span=0.01):
    """Two grains approaching along x at a gap of gap_over_r R: their velocities after ``span``."""
    prm = CollisionParams(mu_f=0.1, rho_f=1.0, h=0.02, gravity=1.0, e_dry=0.97,
                          tangential_lubrication=False, lubrication_stability=stability)
    r = np.array([0.05, 0.05])
    m = 2.5 * 4 / 3 * np.pi * r ** 3
    model = CollisionModel(prm, r, m, 0.4 * m * r ** 2, np.ones(2, bool), 1.0, 1.0, 1.0)
    x = np.array([[0.4, 0.5, 0.5], [0.5 + gap_over_r * 0.05, 0.5, 0.5]])
    u = np.array([[0.01, 0.0, 0.0], [-0.01, 0.0, 0.0]])
    z = np.zeros((2, 3))
    # the limit takes the scene's sub-step, dt/15 with the default sub-steps: dt such that it is
    # this integration's span/n_sub
    dt = 15 * span / n_sub
    res = integrate(model, 0.0, dt, span, n_sub, x, u, z, z, z, m, 0.4 * m * r ** 2,
                    np.ones(2, bool))
    return res["u"]


def test_lubrication_stability_limit():
    # an unresolved film (the sub-step 1e-3 beside a viscous time m_eff zeta_min / (6 pi mu
    # R_eff^2) of 3e-5): the explicit sub-steps overshoot, and a film that can only resist the
    # approach throws the grains apart at 29 times their approach speed; with the limit the
    # approach stops
    u_off = _pair_at_gap(False, 0.01, 10)
    u_on = _pair_at_gap(True, 0.01, 10)
    assert np.abs(u_off).max() > 0.1
    assert 0.0 <= u_on[0, 0] < 0.01 and np.abs(u_on).max() <= 0.01
    # a resolved film (gap 0.3 R, 400 sub-steps): the limit changes the motion by no more than its
    # factor's distance from 1
    a = _pair_at_gap(False, 0.3, 400)
    b = _pair_at_gap(True, 0.3, 400)
    assert np.allclose(a, b, rtol=5e-3, atol=0) and not np.array_equal(a, b)


def test_lubrication_stability_limit_tangential():
    """A grain spinning at 1e-3 R above the wall: the rotational resistance of F_lt (rate 8 pi mu
    R^3 L C_p / I = 330 here) against sub-steps of 1e-2 (3.3 times the rate's time) reverses and
    amplifies the spin; with the limit it decays without reversing."""
    def spin(stability):
        prm = CollisionParams(mu_f=0.1, rho_f=1.0, h=0.02, gravity=1.0, e_dry=0.97,
                              lubrication_stability=stability)
        r = np.array([0.05])
        m = 2.5 * 4 / 3 * np.pi * r ** 3
        model = CollisionModel(prm, r, m, 0.4 * m * r ** 2, np.ones(1, bool), 1.0, 1.0, 1.0)
        x = np.array([[0.5, 0.05 * 1.001, 0.5]])
        w = np.array([[0.0, 0.0, 1.0]])
        z = np.zeros((1, 3))
        res = integrate(model, 0.0, 15 * 1e-2, 1e-1, 10, x, z, w, z, z, m, 0.4 * m * r ** 2,
                        np.ones(1, bool))
        return res["omega"][0, 2]

    assert abs(spin(False)) > 1.0
    assert 0.0 <= spin(True) < 1.0


def test_pair_list_gives_the_forces_of_a_search_at_every_evaluation(small_bed):
    """The Verlet list of a span (``integrator._integrate``) against the same Heun sub-steps with
    the pair search at every force evaluation: bitwise the same state and records, with the grains
    thrown at each other fast enough that the list is rebuilt within the span."""
    from rollsphere.dynamics.collisions.contact import _advance
    from rollsphere.dynamics.collisions.integrator import (_forces, _heun_correct, _heun_predict,
                                                           _integrate)
    from rollsphere.dynamics.collisions.model import _params

    s = small_scene()
    d = s["domain"]
    r = small_bed["diameter"] / 2
    n = r.size
    m = 2.5 * 4 / 3 * np.pi * r ** 3
    inertia = 0.4 * m * r ** 2
    free = np.ones(n, bool)
    prm = _params(s, d["lx"] / s["grid"]["nx"])
    rng = np.random.default_rng(3)
    x0 = small_bed["position"].copy()
    u0 = rng.normal(0, 2.0, (n, 3))
    w0 = rng.normal(0, 5.0, (n, 3))
    f_ext = np.zeros((n, 3))
    f_ext[:, 1] = -m
    args = (1 / m, 1 / inertia, free)

    def fresh():
        return CollisionModel(prm, r, m, inertia, free, d["lx"], d["ly"], d["lz"])

    a = fresh()
    ka = a._kernel_args()
    xa, ua, wa, *_, rfa, ria, searches = _integrate(0.0, 0.01, 0.02, 40, x0, u0, w0, f_ext,
                                                    f_ext * 0, *args, *ka)
    b = fresh()
    kb = b._kernel_args()
    consts, rf, ri, reach, search = kb[:11], kb[11], kb[12], kb[13], kb[14]
    x, u, w, delta = x0, u0, w0, 0.02 / 40
    acc_f, acc_t = np.zeros((n, 3)), np.zeros((n, 3))
    for i in range(40):
        rf, ri, F0, T0, *_ = _forces(i * delta, 0.01, x, u, w, *consts, rf, ri, reach, search)
        x1, u1, w1 = _heun_predict(delta, x, u, w, f_ext, f_ext * 0, F0, T0, *args)
        rf, ri, F1, T1, *_ = _forces((i + 1) * delta, 0.01, x1, u1, w1, *consts, rf, ri, reach,
                                     search)
        x, u, w = _heun_correct(delta, x, u, w, f_ext, f_ext * 0, F0, T0, F1, T1, *args, d["lx"],
                                d["lz"], acc_f, acc_t)
        rf, ri = _advance(delta, x, u, w, r, d["lx"], d["ly"], d["lz"], consts[9], consts[10], rf,
                          ri, reach)
    moved = np.sqrt(((x - x0) ** 2).sum(axis=1)).max()
    assert moved > 0.05 * r.min()  # more than the half skin: the list was rebuilt
    assert 2 <= searches < 80  # one search, rebuilt, but not once per force evaluation
    assert ri[:, 2].sum() > 0  # contacts happened
    for got, want in ((xa, x), (ua, u), (wa, w), (rfa, rf), (ria, ri)):
        assert np.array_equal(got, want)


def test_bed_run_restarts_bitwise(tmp_path):
    # the averaging window (one merged ledger record) starts before the checkpoint the run
    # resumes from, so the half-filled record is checkpointed too
    sets = SMALL + ["time.t_end=0.15", "output.checkpoint_every=4", "output.history_every=1",
                    "budgets.average_from=0.05"]

    def run(out, *extra, env=None):
        cmd = [sys.executable, "-m", "rollsphere", "run", SCENE, "--out", str(out), "--quiet"]
        for s in sets:
            cmd += ["--set", s]
        return subprocess.run(cmd + list(extra), capture_output=True, text=True,
                              env=dict(os.environ, **(env or {})))

    ref = tmp_path / "ref"
    res = run(ref)
    assert res.returncode == 0, res.stderr
    # killed (SIGKILL) in the middle of the run, after its first checkpoint, then resumed
    part = tmp_path / "part"
    res = run(part, env={"ROLLSPHERE_KILL_AT": "step:14"})
    assert res.returncode == -9 and (part / "checkpoint.h5").exists(), res.stderr
    res = run(part, "--resume")
    assert res.returncode == 0, res.stderr
    assert_bitwise_equal(ref / "run.h5", part / "run.h5")
    import json

    bed = json.loads((ref / "summary.json").read_text())["bed"]
    assert bed["grains"] == 16 and bed["max_speed"] < 1e-3 and 0 < bed["fixed"] < 16


def test_average_from_sums_the_window_into_one_record():
    """budgets.average_from: the one record of the window holds the sums of the steps that start
    in it (the same steps recorded one by one), start states from the first, end states from the
    last; the steps before it stay out."""
    from rollsphere.dynamics.simulation import Simulation

    sets = ["time.t_end=0.3", "collisions.enabled=false"]
    one_by_one = Simulation(small_scene(*sets, "budgets.window_steps=100"))
    merged = Simulation(small_scene(*sets, "budgets.average_from=0.12"))
    for sim in (one_by_one, merged):
        while sim.time < sim.scene["time"]["t_end"] * (1 - 1e-14):
            sim.step(sim.next_dt())
    recs = [r for r in one_by_one.ledger.records if r["time_start"][0] >= 0.12]
    (window,) = merged.ledger.records
    assert len(recs) >= 3 and window["merged_steps"][0] == len(recs)
    assert window["time_start"][0] == recs[0]["time_start"][0]
    for k in ("u_end", "momentum_end", "time_end", "position_end"):
        assert np.array_equal(window[k], recs[-1][k]), k
    for k in ("u_start", "momentum_start"):
        assert np.array_equal(window[k], recs[0][k]), k
    for k in ("viscous", "convective", "ibm", "body", "duration", "impulse_ibm", "rows_ibm",
              "rows_solid", "rows_inner"):
        total = sum(r[k] for r in recs)
        assert np.allclose(window[k], total, rtol=1e-12, atol=1e-15 * np.abs(total).max()), k


def test_history_particles_thins_the_forces_and_histories_are_compressed(tmp_path):
    # output.history_particles keeps the forces of the listed grains only: the same numbers as
    # the columns of a full history, the state of every grain, and the datasets chunked and
    # compressed (io.runfile.write_history)
    import h5py

    def run(out, *sets):
        cmd = [sys.executable, "-m", "rollsphere", "run", SCENE, "--out", str(out), "--quiet"]
        for s in SMALL + ["time.t_end=0.05", "output.history_every=1", *sets]:
            cmd += ["--set", s]
        res = subprocess.run(cmd, capture_output=True, text=True)
        assert res.returncode == 0, res.stderr
        return read_run(out / "run.h5")["particles"]

    full = run(tmp_path / "full", "output.history_particles=all")
    thin = run(tmp_path / "thin", "output.history_particles=[2, 7]")
    assert list(thin["attrs"]["force_particles"]) == [2, 7]
    assert list(full["attrs"]["force_particles"]) == list(range(16))
    for name in ("position", "velocity", "angular_velocity", "wall_contact", "time"):
        assert np.array_equal(full[name], thin[name]), name
    for name in ("force_hydro", "torque_collision", "force_collision_normal"):
        assert thin[name].shape[1] == 2
        assert np.array_equal(full[name][:, [2, 7]], thin[name]), name
    with h5py.File(tmp_path / "thin" / "run.h5") as f:
        ds = f["particles/velocity"]
        assert ds.chunks is not None and ds.compression == "gzip" and ds.shuffle
    import json

    rolling = [p["rolling"] for p in json.loads((tmp_path / "thin" / "summary.json").read_text())[
        "particles"]]
    full_rolling = [p["rolling"] for p in json.loads((tmp_path / "full" / "summary.json").read_text())[
        "particles"]]
    assert rolling[2] == full_rolling[2]
    assert rolling[3]["in_contact"]["force_ratio_tangential_normal"] is None
    assert rolling[3]["in_contact"]["rolling_ratio"] == full_rolling[3]["in_contact"]["rolling_ratio"]


def test_history_particles_out_of_range_is_refused():
    with pytest.raises(SceneError, match=r"output.history_particles: index 16 \(allowed: 0 to 15"):
        small_scene("output.history_particles=[3, 16]")


def test_flow_rate_fits_recover_a_cubic_law_with_a_threshold():
    # synthetic flow rates: q = A (theta - theta_c)^3 above theta_c = 0.12 (the law of
    # Aussillous et al. 2013 / Kidanemariam & Uhlmann 2014), and one run below the threshold
    from rollsphere.analysis.bed import flow_rate_fits

    theta = np.array([0.1, 0.2, 0.3, 0.5, 0.8])
    q = np.where(theta > 0.12, 0.7 * np.clip(theta - 0.12, 0, None) ** 3, 1e-6)
    fit = flow_rate_fits(theta, q, mobile=theta > 0.12)
    assert fit["mobile_runs"] == 4
    assert fit["threshold"] == pytest.approx(0.12, rel=1e-10)
    assert fit["cubic_prefactor"] == pytest.approx(0.7, rel=1e-10)
    assert 3.0 < fit["exponent"] < 6.0  # a threshold steepens the apparent power law
    pure = flow_rate_fits(theta[1:], 2.0 * theta[1:] ** 3)
    assert pure["exponent"] == pytest.approx(3.0, rel=1e-12)
    assert pure["prefactor"] == pytest.approx(2.0, rel=1e-10)
    assert pure["threshold"] == pytest.approx(0.0, abs=1e-12)
    assert np.isnan(flow_rate_fits(theta[:2], q[:2], mobile=[False, True])["exponent"])


def test_resume_keeps_or_cuts_the_history_particles_but_cannot_add_one():
    # the history's force columns are the listed particles': a resume may keep the list or cut
    # it down to some of them (the columns are sliced), not add a particle
    from rollsphere.dynamics.simulation import Simulation

    sim = Simulation(small_scene("output.history_particles=[1, 4]", "time.t_end=0.01"))
    sim.step(sim.stable_dt())
    sim.record_history()
    state = sim.state_dict()
    assert list(state["history_force_particles"]) == [1, 4]
    same = Simulation(small_scene("output.history_particles=[1, 4]", "time.t_end=0.01"))
    same.load_state_dict(state)
    assert np.shape(same.history["force_hydro"][0]) == (2, 3)
    cut = Simulation(small_scene("output.history_particles=[4]", "time.t_end=0.01"))
    cut.load_state_dict(state)
    assert np.array_equal(cut.history["force_hydro"][0], sim.history["force_hydro"][0][1:])
    other = Simulation(small_scene("output.history_particles=[1, 5]", "time.t_end=0.01"))
    with pytest.raises(ValueError, match=r"output.history_particles: \[1, 5\] is not in the "
                                         r"checkpoint's \[1, 4\] \(allowed: the checkpoint's"):
        other.load_state_dict(state)
    old = {k: v for k, v in state.items() if k != "history_force_particles"}
    # a checkpoint from before the list held every particle's forces: these 2 columns do not fit
    with pytest.raises(ValueError, match=r"output.history_particles: the checkpoint's force "
                                         r"history has 2 particle columns, its list 16"):
        Simulation(small_scene("output.history_particles=all")).load_state_dict(old)

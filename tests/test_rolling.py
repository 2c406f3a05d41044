"""The rolling state of summary.json (issue 13, `particles[i].rolling`, dynamics/rolling.py): the
sign convention of the slip velocity and the rolling ratio, stick/slide and the rolling onset
from a history, and the keys of a real run's summary."""
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rollsphere.dynamics import rolling
from rollsphere.dynamics.simulation import Simulation
from rollsphere.scene import load_scene, resolve
from rollsphere.studies import QUANTITIES, convergence, non_monotone_text, richardson, run_quantities

REPO = Path(__file__).resolve().parents[1]
AT_REST = (0.0, 0.0)
WALLS = {"bottom": AT_REST, "top": AT_REST}


def test_rolling_without_slip_on_the_bottom_wall_has_zero_slip_and_ratio_one():
    """u_p = (U, 0, 0), omega = (0, 0, -U/R): the contact point at the bottom does not move."""
    R, U = 0.25, 0.3
    slip = rolling.slip_velocity([U, 0, 0], [0, 0, -U / R], R, "bottom", AT_REST)
    assert np.abs(slip).max() < 1e-15
    assert rolling.rolling_ratio([U, 0, 0], slip, AT_REST) == pytest.approx(1.0, abs=1e-15)
    assert rolling.is_rolling([U, 0, 0], slip, AT_REST)
    # the other sense of rotation slips at 2U (ratio -1); no rotation slides at U (ratio 0)
    back = rolling.slip_velocity([U, 0, 0], [0, 0, U / R], R, "bottom", AT_REST)
    assert back[0] == pytest.approx(2 * U)
    assert rolling.rolling_ratio([U, 0, 0], back, AT_REST) == pytest.approx(-1.0)
    still = rolling.slip_velocity([U, 0, 0], [0, 0, 0], R, "bottom", AT_REST)
    assert still[0] == U and rolling.rolling_ratio([U, 0, 0], still, AT_REST) == 0.0
    assert not rolling.is_rolling([U, 0, 0], back, AT_REST)
    # spanwise: rolling in +z on the bottom wall has omega_x = +W/R
    W = 0.2
    assert np.abs(rolling.slip_velocity([0, 0, W], [W / R, 0, 0], R, "bottom", AT_REST)).max() < 1e-15


def test_top_wall_and_moving_wall_conventions():
    """On the top wall the contact point is at +R e_y: rolling in +x there is omega_z = +U/R; a wall
    moving at the particle's speed sees no slip with no rotation."""
    R, U = 0.25, 0.3
    slip = rolling.slip_velocity([U, 0, 0], [0, 0, U / R], R, "top", AT_REST)
    assert np.abs(slip).max() < 1e-15
    moving = (U, 0.0)
    slip = rolling.slip_velocity([U, 0, 0], [0, 0, 0], R, "bottom", moving)
    assert np.abs(slip).max() == 0.0
    assert math.isnan(rolling.rolling_ratio([U, 0, 0], slip, moving))  # no motion relative to it
    assert rolling.nearest_wall(0.24, R, 1.0) == ("bottom", pytest.approx(-0.01))
    assert rolling.nearest_wall(0.8, R, 1.0)[0] == "top"


def test_force_ratio_and_contact_codes():
    assert rolling.force_ratio([0.15, 0, 0], [0, 1.0, 0]) == pytest.approx(0.15)
    assert math.isnan(rolling.force_ratio([0.1, 0, 0], [0, 0, 0]))
    # records: columns p, q, touching, sliding; q < 0 the walls
    rec = np.array([[0, -1, 1, 1],    # particle 0 slides on the bottom wall
                    [1, -1, 0, 0],    # particle 1 only within lubrication range
                    [2, -2, 1, 0],    # particle 2 sticks on the top wall
                    [1, 2, 1, 1]])    # a pair contact is not a wall contact
    codes = rolling.wall_contact_codes(4, rec, q_col=1, p_col=0, touch_col=2, slide_col=3)
    assert codes.tolist() == [rolling.SLIDE, rolling.NO_CONTACT, rolling.STICK, rolling.NO_CONTACT]
    assert rolling.wall_contact_codes(2, None, 1, 0, 2, 3).tolist() == [0, 0]


def _history(u, omega_z, codes, R=0.25):
    m = len(u)
    return {"time": np.arange(m, dtype=float) * 0.1,
            "position": np.tile([1.0, R, 1.0], (m, 1)),
            "velocity": np.c_[u, np.zeros(m), np.zeros(m)],
            "angular_velocity": np.c_[np.zeros(m), np.zeros(m), omega_z],
            "force_collision_normal": np.tile([0.0, 1.0, 0.0], (m, 1)),
            "force_collision_tangential": np.c_[np.where(np.asarray(codes) == 2, -0.15, -0.05),
                                                np.zeros(m), np.zeros(m)],
            "wall_contact": np.asarray(codes)}


def test_history_statistics_sliding_fraction_and_rolling_onset():
    """A sphere that slides, then rolls from t = 0.3 on: sliding fraction over the samples in
    contact after t = 0, and the onset; a relapse at the end leaves no onset."""
    R = 0.25
    u = np.array([0.0, 0.5, 0.5, 0.5, 0.5, 0.5])
    slips = np.array([0.0, 0.2, 0.1, 0.004, 0.001, 0.002])   # below 1 % of 0.5 from t = 0.3
    omega_z = -(u - slips) / R
    codes = [0, 2, 2, 1, 1, 1]
    h = _history(u, omega_z, codes)
    end = dict(x=[1.0, R, 1.0], u=[0.5, 0, 0], omega=[0, 0, -(0.5 - 0.001) / R],
               f_normal=[0, 1.0, 0], f_tangential=[-0.05, 0, 0], contact=rolling.STICK, t_end=0.6)
    s = rolling.particle_rolling_state(radius=R, ly=1.0, wall_velocities=WALLS, history=h, **end)
    assert s["wall"] == "bottom" and s["contact"] == "stick" and s["rolling"]
    assert s["slip_velocity"][0] == pytest.approx(0.001)
    assert s["rolling_ratio"] == pytest.approx(1 - 0.001 / 0.5)
    assert s["force_ratio_tangential_normal"] == pytest.approx(0.05)
    assert s["samples"] == 5  # t = 0 left out
    assert s["contact_fraction"] == 1.0 and s["sliding_fraction"] == pytest.approx(2 / 5)
    assert s["in_contact"]["slip_velocity_x"]["max"] == pytest.approx(0.2)
    assert s["in_contact"]["force_ratio_tangential_normal"]["max"] == pytest.approx(0.15)
    assert s["rolling_since"] == pytest.approx(0.3)
    # slipping again at t_end: it does not roll (sustained means up to t_end)
    slipping = dict(end, omega=[0, 0, -(0.5 - 0.1) / R])
    s = rolling.particle_rolling_state(radius=R, ly=1.0, wall_velocities=WALLS, history=h, **slipping)
    assert not s["rolling"] and s["rolling_since"] is None
    # only the final state rolls: not sustained
    h2 = _history(u, -(u - 0.1) / R, codes)
    s = rolling.particle_rolling_state(radius=R, ly=1.0, wall_velocities=WALLS, history=h2, **end)
    assert s["rolling"] and s["rolling_since"] is None
    # no contact in the history: fractions and statistics are null
    h3 = _history(u, omega_z, [0] * 6)
    s = rolling.particle_rolling_state(radius=R, ly=1.0, wall_velocities=WALLS, history=h3, **end)
    assert s["contact_fraction"] == 0.0 and s["sliding_fraction"] is None
    assert s["in_contact"]["rolling_ratio"] is None


def _prescribed_rolling_run(tmp_path, sign):
    """A prescribed sphere touching the bottom wall, u = (U, 0, 0) and omega_z = sign U/R, a few
    steps through summary.json."""
    U, D = 0.3, 0.5
    scene = resolve({
        "domain": {"size_in_diameters": [2, 2, 2]}, "grid": {"cells_per_diameter": 8},
        "driving": {"re_ref": 10},
        "particles": [{"diameter": D, "density_ratio": 2.1, "position_in_diameters": [1.0, 0.5, 1.0],
                       "motion": "prescribed", "velocity": [U, 0, 0],
                       "angular_velocity": [0, 0, sign * U / (D / 2)]}],
        "time": {"t_end": 0.02}})
    Simulation(scene).run(tmp_path, progress=False)
    return json.loads((tmp_path / "summary.json").read_text())


def test_a_prescribed_rolling_sphere_reports_zero_slip_and_ratio_one(tmp_path):
    s = _prescribed_rolling_run(tmp_path / "roll", -1.0)
    r = s["particles"][0]["rolling"]
    assert r["wall"] == "bottom"
    assert abs(r["slip_velocity"][0]) < 1e-12 and r["rolling_ratio"] == pytest.approx(1.0, abs=1e-12)
    assert r["rolling"] and r["rolling_since"] == 0.0  # from the start
    q = run_quantities(s, ["u_slip", "rolling_ratio"])
    assert abs(q["u_slip"]) < 1e-12 and q["rolling_ratio"] == pytest.approx(1.0, abs=1e-12)
    # the wrong sense of rotation: slip 2U, ratio -1, never rolling
    s = _prescribed_rolling_run(tmp_path / "back", +1.0)
    r = s["particles"][0]["rolling"]
    assert r["slip_velocity"][0] == pytest.approx(0.6) and r["rolling_ratio"] == pytest.approx(-1.0)
    assert not r["rolling"] and r["rolling_since"] is None


def test_a_checkpoint_without_the_contact_history_resumes_with_unknown_samples():
    """A checkpoint written before the contact state was recorded: its samples are unknown (-1),
    left out of the fractions, and the history keeps one row per sample."""
    scene = load_scene(REPO / "config/scenes/paper.yaml",
                       ["grid.cells_per_diameter=8", "time.t_end=0.05", "output.checkpoint_every=0"])
    sim = Simulation(scene)
    for _ in range(2):
        sim.step(sim.next_dt())
    state = {k: v for k, v in sim.state_dict().items() if k != "history/wall_contact"}
    again = Simulation(scene)
    again.load_state_dict(state)
    again.restore_clock(sim.time, sim.step_count, sim.max_divergence)
    assert [c.tolist() for c in again.history["wall_contact"]] == [[rolling.UNKNOWN]] * 3
    again.step(again.next_dt())
    assert len(again.history["wall_contact"]) == len(again.history["time"]) == 4
    r = again.rolling_state()[0]
    assert r["samples"] == 3 and r["contact_fraction"] == 1.0  # from the one known sample


ROLLING_KEYS = {"wall", "gap", "slip_velocity", "rolling_ratio", "force_ratio_tangential_normal",
                "contact", "rolling", "rolling_slip_fraction", "samples", "contact_fraction",
                "sliding_fraction", "in_contact", "rolling_since"}


def test_a_free_sphere_on_the_wall_records_its_contact(tmp_path):
    """The paper's sphere at 16 cells per diameter to 0.1 t_ref: in wall contact at every
    sample, the contact state in the history of run.h5, and |F_c,t|/|F_c,n| at most mu_s. It
    sticks first and slides from about 0.02 t_ref on (issue 13: at kinetic friction for the rest
    of the run), so at t_end the state is "slide" and the force ratio mu_k: the sliding flag and
    the force parts reach the summary. (At 12 cells per diameter, with the retracted markers and
    the fitted resolved gaps of the tangential lubrication, it sticks to 0.3 t_ref at least.)"""
    import h5py

    scene = load_scene(REPO / "config/scenes/paper.yaml",
                       ["grid.cells_per_diameter=16", "time.t_end=0.1", "output.checkpoint_every=0"])
    s = Simulation(scene).run(tmp_path, progress=False)
    r = s["particles"][0]["rolling"]
    assert set(r) == ROLLING_KEYS
    assert set(r["in_contact"]) == {"slip_velocity_x", "rolling_ratio", "force_ratio_tangential_normal"}
    assert r["wall"] == "bottom" and r["contact"] in ("stick", "slide")
    assert r["samples"] == s["steps"] and r["contact_fraction"] == 1.0
    assert 0.0 <= r["sliding_fraction"] <= 1.0
    mu_s, mu_k = scene["collisions"]["mu_s"], scene["collisions"]["mu_k"]
    ratio = r["force_ratio_tangential_normal"]
    assert 0.0 < ratio <= mu_s * (1 + 1e-9)
    with h5py.File(tmp_path / "run.h5") as f:
        codes = f["particles/wall_contact"][...]
    assert codes.shape == (s["steps"] + 1, 1) and codes[0, 0] == 0 and (codes[1:] > 0).all()
    assert r["sliding_fraction"] == pytest.approx((codes[1:] == 2).mean())
    assert r["contact"] == {1: "stick", 2: "slide"}[codes[-1, 0]] == "slide"
    assert (codes[-2:, 0] == 2).all() and 0.0 < r["sliding_fraction"] < 1.0
    assert ratio == pytest.approx(mu_k, rel=1e-6)  # sliding through the last step: kinetic friction
    u, w = s["particles"][0]["velocity"][0], s["particles"][0]["angular_velocity"][2]
    R = scene["particles"][0]["diameter"] / 2
    assert r["slip_velocity"][0] == pytest.approx(u + w * R, rel=1e-12)
    assert r["rolling_ratio"] == pytest.approx(-w * R / u, rel=1e-12)
    on_disk = json.loads((tmp_path / "summary.json").read_text())  # nulls, not NaN
    assert on_disk["particles"][0]["rolling"] == json.loads(json.dumps(r))


def test_the_rolling_quantities_are_study_quantities():
    for q in ("u_slip", "rolling_ratio", "F_ratio", "sliding_fraction"):
        assert QUANTITIES[q][0].startswith("particles.0.rolling.")
    summary = {"particles": [{"rolling": {"slip_velocity": [0.07, 0.0, 0.0], "rolling_ratio": 0.84,
                                          "force_ratio_tangential_normal": 0.15,
                                          "sliding_fraction": None}}]}
    q = run_quantities(summary, ["u_slip", "rolling_ratio", "F_ratio", "sliding_fraction"])
    assert q["u_slip"] == 0.07 and q["rolling_ratio"] == 0.84 and q["F_ratio"] == 0.15
    assert math.isnan(q["sliding_fraction"])  # null: not measured


def test_richardson_of_five_levels_uses_the_three_finest():
    """12, 16, 24, 32, 48 cells per diameter: the order comes from 24, 32, 48 only (garbage on the
    coarse levels does not matter)."""
    cpd = np.array([12, 16, 24, 32, 48.0])
    h = 1 / cpd
    f = 1.0 + 0.3 * h ** 1.5
    f[:2] = [7.0, -3.0]
    r = richardson(h, f)
    assert r.kind == "monotone" and r.order == pytest.approx(1.5, rel=1e-9)
    assert r.extrapolated == pytest.approx(1.0, rel=1e-12)
    _, orders = convergence(pd.DataFrame({"h": h, "q": f}), "h", ["q"])
    assert orders["levels"].iloc[0] == ", ".join(f"{x:.6g}" for x in h[-3:])


def test_the_non_monotone_sentence_names_the_quantities_and_their_kind():
    cpd = np.array([16, 24, 32, 48.0])
    h = 1 / cpd
    levels = pd.DataFrame({"h": h, "u_p": 1 + h, "omega_p": [1.0, 1.1, 1.05, 1.07],
                           "tau_bottom": [1.0, 1.01, 1.03, 1.07]})
    _, orders = convergence(levels, "h", ["u_p", "omega_p", "tau_bottom"])
    text = non_monotone_text("space", orders, "D_p/h = 24, 32, 48")
    assert text == ("Sweep space: 2 of 3 quantities do not converge monotonically over the three "
                    "finest levels (D_p/h = 24, 32, 48): omega_p (oscillatory), tau_bottom (divergent).")
    ok = non_monotone_text("space", orders[orders["quantity"] == "u_p"])
    assert ok.startswith("Sweep space: every quantity converges monotonically over the three finest")

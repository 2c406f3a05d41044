"""The mixture balance closed inside the particle layer (issue 15, ``analysis/mixture.py``).

Each particle's x impulses are kept by cell rows (``ledger.py``): the IBM force where the forcing
applies it and at the markers' surface patches, the inner-fluid term, the buoyant weight and the
solid's momentum change by slices. With them the particles' internal stress closes the mixture
balance at every height (plane cut). That closure is Eq. 10 rearranged (a row term enters it as a
force and as a momentum change and cancels), so the checks here test what it cannot see: the
slices of the sphere against the exact ones, the markers' patches, the row sums against the
particles' totals (other code), the internal stress at the wall against the contact force, and
the parts of the paper's gap. Measured values in the comments (paper scene at 12 cells per
diameter, t = 0.25 t_ref, the short scene of ``test_checks.py``).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from rollsphere.analysis import budgets, exact, mixture
from rollsphere.dynamics import ledger as ledger_module
from rollsphere.dynamics.ibm import marker_rows

from test_checks import paper_short_scene, run_tables


def test_sphere_rows_are_the_exact_slices():
    """``sphere_rows``: the volume of each row's slice against ``exact.sphere_slab_volume`` and
    its first moment against a midpoint quadrature of pi (R^2 - s^2) s (200 000 points a row);
    the rows hold the whole sphere, also the cap that overlaps a wall."""
    R, dy, ny = 0.25, 1 / 24, 24
    for y_p in (0.5, 0.2499, 0.25 + 0.3 * dy, 1 - 0.2499):
        vol, mom = ledger_module.sphere_rows(np.array([y_p]), np.array([R]), dy, ny)
        lo, hi = np.arange(ny) * dy, (np.arange(ny) + 1) * dy
        lo[0], hi[-1] = -1.0, 2.0
        assert np.allclose(vol[0], exact.sphere_slab_volume(lo, hi, y_p, R), rtol=0, atol=1e-15)
        assert vol.sum() == pytest.approx(4 / 3 * math.pi * R ** 3, rel=1e-13)
        assert abs(mom.sum()) < 1e-16
        for j in range(ny):
            a, b = max(lo[j], y_p - R), min(hi[j], y_p + R)
            if b <= a:
                assert mom[0, j] == 0.0
                continue
            s = a + (np.arange(200_000) + 0.5) * (b - a) / 200_000 - y_p
            quad = float(np.sum(math.pi * (R * R - s * s) * s)) * (b - a) / 200_000
            assert mom[0, j] == pytest.approx(quad, rel=1e-8, abs=1e-14)


def test_marker_patches_share_each_force_once():
    """``marker_rows``: every marker's force lands once, spread over the rows its patch crosses
    by the semicircle law; a pole marker (flat patch) stays in its row."""
    rng = np.random.default_rng(3)
    n, h, ny = 400, 0.05, 40
    unit = rng.normal(size=(n, 3))
    unit /= np.linalg.norm(unit, axis=1)[:, None]
    xm = np.array([1.0, 1.0, 1.0]) + 0.3 * unit
    fm, dv = rng.normal(size=(n, 3)), np.full(n, 0.9 * h ** 3)
    owner = (np.arange(n) % 2).astype(np.int64)
    active = rng.random(n) > 0.1
    out = np.zeros((2, ny))
    marker_rows(0, owner, xm, unit, fm, dv, active, -2.0, h, 0.0, out)
    for p in (0, 1):
        sel = active & (owner == p)
        assert out[p].sum() == pytest.approx(-2.0 * (fm[sel, 0] * dv[sel]).sum(), rel=1e-12)
    one = np.zeros((1, ny))
    marker_rows(0, np.zeros(1, np.int64), np.array([[1.0, 0.51 * h + 10 * h, 1.0]]),
                np.array([[0.0, 1.0, 0.0]]), np.ones((1, 3)), np.array([h ** 3]),
                np.ones(1, np.bool_), 1.0, h, 0.0, one)
    assert one[0, 10] == pytest.approx(h ** 3, rel=1e-14) and one.sum() == one[0, 10]
    # the v cells [(j - 1/2) h, (j + 1/2) h) of the wall-normal balance: 10.51 h is in v cell 11
    shifted = np.zeros((1, ny))
    marker_rows(1, np.zeros(1, np.int64), np.array([[1.0, 0.51 * h + 10 * h, 1.0]]),
                np.array([[0.0, 1.0, 0.0]]), np.ones((1, 3)), np.array([h ** 3]),
                np.ones(1, np.bool_), 1.0, h, 0.5, shifted)
    assert shifted[0, 11] == pytest.approx(h ** 3, rel=1e-14)
    # an equator marker spreads over y_l +- sqrt(dV / (pi h)): the share above y_l is one half
    half = np.zeros((1, ny))
    marker_rows(0, np.zeros(1, np.int64), np.array([[1.0, 10 * h, 1.0]]),
                np.array([[1.0, 0.0, 0.0]]), np.ones((1, 3)), np.array([h ** 3]),
                np.ones(1, np.bool_), 1.0, h, 0.0, half)
    assert half[0, 10:].sum() == pytest.approx(0.5 * h ** 3, rel=1e-12)


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    sim, run, tables = run_tables(paper_short_scene(), tmp_path_factory.mktemp("mixture"))
    return sim, run, tables, budgets.residual_summary(tables)


def test_paper_scene_closes_locally(short):
    """The locally closed balance of the paper scene: step-integrated to round-off (2.8e-15; it
    is Eq. 10 with the particles' rows), at t_end to 6.2e-4 (the instantaneous Eq. 10, which is
    still developing at 0.25 t_ref), against the paper-form gap of 0.75 (Eq. 16 without the
    unsteady terms; 0.30 with them). The row sums match the particles' totals (5.9e-16 of the
    largest), and the solid's internal stress at the wall is the bottom wall's contact force
    (9.1e-16 of it)."""
    _, _, t, v = short
    assert v["mixture_local.gap"] < 1e-12
    assert v["mixture_local_instantaneous.gap"] < 1.9e-3
    assert v["eq16.gap"] > 0.5 and v["eq16.gap_unsteady"] > 0.2
    assert v["mixture_checks.row_sums"] < 1e-12
    assert v["mixture_checks.stress_at_wall"] < 1e-12
    assert v["mixture_checks.stress_above"] == 0.0
    loc = t["mixture_local"]
    assert np.allclose(loc["total"], loc["external_mixture"], rtol=0, atol=1e-12)
    # the wall-normal mixture at t_end: 9.7e-3 with the forces extrapolated to t_end, 6.7e-4 with
    # the forcing of the last sub-step, which the pressure at t_end balances (of a load of 2.6)
    assert v["mixture_wall_normal.gap_last_substep"] < 2e-3
    assert v["mixture_wall_normal.gap_last_substep"] < 0.2 * v["mixture_wall_normal.gap"]


def test_paper_gap_parts_add_up_and_name_its_source(short):
    """The parts of the paper's gap add up to it (2e-15), and inside the layer the largest is the
    hydrodynamic force acting on the surface rather than at the centre; the IBM force on the
    sharp surface differs from the forcing's supports by 4.7e-2 at 12 cells per diameter
    (first order in h: 2.2e-2, 1.4e-2 at 16, 24 on the full scene), and the kernel version
    approaches the plane cut as the width shrinks (0.27, 0.15, 0.068, 0.027, 0.010, 1.6e-4 at
    w = 2 ... 1/16 R_p)."""
    _, _, t, v = short
    parts = t["paper_gap_parts"]
    assert np.abs(parts["sum"] - parts["gap"]).max() < 1e-12
    # at 0.25 t_ref the flow still accelerates, and the fluid's unsteady term is the largest part;
    # the paper's gap with the unsteady terms (Eq. 16's gap_unsteady, 0.19-0.30 over the layer)
    # is then the surface force's part to within 0.035 (0.22-0.29)
    layer = ((parts["y_over_ly"] > 0.1) & (parts["y_over_ly"] < 0.4)).to_numpy()
    gap_u = t["eq16"]["gap_unsteady"].to_numpy()[layer]
    surface = parts["hydro_at_surface"].to_numpy()[layer]
    assert np.abs(gap_u - surface).max() < 0.25 * np.abs(gap_u).max()
    others = ("inner_fluid", "inertia_weight", "inner_fluid_stress", "local")
    assert all(np.abs(parts[c].to_numpy()[layer]).max() < 0.3 * np.abs(surface).min() for c in others)
    assert 1e-2 < v["mixture_local_surface.gap"] < 0.14
    sweep = t["mixture_width_sweep"]
    widths = sweep["width"].to_numpy()
    gaps = sweep["gap_max"].to_numpy()
    order = np.argsort(widths)[1:]
    assert np.all(np.diff(gaps[order]) > 0)  # the gap grows with the width
    assert gaps[widths == 0.0][0] < 1e-12


def test_mutation_a_wrong_slice_turns_the_row_check_red(monkeypatch, tmp_path):
    """The slices of a cylinder in place of the sphere's keep the balance closed (each row term
    cancels) but not the rows' sums against the particles' momentum change."""
    def cylinder_rows(y_p, radius, dy, ny, shift=0.0):
        vol, mom = _sphere_rows(y_p, radius, dy, ny, shift)
        flat = np.where(vol > 0, 1.0, 0.0)
        return flat * vol.sum(axis=1)[:, None] / flat.sum(axis=1)[:, None] * 1.01, mom

    _sphere_rows = ledger_module.sphere_rows
    monkeypatch.setattr(ledger_module, "sphere_rows", cylinder_rows)
    _, _, t = run_tables(paper_short_scene(), tmp_path)
    v = budgets.residual_summary(t)
    assert v["mixture_local.gap"] < 1e-12
    assert v["mixture_checks.row_sums"] > 1e-6  # 7.3e-4 (round-off: 5.9e-16)


def test_local_mixture_rejects_an_unknown_placement(short):
    _, run, t, _ = short
    with pytest.raises(ValueError, match="ibm_at"):
        mixture.local_mixture(run, t["eq10_step"], ibm_at="centre")


def resting_pile_scene(t_end=4.0):
    """Six spheres (rho_p/rho_f = 2.5) in two touching rows on the bottom wall of a box 3 x 3 x 2
    D_p, periodic in x so that the rows are closed rings (each top sphere in the pocket of two
    bottom ones), settling under gravity in still fluid (mu = 0.1, |g| = 1) at 8 cells per
    diameter, dt = 0.01."""
    s3 = math.sqrt(3) / 2
    sphere = {"diameter": 1.0, "density_ratio": 2.5, "velocity": [0, 0, 0],
              "angular_velocity": [0, 0, 0], "motion": "free"}
    places = [[0.5 + k, 0.5, 1.0] for k in range(3)] + [[(1.0 + k) % 3, 0.5 + s3, 1.0]
                                                        for k in range(3)]
    from rollsphere.scene import resolve
    return resolve({
        "name": "resting-pile", "domain": {"size_in_diameters": [3, 3, 2]},
        "grid": {"cells_per_diameter": 8}, "fluid": {"density": 1.0, "viscosity": 0.1},
        "gravity": {"vector": [0.0, -1.0, 0.0]}, "initial": {"flow": "rest"},
        "particles": [dict(sphere, position_in_diameters=p) for p in places],
        "time": {"t_end": t_end, "dt": 0.01}, "budgets": {"enabled": True, "window_steps": 1},
        "output": {"checkpoint_every": 0}})


def test_resting_pile_carries_the_weight_of_the_grains_above(tmp_path):
    """The particle-phase normal stress of a resting pile (the force the parts of the grains below
    each plane exert on the parts above, from the ledger's rows, ``mixture.particle_load``) is the
    buoyant weight of the grains above that plane per unit area, computed here from the positions
    with the exact slices: to 1.9e-4 (step-integrated) and 2.2e-4 (at t_end) of its value at the
    wall at t = 4 (2.3e-6 at t = 6: what is left is the pile's last motion, m du/dt 1.2e-4 and
    the fluid's force 2.7e-5 at t = 4). Contacts between grains cancel in the sum over the grains,
    the bottom wall's lie below every plane."""
    sim, run, tables = run_tables(resting_pile_scene(), tmp_path)
    g = run["grid"]
    pos = np.asarray(run["particle_position"]).reshape(-1, 3)
    R, drho = 0.5, 1.5
    # the planes between the ledger's v cells; the caps of the bottom spheres that overlap the
    # wall count at the wall, as in the rows
    planes = mixture.wall_normal_planes(g)
    planes[0] = -10.0
    exact_above = np.array([sum(exact.sphere_slab_volume(y, 10.0, yp, R) for yp in pos[:, 1])
                            for y in planes]) * drho * 1.0 / (g.lx * g.lz)
    w0 = exact_above[0]
    assert w0 == pytest.approx(6 * drho * math.pi / 6 / 6, rel=1e-12)
    for kind, tol in (("step", 6e-4), ("instantaneous", 6.7e-4)):
        load = mixture.particle_load(run, kind)
        err = np.abs(load["load"].to_numpy() - exact_above).max() / w0
        print(kind, f"{err:.2e}")
        assert err < tol
    # the wall-normal mixture balance with the fluid's pressure: 2.5e-6 of the wall's load (2.8e-8
    # with the last sub-step's forcing)
    v = budgets.residual_summary(tables)
    assert v["mixture_wall_normal.gap"] < 7.5e-6
    # the wall carries the whole pile: the bottom wall's contact forces are its buoyant weight
    wall = run["ledger"]["step_wall_bottom"][-1][:, 1].sum() / run["ledger"]["step_duration"][-1]
    assert wall / (g.lx * g.lz) == pytest.approx(w0, rel=6e-4)
    with pytest.raises(ValueError, match="ibm_at"):
        mixture.particle_load(run, ibm_at="centre")


def test_mutation_weight_at_the_centre_turns_the_pile_red(monkeypatch, tmp_path):
    """Each grain's buoyant weight and momentum booked at its centre row instead of over its
    slices: the rows still add up to the totals, but the load at the planes through the grains is
    off the weight above them by 0.24 of its wall value (0.087 with the true slices at t = 1, when
    the pile still moves)."""
    def centre_rows(y_p, radius, dy, ny, shift=0.0):
        vol, mom = _sphere_rows(y_p, radius, dy, ny, shift)
        at_centre = np.zeros_like(vol)
        rows = np.minimum((np.asarray(y_p) // dy + shift).astype(int), ny - 1)
        at_centre[np.arange(len(rows)), rows] = vol.sum(axis=1)
        return at_centre, mom

    _sphere_rows = ledger_module.sphere_rows
    monkeypatch.setattr(ledger_module, "sphere_rows", centre_rows)
    _, run, t = run_tables(resting_pile_scene(t_end=1.0), tmp_path)
    g = run["grid"]
    pos = np.asarray(run["particle_position"]).reshape(-1, 3)
    planes = mixture.wall_normal_planes(g)
    planes[0] = -10.0
    exact_above = np.array([sum(exact.sphere_slab_volume(y, 10.0, yp, 0.5) for yp in pos[:, 1])
                            for y in planes]) * 1.5 / (g.lx * g.lz)
    err = np.abs(mixture.particle_load(run)["load"].to_numpy() - exact_above).max() / exact_above[0]
    print(f"{err:.3f}")
    assert err > 0.16
    assert budgets.residual_summary(t)["mixture_checks.row_sums"] < 1e-12


def test_two_touching_spheres_on_the_wall_close_locally(tmp_path):
    """Two spheres of the paper scene side by side on the wall, touching, in the channel (12
    cells per diameter, t = 0.25 t_ref): the rows of each particle add up to its totals (the
    forcing's supports split by owner), the balance closes at every plane and at t_end as Eq. 10
    does; the solid's internal stress at the wall is the two spheres' wall contact forces (their
    pair contact cancels). Measured: 3.3e-15, row sums 6.9e-16, at the wall 1.3e-16, at t_end
    9.8e-4 (the instantaneous Eq. 10 of this developing flow)."""
    from rollsphere.scene import load_scene
    from pathlib import Path
    repo = Path(__file__).resolve().parents[1]
    scene = load_scene(repo / "config/scenes/paper.yaml",
                       ["grid.cells_per_diameter=12", "time.t_end=0.25", "output.checkpoint_every=0"])
    # touching along the x-z diagonal (a box of 2 D_p would let a pair along x or z touch
    # across the period as well)
    d = 0.25 / math.sqrt(2)
    first, second = dict(scene["particles"][0]), dict(scene["particles"][0])
    x, y, z = first["position"]
    first["position"], second["position"] = [x - d, y, z - d], [x + d, y, z + d]
    scene["particles"] = [first, second]
    sim, run, t = run_tables(scene, tmp_path)
    v = budgets.residual_summary(t)
    print({k: f"{v[k]:.2e}" for k in v if "mixture" in k})
    assert sim.particles.n == 2
    assert sim.collisions.records()["q"].max() == 1  # the pair's record
    assert v["mixture_local.gap"] < 1e-12
    assert v["mixture_checks.row_sums"] < 1e-12
    assert v["mixture_checks.stress_at_wall"] < 1e-12
    assert v["mixture_local_instantaneous.gap"] == pytest.approx(v["eq10_instantaneous.residual"],
                                                                 rel=1e-6)

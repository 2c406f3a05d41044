"""Tangential lubrication F_lt (paper Eq. 4, docs/methods.md §6): the log-singular near-contact
resistance of a sphere sliding or rolling at a wall or at another sphere, counted below the
resolved gaps zeta_res of its force and torque rows (``tangential_range``).

The wall coefficients are checked against the published small-gap expansions of Chaoui &
Feuillebois (2003), Q. J. Mech. Appl. Math. 56:381, Tables 11 and 13 (their leading terms are those
of Goldman, Cox & Brenner 1967 Part I); the sphere-sphere ones against the ln(1/xi) terms of Jeffrey
& Onishi (1984), J. Fluid Mech. 139:261 (Y^A_11, Y^B_11, Y^C_11, Y^C_12), and against the structure
every resistance has: symmetric (reciprocal theorem), positive, blind to rigid-body motion.
"""
import math

import numpy as np
import pytest

from rollsphere.analysis.exact import sphere_wall_resistance
from rollsphere.dynamics.collisions import CollisionModel, CollisionParams
from rollsphere.dynamics.collisions.contact import tangential_coefficients

MU, H = 0.1, 0.02
RANGE = 2.0  # tangential_range (and lubrication_range) in h: zeta_res = 0.04


def model(radii, tangential=True, zeta_min=1e-5, lx=10.0, ly=10.0, lz=10.0, **kw):
    r = np.asarray(radii, dtype=float)
    m = 4.0 / 3.0 * math.pi * r ** 3
    kw.setdefault("tangential_range", RANGE)
    prm = CollisionParams(mu_f=MU, rho_f=1.0, h=H, zeta_min=zeta_min, lubrication_range=RANGE,
                          tangential_lubrication=tangential, **kw)
    return CollisionModel(prm, r, m, 0.4 * m * r * r, np.ones(r.size, bool), lx, ly, lz)


def wall_forces(gap, u, omega, a=0.5, **kw):
    """Lubrication force and the collision torque on one sphere at gap above the bottom wall."""
    mdl = model([a], **kw)
    x = np.array([[5.0, a + gap, 5.0]])
    F, T, parts = mdl.forces(0.0, 1e-3, x, np.array([u], float), np.array([omega], float))
    return parts["lubrication"][0], T[0], F[0]


@pytest.mark.parametrize("gap_a, tol", [(1e-4, 0.003), (1e-3, 0.02)])
def test_wall_resistance_matches_chaoui_feuillebois_below_the_resolved_gap(gap_a, tol):
    """The model counts the resistance between the gap and zeta_res: F(zeta) - F(zeta_res) of the
    exact solution. Its difference between two gaps is then the exact difference, to the O(eps ln
    eps) terms the asymptotics leave out (measured: 0.05-0.2 % at eps = 1e-4, 0.4-1.5 % at 1e-3,
    3-10 % at 1e-2)."""
    a, U, W = 0.5, 0.3, 0.7
    g1, g2 = gap_a * a, 2 * gap_a * a
    e1, e2 = sphere_wall_resistance(gap_a), sphere_wall_resistance(2 * gap_a)
    fl1, t1, _ = wall_forces(g1, [U, 0, 0], [0, 0, 0])
    fl2, t2, _ = wall_forces(g2, [U, 0, 0], [0, 0, 0])
    # translation: F = -6 pi mu a U f_t, rolling torque T_z = -8 pi mu a^2 U c_t
    assert (fl1[0] - fl2[0]) / (-6 * math.pi * MU * a * U) == pytest.approx(
        e1["f_t"] - e2["f_t"], rel=tol)
    assert (t1[2] - t2[2]) / (-8 * math.pi * MU * a * a * U) == pytest.approx(
        e1["c_t"] - e2["c_t"], rel=tol)
    # rotation about z: T_z = -8 pi mu a^3 W c_r, F_x = -6 pi mu a^2 W f_r (the way it would roll)
    fl1, t1, _ = wall_forces(g1, [0, 0, 0], [0, 0, W])
    fl2, t2, _ = wall_forces(g2, [0, 0, 0], [0, 0, W])
    assert (t1[2] - t2[2]) / (-8 * math.pi * MU * a ** 3 * W) == pytest.approx(
        e1["c_r"] - e2["c_r"], rel=tol)
    assert (fl1[0] - fl2[0]) / (-6 * math.pi * MU * a * a * W) == pytest.approx(
        e1["f_r"] - e2["f_r"], rel=tol)
    # no normal part from tangential motion, nothing out of the plane
    assert abs(fl1[1]) < 1e-15 and abs(fl1[2]) < 1e-15


def test_wall_model_is_continuous_at_the_resolved_gap_and_capped_by_the_roughness():
    zres = RANGE * H
    u, w = [0.2, 0.0, -0.1], [0.3, 0.0, -0.4]
    below = [wall_forces(zres * (1 - d), u, w)[0] for d in (1e-3, 1e-6)]
    assert np.abs(below[0]).max() > 0.0
    assert np.abs(below[1]).max() < 1e-3 * np.abs(below[0]).max()  # -> 0 linearly in the gap
    assert np.abs(wall_forces(zres * 1.001, u, w)[0]).max() == 0.0
    zmin = 1e-5 * 0.5
    at_cap = wall_forces(zmin, u, w)[0]
    for gap in (0.5 * zmin, 0.0, -1e-4):  # in contact the film stays at the roughness height
        np.testing.assert_allclose(wall_forces(gap, u, w)[0], at_cap, rtol=1e-12, atol=1e-15)


def test_the_scene_key_switches_it_off():
    assert np.abs(wall_forces(0.01, [0.2, 0, 0], [0, 0, 1.0], tangential=False)[0]).max() == 0.0
    assert np.abs(wall_forces(0.01, [0.2, 0, 0], [0, 0, 1.0])[0]).max() > 0.0


def test_pair_coefficients_are_jeffrey_onishi_and_tend_to_the_wall():
    a, bp, bq, cp, cq = tangential_coefficients(1.0)
    # equal spheres: Y^A_11 = 1/6, Y^B_11 = -1/4 (so B_p = (2/3)(1/4)), Y^C_11 = 1/5, Y^C_12 = 1/20
    assert (a, bp, bq, cp, cq) == pytest.approx((1 / 6, 1 / 6, 1 / 6, 1 / 5, 1 / 20), rel=1e-14)
    beta = 2.5  # Y^A_11 = 4 beta (2 + beta + 2 beta^2) / (15 (1 + beta)^3)
    assert tangential_coefficients(beta)[0] == pytest.approx(
        4 * beta * (2 + beta + 2 * beta ** 2) / (15 * (1 + beta) ** 3), rel=1e-14)
    wall = tangential_coefficients(np.inf)
    assert wall == pytest.approx((8 / 15, 2 / 15, 0.0, 2 / 5, 0.0))
    far = tangential_coefficients(1e7)
    np.testing.assert_allclose(far[0:2] + far[3:4], np.array(wall)[[0, 1, 3]], rtol=1e-6)


def _pair_resistance(radii, gap, n):
    """The 12 x 12 resistance of the pair's lubrication: (F_p, F_q, T_p, T_q) = -R (u_p, u_q,
    omega_p, omega_q)."""
    mdl = model(radii)
    x = np.array([[5.0, 5.0, 5.0], [5.0, 5.0, 5.0]])
    x[1] += n * (radii[0] + radii[1] + gap)
    R = np.zeros((12, 12))
    for k in range(12):
        v = np.zeros(12)
        v[k] = 1.0
        mdl.rec_f, mdl.rec_i = mdl.rec_f[:0], mdl.rec_i[:0]
        F, T, parts = mdl.forces(0.0, 1e-3, x, v[:6].reshape(2, 3), v[6:].reshape(2, 3))
        R[:, k] = -np.concatenate([parts["lubrication"].ravel(), T.ravel()])
    return R, x


def test_pair_resistance_is_symmetric_positive_and_blind_to_rigid_motion():
    rng = np.random.default_rng(7)
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    radii = (0.5, 0.8)
    R, x = _pair_resistance(radii, 1e-3, n)
    scale = np.abs(R).max()
    assert scale > 0
    np.testing.assert_allclose(R, R.T, atol=1e-14 * scale)           # reciprocal theorem
    assert np.linalg.eigvalsh(R).min() > -1e-13 * scale               # dissipates
    # F_q = -F_p for every motion
    np.testing.assert_allclose(R[0:3], -R[3:6], atol=1e-14 * scale)
    # a rigid motion of the touching pair (rotation about any point, plus a translation)
    xc = np.array([x[0], x[0] + n * (radii[0] + radii[1])])
    om, U, c = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    v = np.concatenate([U + np.cross(om, xc[0] - c), U + np.cross(om, xc[1] - c), om, om])
    assert np.abs(R @ v).max() < 1e-13 * scale


def test_force_and_torque_rows_have_their_own_resolved_gap():
    """``tangential_range`` as {force, torque}: zeta_res = gap h (R/h)^(1 - exponent) per row
    (docs/validation_near_wall.md). Below both gaps each row is the single-range law of its own
    zeta_res; between them only the row with the larger gap acts; beyond both nothing. A number
    is zeta_res = x h for both rows, as before."""
    from rollsphere.dynamics.collisions.params import resolved_gap, tangential_rows

    a = 0.5
    rows = {"force": {"gap": 0.3, "exponent": 0.6}, "torque": {"gap": 0.15, "exponent": 0.5}}
    zf, zt = resolved_gap(0.3, 0.6, H, a), resolved_gap(0.15, 0.5, H, a)
    assert zf == pytest.approx(0.3 * H * (a / H) ** 0.4) and zt == pytest.approx(0.15 * H * (a / H) ** 0.5)
    assert tangential_rows(2.0) == (2.0, 1.0, 2.0, 1.0)
    assert tangential_rows({"force": {"gap": 0.3}})[:2] == (0.3, tangential_rows({})[1])
    u, w = [0.2, 0.0, 0.0], [0.0, 0.0, -0.4]
    for gap in (0.3 * zt, 0.9 * zt):
        fl, t, _ = wall_forces(gap, u, w, tangential_range=rows)
        # the same gap with one range at zeta_res,F (force) and one at zeta_res,T (torque)
        f_only, _, _ = wall_forces(gap, u, w, tangential_range=zf / H)
        _, t_only, _ = wall_forces(gap, u, w, tangential_range=zt / H)
        np.testing.assert_allclose(fl, f_only, rtol=1e-12, atol=1e-18)
        np.testing.assert_allclose(t, t_only, rtol=1e-12, atol=1e-18)
    # between the two gaps: force row only, continuous at zeta_res,T
    fl, t, _ = wall_forces(0.5 * (zt + zf), u, w, tangential_range=rows)
    assert abs(fl[0]) > 0.0 and np.abs(t).max() == 0.0
    _, t_near, _ = wall_forces(zt * (1 - 1e-6), u, w, tangential_range=rows)
    _, t_ref, _ = wall_forces(0.5 * zt, u, w, tangential_range=rows)
    assert np.abs(t_near).max() < 1e-4 * np.abs(t_ref).max()
    fl, t, _ = wall_forces(1.001 * zf, u, w, tangential_range=rows)
    assert np.abs(fl).max() == 0.0 and np.abs(t).max() == 0.0


def test_wall_shear_stress_with_film_gives_each_wall_its_films():
    """summary.json's tau_w with the films: a film on the bottom wall pulls the wall with -F_l
    (tau_bottom - F_l,x / A), one on the top wall with -F_l too, which in the mu du/dy convention of
    the top wall is tau_top + F_l,x / A; a pair film cancels between its two particles."""
    from types import SimpleNamespace

    from rollsphere.io.outputs import wall_shear_stress_with_film

    grid = SimpleNamespace(lx=2.0, ly=1.0, lz=0.5)
    f_l = np.array([[-0.3, 0.0, 0.0], [0.2, 0.0, 0.0], [-0.05, 0.0, 0.0], [0.05, 0.0, 0.0]])
    x = np.array([[0.5, 0.1, 0.2], [1.0, 0.9, 0.2], [1.5, 0.3, 0.2], [1.6, 0.3, 0.2]])
    sim = SimpleNamespace(grid=grid, particles=SimpleNamespace(x=x),
                          step_forces={"force_collision_lubrication": f_l})
    tb, tt = wall_shear_stress_with_film(sim, 0.4, -0.5)
    assert tb == pytest.approx(0.4 + 0.3 / 1.0, rel=1e-14)
    assert tt == pytest.approx(-0.5 + 0.2 / 1.0, rel=1e-14)
    assert wall_shear_stress_with_film(SimpleNamespace(particles=None), 0.4, -0.5) == (0.4, -0.5)

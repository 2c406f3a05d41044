"""Tests for rollsphere.collisions: the [B17] collision model (docs/methods.md §5, 6 and 10).

Units of the paper scene (docs/methods.md §1): rho_f = 1, Ly = 1, D_p = 0.5, mu_f = 0.1, rho_p = 2.1,
|g| = 21.8 (Shields number 0.05), h = D_p / 24. Dry tests set mu_f = 0 and lubrication off.
"""
import io
import math
import sys
from pathlib import Path

import numpy as np
import pytest

try:
    import rollsphere.dynamics.collisions  # noqa: F401
except ImportError:  # running from a bare checkout without an installed package
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from rollsphere.dynamics.collisions import (  # noqa: E402
    CollisionModel, CollisionParams, actm_coefficients, dry_step, integrate,
)

R = 0.25
RHO_P = 2.1
MASS = RHO_P * 4.0 / 3.0 * math.pi * R ** 3
INERTIA = 0.4 * MASS * R * R
H = 2 * R / 24
DT = 0.005          # fluid time step; T_c = 10 DT, particle sub-step DT / 15
SUB = DT / 15
MU_F, RHO_F, G = 0.1, 1.0, 21.8
WEIGHT = (RHO_P - RHO_F) * 4.0 / 3.0 * math.pi * R ** 3 * G  # buoyant weight, the N of the tests


def dry_params(**kw):
    return CollisionParams(mu_f=0.0, rho_f=RHO_F, h=H, lubrication=False, **kw)


def wet_params(**kw):
    return CollisionParams(**{"mu_f": MU_F, "rho_f": RHO_F, "h": H, "gravity": G, **kw})


def spheres(radii, rho=RHO_P):
    r = np.asarray(radii, dtype=float)
    m = rho * 4.0 / 3.0 * math.pi * r ** 3
    return r, m, 0.4 * m * r * r


def run_substeps(model, x, u, w, n_steps, F_ext=None, T_ext=None, t=0.0, record=None):
    """Advance particle sub-step by particle sub-step (length DT/15, as in dry_step)."""
    n = x.shape[0]
    F_ext = np.zeros((n, 3)) if F_ext is None else F_ext
    T_ext = np.zeros((n, 3)) if T_ext is None else T_ext
    hist = []
    for _ in range(n_steps):
        res = integrate(model, t, DT, SUB, 1, x, u, w, F_ext, T_ext, model.mass, model.inertia,
                        model.free)
        x, u, w = res["x"], res["u"], res["omega"]
        t += SUB
        if record is not None:
            hist.append(record(t, x, u, w, res))
    return x, u, w, t, hist


def crossing_times(ts, gaps):
    """Start and end of the (single) contact from the zero crossings of the gap, linearly
    interpolated between sub-steps."""
    neg = np.nonzero(gaps <= 0.0)[0]
    i0, i1 = neg[0], neg[-1]
    assert i0 > 0 and i1 + 1 < gaps.size, "contact not inside the recorded window"
    t_in = ts[i0 - 1] + (ts[i0] - ts[i0 - 1]) * gaps[i0 - 1] / (gaps[i0 - 1] - gaps[i0])
    t_out = ts[i1] + (ts[i1 + 1] - ts[i1]) * gaps[i1] / (gaps[i1] - gaps[i1 + 1])
    return t_in, t_out


def wall_impact(params, v_n, v_t=0.0, top=False, n_steps=320):
    """One sphere hitting the bottom (or top) wall; returns (model, x, u, w, t_in, t_out)."""
    model = CollisionModel(params, [R], [MASS], [INERTIA], [True], 1.0, 1.0, 1.0)
    gap0 = 0.3 * v_n * DT
    y0 = 1.0 - R - gap0 if top else R + gap0
    x = np.array([[0.5, y0, 0.5]])
    u = np.array([[v_t, v_n if top else -v_n, 0.0]])
    w = np.zeros((1, 3))

    def gap(t, x, u, w, res):
        return t, (1.0 - x[0, 1] - R) if top else (x[0, 1] - R)

    x, u, w, t, hist = run_substeps(model, x, u, w, n_steps, record=gap)
    ts = np.array([0.0] + [h[0] for h in hist])
    gaps = np.array([gap0] + [h[1] for h in hist])
    t_in, t_out = crossing_times(ts, gaps)
    return model, x, u, w, t_in, t_out


# ----------------------------------------------------------------------------- parameters
def test_params_defaults_and_validation():
    p = wet_params()
    # silicate defaults of [B17] (docs/methods.md §6)
    assert (p.e_dry, p.poisson_ratio, p.mu_s, p.mu_k) == (0.97, 0.22, 0.8, 0.15)
    assert (p.zeta_min, p.lubrication_range, p.contact_steps, p.st_crit) == (3e-3, 2.0, 10.0, 5.0)
    assert p.substeps == (8, 2, 5)
    for key, bad in (("e_dry", 1.5), ("e_dry", 0.0), ("poisson_ratio", 0.7), ("mu_k", 0.9),
                     ("zeta_min", 0.0), ("lubrication_range", -1.0), ("contact_steps", 0.0),
                     ("st_crit", -1.0), ("mu_f", -0.1), ("rho_f", 0.0), ("h", 0.0),
                     ("gravity", -1.0), ("substeps", (8, 2)), ("substeps", (8, 0, 5))):
        with pytest.raises(ValueError, match=f"collisions.{key}"):
            wet_params(**{key: bad})


def test_actm_coefficients_give_hertz_duration():
    # Undamped Hertz contact lasts T = 3.218 (m/(k sqrt(u_in)))^{2/5} (docs/methods.md §10); with e = 1
    # the fit has lambda = 0 and t* = T_c / 3.218, so T = T_c exactly.
    k, d = actm_coefficients(1.0, MASS, 0.3, 10 * DT)
    assert d == 0.0
    assert 3.218 * (MASS / (k * math.sqrt(0.3))) ** 0.4 == pytest.approx(10 * DT, rel=1e-12)


# ----------------------------------------------------------------------------- dry normal impacts
@pytest.mark.parametrize("e_dry", [0.5, 0.7, 0.97])
def test_dry_normal_wall_impact(e_dry):
    # [R15] fit of the ACTM: restitution within about 1.5 % of e_dry and contact duration T_c
    # independent of the impact speed (docs/methods.md §10); speeds over two decades.
    for v_n, top in ((0.01, False), (0.1, False), (1.0, False), (0.1, True)):
        model, x, u, w, t_in, t_out = wall_impact(dry_params(e_dry=e_dry), v_n, top=top)
        e = abs(u[0, 1]) / v_n
        assert abs(e - e_dry) / e_dry < 0.015, (v_n, e)
        assert abs((t_out - t_in) / (10 * DT) - 1.0) < 0.05, (v_n, t_out - t_in)
        assert model.n_records == 0  # the record was dropped when the contact ended
        assert np.all(w == 0.0) and u[0, 0] == 0.0 and u[0, 2] == 0.0


def test_restitution_independent_of_speed():
    # The ACTM is built so that e and T_c do not depend on u_in ([KF12b]).
    es = []
    for v_n in (0.01, 0.1, 1.0):
        _, _, u, _, _, _ = wall_impact(dry_params(), v_n)
        es.append(abs(u[0, 1]) / v_n)
    assert np.ptp(es) < 1e-9


# ----------------------------------------------------------------------------- resting contact
def resting_start(params, n=1):
    model = CollisionModel(params, [R] * n, [MASS] * n, [INERTIA] * n, [True] * n, 1.0, 1.0, 1.0)
    # a contact that starts at rest gets u_crit and the gravity floor (docs/methods.md §6); its
    # equilibrium overlap under the buoyant weight is (W / k_n)^{2/3}
    k_n = model.contact_coefficients(0, -1, 0.0, DT)["k_n"]
    overlap = (WEIGHT / k_n) ** (2.0 / 3.0)
    x = np.array([[0.5 + i * 0.0, R - overlap, 0.5] for i in range(n)])
    return model, x, k_n, overlap


def test_resting_sphere_stays_at_rest():
    params = wet_params()
    model, x, k_n, overlap = resting_start(params)
    # u_crit = 9 St_crit mu_f / (rho_p D_p) = 4.29 here, far above the (zero) approach speed; the
    # floor m_p |g| (1e-3 R_p)^{-3/2} is the stiffer one, so the overlap is below 1e-3 R_p
    assert model.u_crit[0] == pytest.approx(9 * 5 * MU_F / (RHO_P * 2 * R))
    assert k_n == pytest.approx(MASS * G * (1e-3 * R) ** -1.5)
    u = np.zeros((1, 3))
    w = np.zeros((1, 3))
    F_ext = np.array([[0.0, -WEIGHT, 0.0]])
    T_ext = np.zeros((1, 3))
    max_overlap, max_u = 0.0, 0.0
    t = 0.0
    for _ in range(1000):
        res = dry_step(model, t, DT, x, u, w, F_ext, T_ext)
        x, u, w = res["x"], res["u"], res["omega"]
        t += DT
        max_overlap = max(max_overlap, R - x[0, 1])
        max_u = max(max_u, np.abs(u).max(), R * np.abs(w).max())
        assert not model.fluid_forces_off(x)[0]  # enduring contact keeps its fluid forces
    assert max_overlap < 1e-3 * R
    assert max_u < 1e-8
    rec = model.records()
    assert rec["touching"].tolist() == [1] and rec["st_p"][0] < params.st_crit


# ----------------------------------------------------------------------------- rolling / sliding
def push_on_wall(force, n_ramp=60, n_hold=140):
    """Sphere resting on the wall, a tangential force at its centre ramped over n_ramp steps
    (quasi-statically, so that the tangential spring does not overshoot) then held. The
    tangential lubrication (tests/test_lubrication.py) is off: these are the laws of dry friction."""
    model, x, _, _ = resting_start(wet_params(tangential_lubrication=False))
    u = np.zeros((1, 3))
    w = np.zeros((1, 3))
    T_ext = np.zeros((1, 3))
    t = 0.0
    ts, ux, wz, slip, sliding = [], [], [], [], []
    for step in range(n_ramp + n_hold):
        F_ext = np.array([[force * min((step + 1) / n_ramp, 1.0), -WEIGHT, 0.0]])
        res = dry_step(model, t, DT, x, u, w, F_ext, T_ext)
        x, u, w = res["x"], res["u"], res["omega"]
        t += DT
        ts.append(t)
        ux.append(u[0, 0])
        wz.append(w[0, 2])
        slip.append(u[0, 0] + R * w[0, 2])  # contact-point velocity on the bottom wall
        sliding.append(model.rec_i[0, 3])
    hold = slice(n_ramp + 20, None)
    ts, ux, wz, slip = (np.array(a)[hold] for a in (ts, ux, wz, slip))
    acc = np.polyfit(ts, ux, 1)[0]
    alpha = np.polyfit(ts, wz, 1)[0]
    return acc, alpha, slip, ux, np.array(sliding)[hold], x


@pytest.mark.parametrize("fraction", [0.4, 0.9])
def test_rolling_without_slip_below_threshold(fraction):
    # Rigid solid sphere (I = 2/5 m R^2) pushed at its centre by F: rolling without slip has
    # a = F / (m + I/R^2) = 5F/(7m) and needs a friction force 2F/7 <= mu_s N, i.e.
    # F <= 3.5 mu_s N (classical mechanics, e.g. Goldstein, Classical Mechanics, ch. 1).
    force = fraction * 3.5 * 0.8 * WEIGHT
    acc, alpha, slip, ux, sliding, x = push_on_wall(force)
    assert acc == pytest.approx(5 * force / (7 * MASS), rel=2e-3)
    assert alpha == pytest.approx(-acc / R, rel=2e-3)
    assert np.abs(slip).max() < 1e-3 * np.abs(ux).max()
    assert not sliding.any()
    assert R - x[0, 1] < 1e-3 * R


def test_sliding_above_threshold():
    # Above F = 3.5 mu_s N the sphere slides with kinetic friction: a = (F - mu_k N)/m and the
    # friction torque spins it up at R mu_k N / I.
    force = 1.25 * 3.5 * 0.8 * WEIGHT
    acc, alpha, slip, ux, sliding, x = push_on_wall(force)
    assert acc == pytest.approx((force - 0.15 * WEIGHT) / MASS, rel=2e-3)
    assert alpha == pytest.approx(-R * 0.15 * WEIGHT / INERTIA, rel=2e-3)
    assert sliding.all() and np.all(np.diff(slip) > 0)


# ----------------------------------------------------------------------------- oblique impacts
def oblique(psi_in, v_n=0.1, **kw):
    """Impact with contact-point tangential velocity psi_in v_n and no spin. Returns psi_out,
    e_n, the tangential impulse over mu_k times the normal impulse, and the invariant."""
    params = dry_params(**kw)
    model, x, u, w, t_in, t_out = wall_impact(params, v_n, v_t=psi_in * v_n)
    e_n = u[0, 1] / v_n
    j_t = MASS * (u[0, 0] - psi_in * v_n)
    j_n = MASS * (1.0 + e_n) * v_n
    # angular momentum about the contact point, I w_z - m R u_x, is conserved in any sphere-wall
    # impact (Maw, Barber & Fawcett, Wear 38:101, 1976)
    inv = (INERTIA * w[0, 2] - MASS * R * u[0, 0]) - (-MASS * R * psi_in * v_n)
    return (u[0, 0] + R * w[0, 2]) / v_n, e_n, j_t / (params.mu_k * j_n), inv, (t_in, t_out)


@pytest.mark.parametrize("psi_in", [2.0, 5.0, 10.0])
def test_oblique_gliding(psi_in):
    # Gliding regime of Walton (1993) and Foerster, Louge, Chang & Allia, Phys. Fluids 6:1108
    # (1994): sliding through the whole contact when psi_in > (1 + 1/K) mu_k (1 + e), K = 2/5;
    # then the tangential impulse is mu_k times the normal one and
    # psi_out = psi_in - 3.5 mu_k (1 + e) (psi = contact-point tangential / normal velocity).
    psi_out, e_n, ratio, inv, _ = oblique(psi_in)
    assert e_n == pytest.approx(0.97, rel=1e-3)
    assert ratio == pytest.approx(-1.0, abs=5e-3)
    assert psi_out == pytest.approx(psi_in - 3.5 * 0.15 * (1 + e_n), abs=5e-3 * psi_in)
    assert abs(inv) < 1e-14 * MASS * R * psi_in * 0.1


@pytest.mark.parametrize("psi_in", [0.05, 0.2])
def test_oblique_sticking(psi_in):
    # Small impact angles (psi_in far below the gliding bound 3.5 mu_k (1 + e) = 1.03): the contact
    # sticks (Walton 1993; Foerster et al. 1994): the tangential impulse stays well below the
    # Coulomb bound mu_k (1 + e) m v_n and the contact-point velocity is reduced.
    psi_out, e_n, ratio, inv, _ = oblique(psi_in)
    assert abs(ratio) < 0.2
    assert abs(psi_out) < 0.6 * psi_in
    assert e_n == pytest.approx(0.97, rel=1e-3)
    assert abs(inv) < 1e-14 * MASS * R * 0.1


def test_tangential_spring_without_slip_matches_oscillator():
    # With friction too high to slip the contact point obeys the damped linear oscillator
    # (m/3.5) g'' + d_t g' + k_t g = 0 (the spring-dashpot of [B17], Luding, Granular Matter 2008),
    # g(0) = psi_in v_n, xi(0) = 0, over the contact duration (exact: the matrix exponential).
    from scipy.linalg import expm
    v_n, psi_in = 0.1, 0.2
    params = dry_params(mu_s=100.0, mu_k=100.0)
    psi_out, _, _, _, (t_in, t_out) = oblique(psi_in, v_n, mu_s=100.0, mu_k=100.0)
    model = CollisionModel(params, [R], [MASS], [INERTIA], [True], 1.0, 1.0, 1.0)
    c = model.contact_coefficients(0, -1, v_n, DT)
    m_t = MASS / (1 + MASS * R * R / INERTIA)
    A = np.array([[0.0, 1.0], [-c["k_t"] / m_t, -c["d_t"] / m_t]])
    exact = (expm(A * (t_out - t_in)) @ np.array([0.0, psi_in * v_n]))[1] / v_n
    assert psi_out == pytest.approx(exact, rel=1e-4)


# ----------------------------------------------------------------------------- pairs
def pair_impact(radii, v, lx=3.0, across=False, e_dry=0.97, n_steps=320):
    r, m, inertia = spheres(radii)
    model = CollisionModel(dry_params(e_dry=e_dry), r, m, inertia, [True, True], lx, 1.0, 1.0)
    gap0 = 0.3 * 2 * v * DT
    if across:  # p just right of x = 0 moving left, q just left of x = lx moving right
        x = np.array([[r[0] + gap0 / 2, 0.5, 0.5], [lx - r[1] - gap0 / 2, 0.5, 0.5]])
        u = np.array([[-v, 0.0, 0.0], [v, 0.0, 0.0]])
    else:
        x = np.array([[1.5 - r[0] - gap0 / 2, 0.5, 0.5], [1.5 + r[1] + gap0 / 2, 0.5, 0.5]])
        u = np.array([[v, 0.0, 0.0], [-v, 0.0, 0.0]])
    w = np.zeros((2, 3))
    p0 = (m[:, None] * u).sum(axis=0)

    def rec(t, x, u, w, res):
        d = x[1, 0] - x[0, 0]
        d -= lx * np.rint(d / lx)
        return t, abs(d) - r.sum(), (m[:, None] * u).sum(axis=0)

    x, u, w, t, hist = run_substeps(model, x, u, w, n_steps, record=rec)
    ts = np.array([0.0] + [h[0] for h in hist])
    gaps = np.array([gap0] + [h[1] for h in hist])
    mom = np.array([h[2] for h in hist])
    t_in, t_out = crossing_times(ts, gaps)
    e = abs(u[1, 0] - u[0, 0]) / (2 * v)
    return e, t_out - t_in, np.abs(mom - p0).max() / (m.sum() * v), x, model


@pytest.mark.parametrize("e_dry", [0.5, 0.97])
def test_head_on_equal_spheres(e_dry):
    # Same ACTM with m_eff = m/2: e_dry within 1.5 % and T_c within 5 % ([R15], docs/methods.md §10);
    # total momentum conserved to round-off (forces on p and q are exact opposites).
    e, dur, dmom, _, _ = pair_impact([R, R], 0.2, e_dry=e_dry)
    assert abs(e - e_dry) / e_dry < 0.015
    assert abs(dur / (10 * DT) - 1) < 0.05
    assert dmom == 0.0


def test_head_on_unequal_spheres_and_periodic():
    e, dur, dmom, _, _ = pair_impact([R, 0.6 * R], 0.2)
    assert abs(e - 0.97) / 0.97 < 0.015 and abs(dur / (10 * DT) - 1) < 0.05
    assert dmom < 1e-15
    e, dur, dmom, x, model = pair_impact([R, R], 0.2, across=True)
    assert abs(e - 0.97) / 0.97 < 0.015 and abs(dur / (10 * DT) - 1) < 0.05
    assert dmom == 0.0
    assert np.all((x[:, 0] >= 0.0) & (x[:, 0] < 3.0))  # positions wrapped into [0, lx)
    assert model.n_pair_searches > 0


def test_impact_on_fixed_sphere():
    # A fixed particle is not integrated but is collided with; m_eff = m_p, so e = e_dry.
    r, m, inertia = spheres([R, R])
    model = CollisionModel(dry_params(), r, m, inertia, [True, False], 3.0, 1.0, 1.0)
    x = np.array([[1.5 - 2 * R - 1e-4, 0.5, 0.5], [1.5, 0.5, 0.5]])
    u = np.array([[0.2, 0.0, 0.0], [0.0, 0.0, 0.0]])
    x2, u2, w2, _, _ = run_substeps(model, x, u, np.zeros((2, 3)), 300)
    assert abs(-u2[0, 0] / 0.2 - 0.97) / 0.97 < 0.015
    assert np.array_equal(x2[1], x[1]) and np.array_equal(u2[1], u[1])


def test_collision_force_average_closes_momentum_budget():
    # integrate returns the time average of the collision force actually applied: then
    # m (u_end - u_start) = span (F_ext + F_c) and I (w_end - w_start) = span (T_ext + T_c) exactly.
    model = CollisionModel(dry_params(), [R], [MASS], [INERTIA], [True], 1.0, 1.0, 1.0)
    x = np.array([[0.5, R + 1e-4, 0.5]])
    u = np.array([[0.3, -0.2, 0.1]])
    w = np.array([[0.0, 0.5, 0.0]])
    F_ext = np.array([[0.01, -0.02, 0.0]])
    T_ext = np.array([[0.0, 0.0, 1e-3]])
    res = dry_step(model, 0.0, DT, x, u, w, F_ext, T_ext)
    for _ in range(4):
        res0 = (res["u"], res["omega"])
        res = dry_step(model, 0.0, DT, res["x"], res["u"], res["omega"], F_ext, T_ext)
        assert np.abs(res["force_normal"]).max() > 0
        np.testing.assert_allclose(MASS * (res["u"] - res0[0]), DT * (F_ext + res["force"]),
                                   rtol=0, atol=1e-15)
        np.testing.assert_allclose(INERTIA * (res["omega"] - res0[1]), DT * (T_ext + res["torque"]),
                                   rtol=0, atol=1e-16)
        np.testing.assert_allclose(res["force"], res["force_normal"] + res["force_tangential"]
                                   + res["force_lubrication"], rtol=0, atol=1e-13)


# ----------------------------------------------------------------------------- lubrication
def test_lubrication_force_formula_cap_and_range():
    # F_l = -6 pi mu_f R_eff^2 g_n / max(zeta, zeta_min) for 0 < zeta <= 2h ([B17], docs/methods.md §6; the
    # Stokes lubrication force between spheres, Cox & Brenner 1967), zeta_min = 3e-3 R_mean. The
    # tangential part is off here and tested in tests/test_lubrication.py.
    params = wet_params(gravity=0.0, tangential_lubrication=False)
    rq = 0.6 * R
    r, m, inertia = spheres([R, rq])
    reff = R * rq / (R + rq)
    zmin = 3e-3 * 0.5 * (R + rq)
    n_vec = np.array([0.6, 0.0, 0.8])
    for zeta in (0.3 * zmin, 2 * zmin, 0.5 * H, 1.5 * H, 1.999 * H, 2.01 * H, 3 * H):
        model = CollisionModel(params, r, m, inertia, [True, True], 3.0, 1.0, 3.0)
        x = np.array([[2.9, 0.5, 2.8], [0.0, 0.5, 0.0]])
        x[1] = x[0] + (R + rq + zeta) * n_vec
        x[1, 0] -= 3.0
        x[1, 2] -= 3.0  # q sits across both periodic boundaries
        u = np.array([[0.1, 0.2, -0.3], [0.05, -0.1, 0.2]])
        w = np.array([[1.0, -2.0, 0.5], [0.3, 0.0, -1.0]])
        F, T, parts = model.forces(0.0, DT, x, u, w)
        g_n = np.dot(u[0] - u[1], n_vec)
        expect = -6 * math.pi * MU_F * reff ** 2 * g_n / max(zeta, zmin) * n_vec
        if zeta > 2 * H:
            expect[:] = 0.0
        np.testing.assert_allclose(F[0], expect, rtol=1e-9, atol=1e-300)
        assert np.array_equal(F[1], -F[0]) and np.all(T == 0.0)
        assert np.array_equal(parts["lubrication"], F) and np.all(parts["normal"] == 0)
        assert not model.rec_i[:, 2].any()  # lubrication records never start a contact
    # walls: R_eff = R_p and zeta_min = 3e-3 R_p, bottom and top
    model = CollisionModel(params, [R], [MASS], [INERTIA], [True], 1.0, 1.0, 1.0)
    for zeta in (0.2e-3 * R, 1.0 * H, 2.5 * H):
        for top in (False, True):
            x = np.array([[0.5, 1 - R - zeta if top else R + zeta, 0.5]])
            u = np.array([[0.3, 0.1 if top else -0.1, 0.0]])
            F, _, _ = model.forces(0.0, DT, x, u, np.zeros((1, 3)))
            fy = 6 * math.pi * MU_F * R ** 2 * 0.1 / max(zeta, 3e-3 * R) * (-1 if top else 1)
            expect = 0.0 if zeta > 2 * H else fy
            assert F[0, 1] == pytest.approx(expect, rel=1e-12, abs=0) and F[0, 0] == 0.0
    # a wall moving with the sphere gives no relative normal velocity, hence no force
    moving = CollisionModel(params, [R], [MASS], [INERTIA], [True], 1.0, 1.0, 1.0,
                            wall_velocity=[[0.0, 0.0, 0.0], [0.3, 0.1, 0.0]])
    F, _, _ = moving.forces(0.0, DT, np.array([[0.5, 1 - R - H, 0.5]]),
                            np.array([[0.3, 0.1, 0.0]]), np.zeros((1, 3)))
    assert np.all(F == 0.0) and moving.n_records == 1


# ----------------------------------------------------------------------------- checkpoint
def scene_three():
    r, m, inertia = spheres([R, R, 0.8 * R])
    model = CollisionModel(wet_params(gravity=0.0), r, m, inertia, [True, True, True],
                           3.0, 1.0, 1.0)
    x = np.array([[0.5, R + 2e-4, 0.5], [1.5, 0.5, 0.5], [1.5 + 1.8 * R + 1e-4, 0.52, 0.5]])
    u = np.array([[1.0, -2.0, 0.2], [2.0, 0.0, 0.4], [-2.0, 0.0, 0.0]])
    w = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.5]])
    return model, x, u, w


def test_checkpoint_mid_contact_is_bitwise():
    model, x, u, w = scene_three()
    x, u, w, t, _ = run_substeps(model, x, u, w, 40)
    rec = model.records()
    assert rec["touching"].sum() == 2 and np.abs(np.stack([rec["xi_x"], rec["xi_z"]])).max() > 0
    buf = io.BytesIO()
    np.savez(buf, **model.state_dict())
    saved = (x.copy(), u.copy(), w.copy(), t)
    xa, ua, wa, _, _ = run_substeps(model, x, u, w, 150, t=t)
    buf.seek(0)
    model_b, _, _, _ = scene_three()
    model_b.load_state_dict(dict(np.load(buf)))
    xb, ub, wb, _, _ = run_substeps(model_b, *saved[:3], 150, t=saved[3])
    assert np.array_equal(xa, xb) and np.array_equal(ua, ub) and np.array_equal(wa, wb)
    assert all(np.array_equal(a, b, equal_nan=True)  # first_contact: NaN until a contact is noted
               for a, b in zip(model.state_dict().values(), model_b.state_dict().values()))
    with pytest.raises(ValueError, match="particles"):
        CollisionModel(wet_params(), [R], [MASS], [INERTIA], [True], 1, 1, 1).load_state_dict(
            model.state_dict())


# ----------------------------------------------------------------------------- fluid forces off
def test_fluid_forces_off_for_high_stokes_impact_only():
    # [B17] Eqs. 21-22: hydrodynamic forces are switched off during a contact whose impact Stokes
    # number St = rho_p u_in D_p / (9 mu_f) exceeds St_crit = 5; here St = 11.7.
    model = CollisionModel(wet_params(gravity=0.0), [R], [MASS], [INERTIA], [True], 1.0, 1.0, 1.0)
    v = 10.0
    x = np.array([[0.5, R + 0.3 * v * SUB, 0.5]])
    u = np.array([[0.0, -v, 0.0]])
    w = np.zeros((1, 3))
    flags, gaps = [], []
    t = 0.0
    for _ in range(200):
        flags.append(model.fluid_forces_off(x)[0])
        gaps.append(x[0, 1] - R)
        x, u, w, t, _ = run_substeps(model, x, u, w, 1, t=t)
    flags, gaps = np.array(flags), np.array(gaps)
    st = model.contact_coefficients(0, -1, v, DT)["st_p"]
    assert st == pytest.approx(RHO_P * v * 2 * R / (9 * MU_F))
    assert flags[gaps <= 0].all() and not flags[gaps > 0].any() and flags.sum() > 100
    # a free sphere hitting a fixed one: only the free one has its fluid forces switched off
    r, m, inertia = spheres([R, R])
    model = CollisionModel(wet_params(gravity=0.0), r, m, inertia, [True, False], 3.0, 1.0, 1.0)
    x = np.array([[1.5 - 2 * R - 0.3 * v * SUB, 0.5, 0.5], [1.5, 0.5, 0.5]])
    u = np.array([[v, 0.0, 0.0], [0.0, 0.0, 0.0]])
    x, u, w, t, _ = run_substeps(model, x, u, np.zeros((2, 3)), 20)
    assert model.fluid_forces_off(x).tolist() == [True, False]
    # an enduring (resting) contact has St = 0 and keeps its fluid forces
    model, x, _, _ = resting_start(wet_params())
    model.forces(0.0, DT, x, np.zeros((1, 3)), np.zeros((1, 3)))
    assert model.records()["touching"][0] == 1 and not model.fluid_forces_off(x)[0]


# ----------------------------------------------------------------------------- pair search
def test_pair_search_matches_brute_force():
    rng = np.random.default_rng(7)
    n = 300
    lx, ly, lz = 2.0, 1.0, 1.5
    r = rng.uniform(0.02, 0.05, n)
    m = 4 / 3 * math.pi * r ** 3
    free = rng.random(n) < 0.8
    x = np.column_stack([rng.uniform(0, lx, n), rng.uniform(0, ly, n), rng.uniform(0, lz, n)])
    params = CollisionParams(mu_f=0.1, rho_f=1.0, h=0.01)
    model = CollisionModel(params, r, m, 0.4 * m * r * r, free, lx, ly, lz)
    found = {tuple(p) for p in model.pair_search(x)}
    d = x[None, :, :] - x[:, None, :]
    d[..., 0] -= lx * np.rint(d[..., 0] / lx)
    d[..., 2] -= lz * np.rint(d[..., 2] / lz)
    gap = np.sqrt((d ** 2).sum(-1)) - r[:, None] - r[None, :]
    i, j = np.nonzero(np.triu(gap <= 0.02, 1) & (free[:, None] | free[None, :]))
    assert found == set(zip(i.tolist(), j.tolist())) and len(found) > 20
    # walls enter only when within reach; a one-particle scene does no pair work
    one = CollisionModel(params, [0.1], [1.0], [0.004], [True], lx, ly, lz)
    one.forces(0.0, DT, np.array([[1.0, 0.5, 0.5]]), np.zeros((1, 3)), np.zeros((1, 3)))
    assert one.n_records == 0 and one.n_pair_searches == 0
    one.forces(0.0, DT, np.array([[1.0, 0.115, 0.5]]), np.zeros((1, 3)), np.zeros((1, 3)))
    assert one.records()["q"].tolist() == [-1] and one.n_pair_searches == 0


def test_first_contact_keeps_the_frozen_approach_speed():
    """note_contacts keeps, per particle, the time, u_in and St of its first touching record (the
    speed the model froze: here the dry impact speed), is not overwritten by later contacts, and
    goes through state_dict / load_state_dict."""
    params = dry_params()
    model = CollisionModel(params, [R, R], [MASS, MASS], [INERTIA, INERTIA], [True, True], 3.0,
                           1.0, 1.0)
    v_n = 0.1
    x = np.array([[0.5, R + 0.3 * v_n * DT, 0.5], [2.0, 0.5, 0.5]])
    u = np.array([[0.0, -v_n, 0.0], [0.0, 0.0, 0.0]])
    w = np.zeros((2, 3))
    t = 0.0
    for _ in range(40):
        x, u, w, t, _ = run_substeps(model, x, u, w, 1, t=t)
        model.note_contacts(t)
    first = model.first_contact.copy()
    assert np.isfinite(first[0, :2]).all() and np.isnan(first[1]).all()  # the second never touched
    assert first[0, 2] == math.inf  # St without viscosity
    assert first[0, 1] == pytest.approx(v_n, rel=1e-12) and 0.0 < first[0, 0] < 40 * SUB
    model.note_contacts(t + 1.0)
    assert np.array_equal(model.first_contact, first, equal_nan=True)
    other = CollisionModel(params, [R, R], [MASS, MASS], [INERTIA, INERTIA], [True, True], 3.0,
                           1.0, 1.0)
    other.load_state_dict(model.state_dict())
    assert np.array_equal(other.first_contact, first, equal_nan=True)

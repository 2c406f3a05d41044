"""Independent checks of the budget terms that the bookkeeping identities cannot see (issue 14).

The step-integrated Eqs. 10 and 15 close to round-off for any phi and any split of a term between
the phases: they are identities of what the stepper applied (``test_budgets.py``). The checks here
compare the terms with quantities computed another way:

- geometry: the volume of the 8-corner volume fractions against V_p, the plane-averaged phi of the
  budgets against the exact cross-section of the sphere integrated over each cell row, the inner
  integrals of a rigid-body field against V_p u_p and I_p omega / rho_p;
- the coarse-grained profile of Eq. 15 against the plane average of the 3-D kernel by quadrature;
- the particle stress of Eq. 10 against the force computed from the fields alone, without the IBM
  force: the momentum flux into a control box around the particle, and the traction (pressure,
  viscous stress and momentum flux) on a sphere just outside the IBM supports, for a fixed sphere
  in steady Couette and in Poiseuille flow and for the paper scene;
- the fluid-phase stress against the same with the exact sphere indicator in place of phi, and the
  ledger's terms against the same terms from the fields at t_end;
- mutations: phi randomised, an RK weight 1 % off, a force dropped from the ledger; each one
  turns at least one of these checks red (``test_mutation_*``).

Every tolerance is at most three times the error measured with the code as it is, unless its
comment gives the reason; the measured values are in the comments (8 cells per diameter unless
said otherwise).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rollsphere.analysis import budgets, exact, traction
from rollsphere.discrete.geometry import (OFFSETS, edge_fraction, edge_fractions, inner_integrals,
                                          volume_fraction)
from rollsphere.discrete.kernel import roma
from rollsphere.discrete.rk3 import ALPHA, GAMMA
from rollsphere.dynamics import fluid as fluid_module
from rollsphere.dynamics import ledger as ledger_module
from rollsphere.dynamics.simulation import Simulation
from rollsphere.scene import load_scene, resolve

REPO = Path(__file__).resolve().parents[1]
R = 0.5
CPD = (12, 16, 24, 32, 48)


# ----------------------------------------------------------------------------- geometry
def _centres(n, h, trials=8, seed=1):
    rng = np.random.default_rng(seed)
    return [np.array([1.0, 1.0, 1.0]) + rng.uniform(-0.5, 0.5, 3) * h for _ in range(trials)]


def volume_errors(cpd=CPD):
    """max over random offsets of |sum alpha h^3 / V_p - 1| (u lattice) at each resolution."""
    out = []
    for n in cpd:
        h = 2 * R / n
        out.append(max(abs(volume_fraction(c, R, h, OFFSETS[0])[1].sum() * h ** 3
                           / (4 / 3 * math.pi * R ** 3) - 1) for c in _centres(n, h)))
    return out


def plane_phi_errors(edge_phi=edge_fraction, cpd=CPD):
    """max over rows and random offsets of |<phi>(y_J) - exact| / (pi R^2 / (lx lz)): the plane
    mean of the budgets' phi on the x-y edges (``edge_fraction``) against the sphere's
    cross-section averaged over the edge row's dual cells [(J - 1/2) h, (J + 1/2) h]."""
    out = []
    for n in cpd:
        h = 2 * R / n
        worst = 0.0
        for c in _centres(n, h):
            lo, phi = edge_phi(c, R, h, 10 ** 6)  # no wall row in reach
            rows = lo[1] + np.arange(phi.shape[1])
            area = phi.sum(axis=(0, 2)) * h * h
            ref = exact.sphere_slab_volume((rows - 0.5) * h, (rows + 0.5) * h, c[1], R) / h
            worst = max(worst, np.abs(area - ref).max() / (math.pi * R * R))
        out.append(worst)
    return out


def observed_order(errors, cpd=CPD):
    """The least-squares slope of log(error) against log(cells per diameter), negated."""
    return -float(np.polyfit(np.log(cpd), np.log(errors), 1)[0])


def test_volume_fractions_hold_the_sphere_volume_to_second_order():
    """sum alpha h^3 against V_p at 12, 16, 24, 32, 48 cells per diameter, the worst of 8 random
    offsets (measured 9.3e-3, 5.1e-3, 2.4e-3, 1.3e-3, 6.1e-4: observed order 1.96). Bounds: the
    error at 48 below 1.8e-3 (3 x), the order within 3 x its distance from 2 (1.88 - 2.12)."""
    e = volume_errors()
    p = observed_order(e)
    print(f"volume errors {e}, order {p:.3f}")
    assert e[-1] < 1.8e-3
    assert 1.88 < p < 2.12, p


def test_plane_averaged_phi_is_the_cross_section_to_second_order():
    """<phi>(y) of the budgets against the exact cross-section integrated over each cell row, the
    worst row of 8 random offsets (measured 8.4e-3, 4.7e-3, 2.3e-3, 1.2e-3, 6.2e-4 of pi R^2 at
    12, 16, 24, 32, 48 cells per diameter: observed order 1.89; the worst rows are the ones near
    the poles, where the cross-section changes fastest). Bounds: 1.8e-3 at 48 (3 x), the order
    above 1.7 (a first-order rule fails it) and below 2.2."""
    e = plane_phi_errors()
    p = observed_order(e)
    print(f"plane phi errors {e}, order {p:.3f}")
    assert e[-1] < 1.8e-3
    assert 1.7 < p < 2.2, p


def rigid_inner_errors(cpd, across_period=True):
    """Relative errors of the inner integrals of the rigid field u = u_p + omega x (x - x_p) against
    V_p u_p and (8 pi R^5 / 15) omega, the sphere across the periodic boundary in x."""
    up, om = np.array([0.3, -0.2, 0.7]), np.array([1.1, -0.4, 0.9])
    out = []
    for n in cpd:
        h, N = 2 * R / n, 2 * n
        worst = np.zeros(2)
        for c in _centres(n, h, trials=3, seed=2):
            if across_period:
                c = c - np.array([1.0, 0.0, 0.0])  # the centre next to x = 0: the box wraps
            fields = []
            for comp in range(3):
                shape = (N, N + 1, N) if comp == 1 else (N, N, N)
                idx = np.indices(shape).astype(float)
                r = [(idx[d] + OFFSETS[comp, d]) * h - c[d] for d in range(3)]
                r[0] = (r[0] + N * h / 2) % (N * h) - N * h / 2  # the nearest image
                fields.append(np.ascontiguousarray(up[comp] + np.cross(om, np.stack(r, -1))[..., comp]))
            lin, ang = np.zeros((1, 3)), np.zeros((1, 3))
            inner_integrals(tuple(fields), c[None], np.array([R]), h, lin, ang, np.zeros((1, 0, 0)))
            e_lin = np.abs(lin[0] / (4 / 3 * math.pi * R ** 3) - up).max() / np.abs(up).max()
            e_ang = np.abs(ang[0] / (8 * math.pi * R ** 5 / 15) - om).max() / np.abs(om).max()
            worst = np.maximum(worst, [e_lin, e_ang])
        out.append(worst)
    return np.array(out)


def test_inner_integrals_of_a_rigid_body_motion():
    """I_u = V_p u_p and I_omega = (8 pi R^5/15) omega for u = u_p + omega x r (the inner-fluid
    integrals of [KF12] that F_r is made of), with the sphere across the periodic boundary, at
    12, 24, 48 cells per diameter (measured: I_u 9.4e-3, 2.3e-3, 5.8e-4, the volume error, order
    2.01; I_omega 1.9e-3, 1.6e-4, 4.3e-5, order 2.7). Bounds at 48: 1.7e-3 and 1.3e-4 (3 x);
    orders above 1.8 and 2.0."""
    cpd = (12, 24, 48)
    e = rigid_inner_errors(cpd)
    p_lin, p_ang = observed_order(e[:, 0], cpd), observed_order(e[:, 1], cpd)
    print(f"rigid inner errors {e.tolist()}, orders {p_lin:.2f} {p_ang:.2f}")
    assert e[-1, 0] < 1.7e-3 and e[-1, 1] < 1.3e-4
    assert p_lin > 1.8 and p_ang > 2.0


# ----------------------------------------------------------------------------- the kernel of Eq. 15
def plane_averaged_kernel_above(y, pos, w, lx, ly, lz, n=240):
    """C(y) = int_y^ly <W> dy' with <W>(y) the x-z plane average of the 3-D kernel
    W = w^-3 phi(dx/w) phi(dy/w) phi(dz/w) (periodic images in x, z; the mirror images of
    docs/methods.md §7 in y), by midpoint quadrature in x and z and the trapezoid rule in y."""
    f = np.vectorize(roma)
    xs, zs = (np.arange(n) + 0.5) * lx / n, (np.arange(n) + 0.5) * lz / n
    dx = (xs - pos[0] + lx / 2) % lx - lx / 2
    dz = (zs - pos[2] + lz / 2) % lz - lz / 2
    plane_xz = (f(dx / w)[:, None] * f(dz / w)[None, :]).sum() * (lx / n) * (lz / n) / w ** 2
    yy = np.linspace(0.0, ly, 40001)
    col = (f((yy - pos[1]) / w) + f((-yy - pos[1]) / w) + f((2 * ly - yy - pos[1]) / w)) / w
    avg = col * plane_xz / (lx * lz)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (avg[1:] + avg[:-1]) * np.diff(yy))])
    above = cum[-1] - cum
    return np.interp(y, yy, above)


# ----------------------------------------------------------------------------- the control box
def test_control_box_of_a_particle_free_channel_carries_no_force():
    """Steady Couette-Poiseuille flow without a particle, the discrete steady state (the 3-point
    second difference with the wall ghost values 2 u_wall - u_first, solved directly): the
    x-momentum into any box, one on a wall, one inside, one as wide as the period, balances the
    body force to round-off, so ``control_box_force`` gives F = 0; and a pressure jump across the
    box's x faces gives minus that jump times the face area."""
    from rollsphere.discrete.grid import Grid

    g = Grid(16, 24, 12, 1.0, 1.5, 0.75)
    mu, rho, f_b, walls = 0.3, 1.0, 2.0, (0.1, -0.4)
    ny, h2 = g.ny, g.dy ** 2
    a = (np.diag(np.full(ny, -2.0)) + np.diag(np.ones(ny - 1), 1) + np.diag(np.ones(ny - 1), -1))
    a[0, 0] = a[-1, -1] = -3.0
    rhs = np.full(ny, -f_b * h2 / mu)
    rhs[0] -= 2 * walls[0]
    rhs[-1] -= 2 * walls[1]
    u = np.broadcast_to(np.linalg.solve(a, rhs)[None, :, None], g.shape).copy()
    fields = {"u": u, "v": np.zeros(g.shape_v), "w": np.zeros(g.shape), "p": np.zeros(g.shape)}
    for box in ((-3, 5, 0, 7, 2, 9), (4, 11, 6, 20, -2, 5), (0, g.nx, 3, g.ny, 0, g.nz)):
        b = traction.control_box_force(fields, g, mu, rho, f_b, walls, box)
        assert abs(b["force"]) < 1e-13 * f_b * b["volume"], (box, b)
    p = np.zeros(g.shape)
    p[8:, :, :] = 1.0  # a jump of 1 between the p cells 7 and 8: inside the box (3, 11)
    b = traction.control_box_force(dict(fields, p=p), g, mu, rho, f_b, walls, (3, 12, 5, 9, 0, 4))
    assert abs(b["x_faces"] + 1.0 * 4 * 4 * g.dx * g.dz) < 1e-13, b


# ----------------------------------------------------------------------------- scenes
def fixed_sphere_scene(flow, cpd=8):
    """A fixed sphere (D = 1/3 of the channel, at its centre, 8 cells per diameter, box 3 D) in
    steady Couette flow (bottom wall at rest, top wall at 0.2, mu = 1: Re = 0.07 on D) or in
    Poiseuille flow (Re_ref = 1), budgets on."""
    common = {"grid": {"cells_per_diameter": cpd}, "ibm": {"forcing": "cg"},
              "budgets": {"enabled": True, "window_steps": 1}}
    sphere = {"density_ratio": 2.0, "velocity": [0, 0, 0], "angular_velocity": [0, 0, 0],
              "motion": "fixed"}
    if flow == "couette":
        return {"name": "fixed-couette", "domain": {"size_in_diameters": [3, 3, 3]},
                "fluid": {"density": 1.0, "viscosity": 1.0},
                "walls": {"bottom_velocity": [0.0, 0.0], "top_velocity": [0.2, 0.0]},
                "particles": [dict(sphere, diameter=1.0, position_in_diameters=[1.5, 1.5, 1.5])],
                "time": {"t_end": 4.0, "dt": 0.05}, **common}
    return {"name": "fixed-poiseuille", "domain": {"size": [1.0, 1.0, 1.0]},
            "driving": {"re_ref": 1.0},
            "particles": [dict(sphere, diameter=1 / 3, position=[0.5, 0.5, 0.5])],
            "time": {"t_end": 0.5, "cfl": 0.5}, **common}


def paper_short_scene():
    return load_scene(REPO / "config/scenes/paper.yaml",
                      ["grid.cells_per_diameter=12", "time.t_end=0.25", "budgets.window_steps=2",
                       "output.checkpoint_every=0"])


def run_tables(scene, out):
    sim = Simulation(scene)
    sim.run(out, progress=False)
    run = budgets.load_run(out)
    return sim, run, budgets.compute(out, run=run)


# Tolerances of the checks, per scene, three times the value measured (in the comments) unless
# said otherwise. Units: sigma_ref per plane area (the units of the budgets); the sphere traction
# relative to F_IBM,x.
TOLERANCES = {
    "couette": {  # steady to 5e-4 sigma_ref (eq10_step.residual_steady) at t = 4
        "eq10_step.residual": 1e-12,               # 5.6e-15: round-off (a bound, not 3 x)
        "checks.particle_stress_gap": 2e-5,        # 5.5e-6 of 1.686
        "checks.fluid_stress_exact_phi": 3.5e-3,   # 1.17e-3
        "checks.step_against_instantaneous": 2.3e-4,  # 7.7e-5
        "eq10_instantaneous.residual": 4e-4,       # 1.36e-4
        "sphere_traction": 3.8e-4,                 # 1.29e-4, surface at R + 3 h
    },
    "poiseuille": {  # steady to 1.4e-5 at t = 0.5
        "eq10_step.residual": 1e-12,               # 2.8e-16
        "checks.particle_stress_gap": 8e-6,        # 2.7e-6 of 0.800
        "checks.fluid_stress_exact_phi": 6e-4,     # 2.0e-4
        "checks.step_against_instantaneous": 2.3e-5,  # 7.8e-6
        "eq10_instantaneous.residual": 6.6e-6,     # 2.2e-6
        "sphere_traction": 3.8e-4,                 # 1.26e-4, surface at R + 3 h
    },
    "paper": {  # 12 cells per diameter, t = 0.25 t_ref, markers retracted by 0.3 h: still developing
        "eq10_step.residual": 1e-12,               # 2.6e-15: round-off
        "eq15_step.residual": 1e-12,               # 2.6e-16: round-off
        "checks.particle_stress_gap": 6.5e-4,      # 2.15e-4 (6.8e-4 with surface markers)
        "checks.fluid_stress_exact_phi": 1.2e-3,   # 3.99e-4 (1.09e-3)
        "checks.step_against_instantaneous": 3.8e-2,  # 1.25e-2: the change over a step (1.44e-2)
        "eq10_instantaneous.residual": 1.9e-3,     # 6.22e-4 (4.0e-4)
        "eq16.gap_unsteady_wall": 1e-12,           # 1.9e-15, with the wall footprint
        "eq16.gap_unsteady_clear_fluid": 1e-12,    # 2.6e-15
    },
}


def failures(values: dict, tolerances: dict) -> list:
    """The checks whose value exceeds its tolerance (the names of the red tests)."""
    return sorted(k for k, tol in tolerances.items() if not values[k] <= tol)


def scene_of(name):
    return paper_short_scene() if name == "paper" else resolve(fixed_sphere_scene(name))


def check_values(name, out):
    """The checks of scene ``name`` (``TOLERANCES``), run in ``out``."""
    sim, run, tables = run_tables(scene_of(name), out)
    v = budgets.residual_summary(tables)
    if name != "paper":
        g, fl = run["grid"], run["scene"]["fluid"]
        radius = sim.particles.radius[0]
        f = traction.sphere_surface_force(run["fields"], g, fl["viscosity"], fl["density"],
                                          run["scene"]["driving"]["body_force"],
                                          run["particle_position"][0], radius + 3 * g.dx)
        f_ibm = run["ledger"]["level_force_ibm"][0][0, 0]
        v["sphere_traction"] = abs(f[0] - f_ibm) / abs(f_ibm)
    return v


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """The checks of the three scenes with the code as it is (runs once per module)."""
    return {name: check_values(name, tmp_path_factory.mktemp(name)) for name in TOLERANCES}


# ----------------------------------------------------------------------------- the tests
@pytest.mark.parametrize("name", ["couette", "poiseuille"])
def test_fixed_sphere_particle_stress_against_the_traction(clean, name):
    """A fixed sphere in steady Couette flow and in Poiseuille flow (8 cells per diameter): the
    jump of the particle stress of Eq. 10 across the layer, A [Particle(y_lo) - Particle(y_hi)],
    is the IBM force on the particle; the control box gives the same force from the fields alone
    (gap 5.5e-6 and 2.7e-6 sigma_ref of 1.686 and 0.800), and the traction on the sphere R + 3 h
    (a closed surface outside the IBM supports, trilinear interpolation of p and grad u) agrees
    to 1.3e-4 of F_IBM,x. The fluid-phase stress with the exact sphere indicator differs from the
    8-corner one by 1.2e-3 and 2.0e-4 sigma_ref, the ledger's terms from the fields' by 7.7e-5 and
    7.8e-6, the instantaneous Eq. 10 closes to 1.4e-4 and 2.2e-6."""
    v = clean[name]
    print(name, {k: f"{v[k]:.2e}" for k in TOLERANCES[name]})
    assert failures(v, TOLERANCES[name]) == []
    assert v["checks.particle_stress_ddt_order"] == 2


def test_paper_scene_checks(clean):
    """The paper scene (12 cells per diameter, t = 0.25 t_ref, markers retracted by 0.3 h): the
    identities to round-off, the particle stress of Eq. 10 against the control box reaching down
    to the wall (2.2e-4 sigma_ref; the flow is developing, so the box's unsteady term is large),
    the instantaneous Eq. 10 at t_end (6.2e-4), the fluid-phase stress with the exact phi (4.0e-4)
    and Eq. 16 at the wall (with the wall footprint) and in the clear fluid (round-off)."""
    v = clean["paper"]
    print({k: f"{v[k]:.2e}" for k in TOLERANCES["paper"]})
    assert failures(v, TOLERANCES["paper"]) == []
    assert v["checks.particle_stress_gap_steady"] > 0.1  # the unsteady term matters here


def test_eq15_profile_is_the_plane_average_of_the_kernel(tmp_path):
    """The coarse-grained profiles of Eq. 15 (analytic C(y) from the antiderivative of the kernel)
    against C(y) of the 3-D kernel plane-averaged by quadrature, for every force of a short paper
    run."""
    scene = load_scene(REPO / "config/scenes/paper.yaml",
                       ["grid.cells_per_diameter=8", "time.t_end=0.05", "output.checkpoint_every=0"])
    _, run, tables = run_tables(scene, tmp_path)
    g, L = run["grid"], run["ledger"]
    pos = L["step_position_end"][-1][0]
    w = scene["budgets"]["kernel_width"] * scene["particles"][0]["diameter"] / 2
    c = plane_averaged_kernel_above(g.y_face, pos, w, g.lx, g.ly, g.lz)
    s, T = scene["reference"]["sigma_ref"], L["step_duration"].sum()
    names = ("inner", "ibm", "gravity", "collision")
    forces = {n: L[f"step_impulse_{n}"].sum(axis=0)[0, 0] / T for n in names}
    scale = max(abs(f) for f in forces.values())
    worst = max(np.abs(tables["eq15_step"][f"force_{n}"].to_numpy() * s * g.lx * g.lz
                       - forces[n] * c).max() for n in names) / scale
    print(f"Eq. 15 profiles against the quadrature: {worst:.2e} of the largest force")
    assert worst < 2.5e-9, worst  # 8.3e-10 measured: the error of the quadrature


# ----------------------------------------------------------------------------- mutations
def random_phi(seed):
    """phi replaced by random numbers in [0, 1) on the box of the 8-corner rule."""
    rng = np.random.default_rng(seed)

    def edge_phi(centre, r, h, ny):
        lo, phi = edge_fraction(centre, r, h, ny)
        return lo, rng.random(phi.shape)
    return edge_phi


def random_phi_all(seed):
    """The ledger's batched phi (``geometry.edge_fractions``: every particle's box at once)
    replaced by random numbers in [0, 1) on the boxes."""
    rng = np.random.default_rng(seed)

    def edge_phis(x, radius, h, ny, lo, alpha):
        edge_fractions(x, radius, h, ny, lo, alpha)
        alpha[...] = rng.random(alpha.shape)
    return edge_phis


_particle_forces = ledger_module.MomentumLedger.particle_forces


def _dropping_force(name):
    def particle_forces(self, particles, span, *args):
        _particle_forces(self, particles, span, *args)
        self.current[f"impulse_{name}"] -= span * particles.forces[f"force_{name}"]
    return particle_forces


_edge_phi_profiles = ledger_module.MomentumLedger._edge_phi_profiles


def _dropping_phi_term(which):
    def edge_phi_profiles(self, u, v):
        visc, conv = _edge_phi_profiles(self, u, v)
        return (0 * visc, conv) if which == "viscous" else (visc, 0 * conv)
    return edge_phi_profiles


def _one_percent_off(weights, k):
    return tuple(w * 1.01 if n == k else w for n, w in enumerate(weights))


# mutation: (scene, [(object, attribute, value)], checks that must turn red, checks that stay
# green: the step-integrated residual cannot see a wrong phi or a wrong split)
MUTATIONS = {
    "phi_random": ("couette", [(ledger_module, "edge_fractions", random_phi_all(1)),
                               (budgets, "edge_fraction", random_phi(2))],
                   ["checks.fluid_stress_exact_phi", "checks.step_against_instantaneous"],
                   ["eq10_step.residual"]),
    "phi_random_in_the_analysis": ("paper", [(budgets, "edge_fraction", random_phi(2))],
                                   ["checks.fluid_stress_exact_phi",
                                    "checks.step_against_instantaneous"],
                                   ["eq10_step.residual"]),
    "gamma_2_in_the_ledger": ("paper", [(ledger_module, "GAMMA", _one_percent_off(GAMMA, 1))],
                              ["eq10_step.residual"], []),
    "alpha_1_in_the_ledger": ("couette", [(ledger_module, "ALPHA", _one_percent_off(ALPHA, 0))],
                              ["eq10_step.residual", "checks.particle_stress_gap",
                               "eq10_instantaneous.residual"], []),
    "gamma_2_in_the_solver": ("paper", [(fluid_module, "GAMMA", _one_percent_off(GAMMA, 1))],
                              ["eq10_step.residual"], []),
    "ibm_force_dropped": ("paper", [(ledger_module.MomentumLedger, "ibm_force",
                                     lambda *args: None)],
                          ["eq10_step.residual", "checks.particle_stress_gap",
                           "eq10_instantaneous.residual"], []),
    "collision_force_dropped": ("paper", [(ledger_module.MomentumLedger, "particle_forces",
                                           _dropping_force("collision"))],
                                ["eq15_step.residual", "eq16.gap_unsteady_wall"],
                                ["eq10_step.residual"]),
    "inner_fluid_force_dropped": ("paper", [(ledger_module.MomentumLedger, "particle_forces",
                                             _dropping_force("inner"))],
                                  ["eq15_step.residual"], ["eq10_step.residual"]),
    "phi_viscous_stress_dropped": ("couette", [(ledger_module.MomentumLedger,
                                                "_edge_phi_profiles",
                                                _dropping_phi_term("viscous"))],
                                   ["checks.step_against_instantaneous"],
                                   ["eq10_step.residual"]),
}


@pytest.mark.parametrize("mutation", sorted(MUTATIONS))
def test_mutation_turns_a_check_red(mutation, monkeypatch, tmp_path):
    """Each mutation of the ledger, the solver's RK weights or the budgets' phi makes the checks
    listed for it fail (mutation -> failing checks; docs/methods.md §8), while the step-integrated
    residual stays at round-off for the mutations it cannot see."""
    scene, patches, red, green = MUTATIONS[mutation]
    for obj, name, value in patches:
        monkeypatch.setattr(obj, name, value)
    values = check_values(scene, tmp_path)
    failed = failures(values, TOLERANCES[scene])
    print(mutation, "->", failed)
    assert set(red) <= set(failed), (failed, {k: values[k] for k in red})
    assert not set(green) & set(failed), failed


def test_mutation_random_phi_fails_the_geometry_check():
    """The plane-averaged phi check of the geometry turns red with random phi."""
    e = plane_phi_errors(random_phi(3), cpd=(12, 24))
    assert e[-1] > 1.8e-3, e

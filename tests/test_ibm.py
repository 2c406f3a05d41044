"""Immersed boundary method (issue 3): kernel, markers, momentum consistency, rigid-body forcing.

References: the 3-point kernel of Roma, Peskin & Berger, J. Comput. Phys. 153:509 (1999), whose
defining moment conditions are sum_j phi(r - j) = 1, sum_j (r - j) phi(r - j) = 0 and
sum_j phi(r - j)^2 = 1/2; the marker shell of Uhlmann, J. Comput. Phys. 209:448 (2005).
"""
import math

import numpy as np
import pytest

from rollsphere.dynamics import ibm
from rollsphere.discrete import kernel
from rollsphere.discrete.rk3 import ALPHA
from rollsphere.scene import resolve
from rollsphere.dynamics.simulation import Simulation


def test_kernel_moment_conditions():
    r = np.random.default_rng(0).uniform(-3, 3, 200)
    for x in r:
        j = np.arange(math.floor(x) - 3, math.floor(x) + 4)
        w = np.array([kernel.roma(x - jj) for jj in j])
        assert abs(w.sum() - 1) < 1e-14
        assert abs(((x - j) * w).sum()) < 1e-14
        assert abs((w ** 2).sum() - 0.5) < 1e-14


def test_support_weights_are_the_kernel():
    """The supports' weights (one shared root per support, kernel.support) are the kernel of
    [RPB99] (kernel.roma, docs/methods.md §4's formula) at the three support points, for both staggered
    offsets."""
    h = 0.1
    for xm in np.random.default_rng(1).uniform(-1, 1, 300):
        for o in (0.0, 0.5):
            i0, w0, w1, w2 = kernel.support.py_func(xm, o, h)
            s = xm / h - o
            ref = [kernel.roma.py_func(s - (i0 + a)) for a in range(3)]
            assert np.abs(np.array([w0, w1, w2]) - ref).max() < 1e-15, (xm, o)


@pytest.mark.parametrize("radius_cells", [3.0, 6.0, 12.0])
def test_marker_volumes_tile_the_shell(radius_cells):
    h = 0.1
    r = radius_cells * h
    n = ibm.marker_count(r, h)
    shell = 4 * math.pi / 3 * ((r + h / 2) ** 3 - (r - h / 2) ** 3)
    assert abs(n * ibm.marker_volume(r, h, n) - shell) < 1e-14 * shell
    pts = ibm.fibonacci_sphere(n)
    assert np.allclose(np.linalg.norm(pts, axis=1), 1, atol=1e-14)
    assert np.abs(pts.mean(axis=0)).max() < 1e-2
    # spacing about h: the nearest-neighbour distance on the sphere
    d = np.linalg.norm(pts[:, None] - pts[None, :], axis=2) + np.eye(n) * 9
    spacing = r * d.min(axis=1).mean()
    assert 0.7 * h < spacing < 1.3 * h


def sphere_scene(y_over_d=0.5, cpd=12, motion="fixed", loops=2, cfl=0.5, **extra):
    raw = {
        "domain": {"size_in_diameters": [2, 2, 2]},
        "grid": {"cells_per_diameter": cpd},
        "driving": {"re_ref": 10},
        "particles": [{"diameter": 0.5, "density_ratio": 2.1,
                       "position_in_diameters": [1.0, y_over_d, 1.0], "motion": motion,
                       "velocity": [0, 0, 0], "angular_velocity": [0, 0, 0]}],
        "ibm": {"forcing_loops": loops},
        "time": {"t_end": 1.0, "cfl": cfl},
    }
    raw.update(extra)
    return resolve(raw)


@pytest.mark.parametrize("y_over_d, clearance", [(0.5, 1.5), (0.52, 1.5), (1.0, 1.5), (0.5, 0.5),
                                                  (0.52, 0.0), (0.51, 1.0)])
def test_spread_momentum_lands_on_own_unknowns(y_over_d, clearance):
    """sum of the spread force = -(force on the particle), per loop, also where the shell touches the
    wall; nothing lands on a wall row of v. With ibm.wall_clearance below 1.5 the supports of the
    markers nearer the wall are clipped there and renormalised: the same holds."""
    sim = Simulation(sphere_scene(y_over_d, ibm={"wall_clearance": clearance}))
    g, b, p = sim.grid, sim.ibm, sim.particles
    p.u[0] = [0.3, -0.1, 0.2]
    p.omega[0] = [1.0, -2.0, 0.5]
    b.place(p.x, p.u, p.omega)
    star = sim.fluid.star
    for arr in (star.u, star.v, star.w):
        arr[...] = 0.0
    c = 2 * ALPHA[0] * 0.01
    for loop in range(3):
        before = [a.sum() for a in (star.u, star.v, star.w)]
        b.reset()
        b.force(0, 0.01, star)
        spread = np.array([a.sum() - s0 for a, s0 in zip((star.u, star.v, star.w), before)])
        spread *= g.cell_volume * sim.fluid.rho / c
        assert np.abs(spread + b.f_ibm_particle[0]).max() < 1e-13 * np.abs(b.f_ibm_particle).max()
        assert not star.v[:, 0, :].any() and not star.v[:, -1, :].any()
    if y_over_d < 0.6:
        assert b.active.all() == (clearance == 0.0)  # the wall switches off those near it
        wy = b.weights[b.active][:, :, 1, :]
        np.testing.assert_allclose(wy.sum(axis=-1), 1.0, rtol=1e-14)
        near = b.xm[b.active, 1] < 1.5 * g.dy  # their supports reach a wall row: clipped
        assert near.any() == (clearance < 1.5)
        if clearance < 1.5:
            default = Simulation(sphere_scene(y_over_d))
            default.ibm.place(p.x, p.u, p.omega)
            assert b.active.sum() > default.ibm.active.sum()


FORCINGS = [{"forcing": "cg"}, {"forcing": "cg", "wall_clearance": 0.5}] + [
    {"forcing": "loops", "forcing_loops": n, "loop_stage": stage}
    for n in (0, 2, 5) for stage in ("predictor", "helmholtz")]


@pytest.mark.parametrize("raw_ibm", FORCINGS, ids=lambda d: "-".join(str(v) for v in d.values()))
@pytest.mark.parametrize("cfl", [0.5, 0.125])
def test_fixed_sphere_on_wall_global_momentum_balance(raw_ibm, cfl):
    """driving = wall shear + force on the sphere + d/dt fluid momentum, to 1e-10 of the driving,
    for the converged forcing and for 0, 2, 5 extra loops on u~ (before the Helmholtz solve) or on
    u* (after it)."""
    sim = Simulation(sphere_scene(0.5, cfl=cfl, ibm=raw_ibm))
    for _ in range(2):
        sim.step(sim.next_dt())
    sim.attach_ledger()
    for _ in range(4):
        sim.step(sim.next_dt())
    bal = sim.detach_ledger().global_balance()
    assert abs(bal["fluid_residual"]) < 1e-10 * bal["driving"], bal
    assert abs(bal["ibm_reaction_residual"]) < 1e-10 * bal["driving"], bal
    assert bal["ibm_on_particles"] > 0.01 * bal["driving"]  # the sphere takes a real share


def dragged_sphere(forcing, loops=2, cpd=12, steps=20, stage="predictor"):
    """A sphere dragged at constant speed 0.5 through fluid at rest for ``steps`` steps; returns
    the simulation, dt and the speed, ready for the next sub-step's predictor."""
    scene = sphere_scene(1.0, cpd=cpd, motion="prescribed", cfl=0.5,
                         ibm={"forcing": forcing, "forcing_loops": loops, "loop_stage": stage})
    scene["driving"]["body_force"] = [0.0, 0.0, 0.0]
    scene["initial"]["flow"] = "rest"
    sim = Simulation(scene)
    speed = 0.5
    sim.particles.u[0] = [speed, 0.0, 0.0]
    dt = 0.5 * sim.grid.dx / speed
    for _ in range(steps):
        sim.step(dt)
    sim.fluid.predictor(0, dt)
    sim.ibm.place(sim.particles.x, sim.particles.u, sim.particles.omega)
    sim.ibm.reset()
    return sim, dt, speed


def marker_errors_after_loops(loops, cpd=12, steps=20):
    """The rms marker-velocity error |U_l - U_d| / |u_p| of the dragged sphere after each loop of
    multi-direct forcing on u~ (the default loop stage)."""
    sim, dt, speed = dragged_sphere("loops", loops, cpd, steps)
    f, b = sim.fluid, sim.ibm
    errors = []
    for _ in range(1 + loops):
        b.force(0, dt, f.star)
        errors.append(b.marker_error(f.star) / speed)
    return errors


def test_multi_direct_forcing_loops_converge_slowly():
    """Each loop of multi-direct forcing lowers the marker error by less than half at best: the
    kernel's self-overlap is sum phi^2 = 1/2 per direction, so a loop under-corrects."""
    errors = marker_errors_after_loops(8)
    assert all(b < a for a, b in zip(errors, errors[1:]))
    assert errors[3] < 0.5 * errors[0]
    assert errors[-1] > 1e-3, errors  # why the default forcing is the converged one


def test_multi_direct_forcing_on_u_star_after_14_loops():
    """docs/methods.md §3's variant (extra loops on u* after the Helmholtz solve, 2 of them in the steps
    before): each loop roughly halves the marker error, and 14 bring it below 1e-3 of the speed."""
    sim, dt, speed = dragged_sphere("loops", 2, stage="helmholtz")
    f, b = sim.fluid, sim.ibm
    b.force(0, dt, f.star)
    f.helmholtz(0, dt)
    errors = [b.marker_error(f.star) / speed]
    for _ in range(14):
        b.force(0, dt, f.star)
        errors.append(b.marker_error(f.star) / speed)
    assert all(b < a for a, b in zip(errors, errors[1:]))
    assert errors[3] < 0.5 * errors[0]
    assert errors[-1] < 1e-3, errors


@pytest.mark.parametrize("tol", [1e-3, 1e-5])
def test_rigid_body_velocity_enforced_at_markers(tol):
    """The converged forcing (ibm.forcing = cg) meets the rigid-body velocity at the markers to
    below tol of the particle speed (rms), from a cold start, and the force it spreads is the
    force the particle feels."""
    sim, dt, speed = dragged_sphere("cg")
    f, b = sim.fluid, sim.ibm
    b.fm[...] = 0.0
    before = [a.sum() for a in (f.star.u, f.star.v, f.star.w)]
    iterations = b.force_converged(0, dt, f.star, tol, 500)
    assert 0 < iterations < 500
    assert b.marker_error(f.star) / speed < tol
    c = 2 * ALPHA[0] * dt
    spread = np.array([a.sum() - s0 for a, s0 in zip((f.star.u, f.star.v, f.star.w), before)])
    spread *= sim.grid.cell_volume * sim.fluid.rho / c
    assert np.abs(spread + b.f_ibm_particle[0]).max() < 1e-12 * np.abs(b.f_ibm_particle).max()


@pytest.mark.parametrize("ratio, expected", [(2.1, "cg"), (1.5, "cg"), (1.0, "loops"), (0.5, "loops")])
def test_auto_forcing_follows_the_density_ratio(ratio, expected):
    """ibm.forcing = auto: converged forcing for particles heavier than 1.5 rho_f, the damped
    loops for lighter ones (scene.CG_MIN_DENSITY_RATIO); an explicit choice is kept."""
    raw = {"domain": {"size_in_diameters": [2, 2, 2]}, "grid": {"cells_per_diameter": 8},
           "driving": {"re_ref": 10},
           "particles": [{"diameter": 0.5, "density_ratio": ratio,
                          "position_in_diameters": [1.0, 1.0, 1.0]}],
           "time": {"t_end": 1.0}}
    assert resolve(raw)["ibm"]["forcing"] == expected
    raw["ibm"] = {"forcing": "loops"}
    assert resolve(raw)["ibm"]["forcing"] == "loops"


def test_marker_retraction_moves_markers_and_torque_arms():
    """ibm.marker_retraction = r_d: the markers sit at R - r_d h from the centre [Breugem 2012],
    N_L dV_l tiles the shell of that sphere, U_d and the torque use the marker positions, and the
    spread force still equals minus the force on the particle."""
    rd = 0.3
    sim = Simulation(sphere_scene(1.0, ibm={"forcing": "cg", "marker_retraction": rd}))
    b, p, h = sim.ibm, sim.particles, sim.grid.dx
    r_m = p.radius[0] - rd * h
    p.omega[0] = [0.0, 0.0, 2.0]
    b.place(p.x, p.u, p.omega)
    dist = np.linalg.norm(b.xm - p.x[0], axis=1)
    assert np.abs(dist - r_m).max() < 1e-14
    n = b.n_markers
    assert n == ibm.marker_count(r_m, h)
    shell = 4 * math.pi / 3 * ((r_m + h / 2) ** 3 - (r_m - h / 2) ** 3)
    assert abs(b.dv.sum() - shell) < 1e-13 * shell
    # U_d = omega x (X - x_p): speed omega r_m sin(theta) about the z axis
    rel = b.xm - p.x[0]
    assert np.abs(b.ud[:, 0] + 2.0 * rel[:, 1]).max() < 1e-14
    # a force F e_x on one marker acts on the arm r_m n_l
    b.fm[...] = 0.0
    b.fm[0, 0] = 1.0
    b.reset()
    ibm.add_particle_force(b.owner, b.unit, b.marker_radius, b.fm, b.dv, b.active, 1.0,
                           b.f_ibm_particle, b.t_ibm_particle)
    arm = r_m * b.unit[0]
    assert np.allclose(b.t_ibm_particle[0], np.cross(arm, [b.dv[0], 0, 0]), atol=1e-15)
    # momentum consistency with the retracted shell
    star = sim.fluid.star
    for arr in (star.u, star.v, star.w):
        arr[...] = 0.0
    b.reset()
    before = [a.sum() for a in (star.u, star.v, star.w)]
    b.force_converged(0, 0.01, star, 1e-6, 500)
    c = 2 * ALPHA[0] * 0.01
    spread = np.array([a.sum() - s0 for a, s0 in zip((star.u, star.v, star.w), before)])
    spread *= sim.grid.cell_volume * sim.fluid.rho / c
    assert np.abs(spread + b.f_ibm_particle[0]).max() < 1e-12 * np.abs(b.f_ibm_particle).max()
    assert b.marker_error(star) < 1e-6 * 2.0 * r_m

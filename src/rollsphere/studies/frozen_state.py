"""How the particle forces depend on dt, from one flow state (docs/ibm_time_accuracy.md, §2):
``rollsphere frozen-state-forces SCENE``.

Runs a scene to t0 at one CFL number, then continues from that same state at several CFL numbers
and reports the forces averaged over a window (after a short settling time, since a change of dt
makes the direct forcing correct the previous step's slip at once). Times are in solver units.
The prescribed sliding sphere of the document:

    rollsphere frozen-state-forces config/scenes/paper.yaml --t0 1.0 \
        --set ibm.forcing_loops=2 --set particles.0.motion=prescribed \
        --set 'particles.0.velocity=[0.5,0,0]' --set 'particles.0.angular_velocity=[0,0,-1.7]'
"""
from __future__ import annotations

import copy

import numpy as np

FORCES = ("force_hydro", "torque_hydro", "force_ibm", "force_inner", "force_collision")


def advance_to(sim, t):
    """Steps of the scene's own size until t is passed (no short last step: a sudden change of dt
    is itself a transient of the direct forcing)."""
    while sim.time < t - 1e-12:
        sim.step(sim.stable_dt())


def frozen_state_forces(scene_path, sets=(), t0=1.0, cfl0=0.25, cfls=(0.5, 0.25, 0.125, 0.0625),
                        settle=0.02, window=0.1, echo=print) -> list[dict]:
    """The scene (with ``sets`` overrides) run to ``t0`` at CFL ``cfl0``, then from that state at
    each CFL of ``cfls``: after ``settle``, the forces of particle 0 averaged over ``window``
    (time-weighted step averages), and its velocity at the end. ``echo`` gets one line for the
    state and one per CFL number; returns one dict per CFL number."""
    from ..dynamics.simulation import Simulation
    from ..scene import load_scene

    scene = load_scene(scene_path, [f"time.cfl={cfl0}", "budgets.enabled=false",
                                    "output.history_every=1"] + list(sets))
    sim = Simulation(scene)
    advance_to(sim, t0)
    state, t_start, n_start = copy.deepcopy(sim.state_dict()), sim.time, sim.step_count
    echo(f"state at t = {t_start:.6f}: u_p = {sim.particles.u[0, 0]:.6f}, "
         f"omega_p = {sim.particles.omega[0, 2]:.6f}")
    rows = []
    for cfl in cfls:
        sim.scene["time"]["cfl"] = cfl
        sim.load_state_dict(copy.deepcopy(state))
        sim.time, sim.step_count = t_start, n_start
        advance_to(sim, t_start + settle)
        impulse = {k: np.zeros(3) for k in FORCES}
        t1 = sim.time
        while sim.time < t1 + window - 1e-12:
            dt = sim.stable_dt()
            sim.step(dt)
            for k in FORCES:  # the step-averaged forces of the step just taken
                impulse[k] += dt * sim.step_forces[k][0]
        m = {k: v / (sim.time - t1) for k, v in impulse.items()}
        m.update(cfl=cfl, u_p=float(sim.particles.u[0, 0]), omega_p=float(sim.particles.omega[0, 2]))
        echo(f"cfl {cfl:<7g} F_h = ({m['force_hydro'][0]:.6f}, {m['force_hydro'][1]:.6f})  "
             f"T_h,z = {m['torque_hydro'][2]:.6f}  F_IBM,x = {m['force_ibm'][0]:.6f}  "
             f"F_r,x = {m['force_inner'][0]:.6f}  F_c,x = {m['force_collision'][0]:.6f}  "
             f"u_p = {m['u_p']:.6f}  omega_p = {m['omega_p']:.6f}")
        rows.append(m)
    return rows

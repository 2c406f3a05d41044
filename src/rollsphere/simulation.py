"""The time loop: builds the solver from a resolved scene, advances it, checkpoints and writes outputs.

    sim = Simulation(scene, threads=1)
    sim.run(out_dir)          # run.h5, run.xmf, summary.json in out_dir

One step: choose dt (CFL or fixed, shortened to land on snapshot times and t_end, graded at the
start if asked), three RK3 sub-steps (fluid predictor, immersed-boundary forcing, Helmholtz,
projection, particle update), blow-up check, history, snapshot and checkpoint. The forcing is
solved to convergence on u~ (``ibm.forcing: cg``) or done in loops of multi-direct forcing, on u~
or, with ``ibm.loop_stage: helmholtz``, the extra loops after the Helmholtz solve.

Why the extra loops act on u~ by default: with the whole forcing in the right-hand side of the
Crank-Nicolson solve, a steady state satisfies the discrete steady equations with the forcing of
all loops, and its slip at the markers is the residual of the last loop (which falls with the
loops). Forcing u* after the solve adds alpha dt nu L f' to the steady equations, so the forces
then depend on dt much more (measured in docs/ibm_time_accuracy.md).
"""
from __future__ import annotations

import json
import math
import os
import signal
import sys
import time as _time
from pathlib import Path

import h5py
import numpy as np

from . import io
from .collisions import CollisionModel, CollisionParams, integrate
from .fluid import ALPHA, C_START, FluidStepper
from .grid import Grid
from .ibm import ImmersedBoundary
from .ledger import MomentumLedger
from .particles import FORCE_NAMES, STATE_NAMES, Particles
from .scene import laminar_profile

CHECKPOINT_FORMAT = "rollsphere-checkpoint-1"


def _fault_injection(where: str, step: int):
    """Test hook: ROLLSPHERE_KILL_AT=<where>:<step> kills the process with SIGKILL there (used by
    the tests to kill a run in the middle of a step loop or of a checkpoint write)."""
    spec = os.environ.get("ROLLSPHERE_KILL_AT")
    if spec and spec == f"{where}:{step}":
        os.kill(os.getpid(), signal.SIGKILL)


class BlowUpError(RuntimeError):
    """The run became unstable; ``str()`` is one line with time, step and likely cause."""


class CheckpointError(RuntimeError):
    """A checkpoint could not be used for resuming."""


def build_grid(scene) -> Grid:
    d, g = scene["domain"], scene["grid"]
    return Grid(g["nx"], g["ny"], g["nz"], d["lx"], d["ly"], d["lz"])


class Simulation:
    def __init__(self, scene: dict, threads: int = 1):
        """``threads``: numba and FFTW threads (numba's count is process-wide: it is set here)."""
        import numba

        self.scene = scene
        self.threads = threads
        numba.set_num_threads(threads)
        self.grid = build_grid(scene)
        fl, wl = scene["fluid"], scene["walls"]
        self.fluid = FluidStepper(self.grid, fl["density"], fl["viscosity"],
                                  scene["driving"]["body_force"], wl["bottom_velocity"],
                                  wl["top_velocity"], threads, scene["numerics"]["fft"])
        self.time = 0.0
        self.step_count = 0
        self.max_divergence = 0.0
        self.snapshots: list[dict] = []
        self._stats = None
        self._snapshot_times = list(scene["output"]["snapshots"])
        self.set_initial_flow()
        # the scene decides the work: no particle, no IBM, no particle update, no collisions
        self.particles = self.ibm = self.collisions = None
        self.inner_fluid, self.forcing_loops = scene["ibm"]["inner_fluid"], scene["ibm"]["forcing_loops"]
        # extra forcing loops on u~ (before the Helmholtz solve) or on u* (after it)
        ib = scene["ibm"]
        before = ib["loop_stage"] == "predictor"
        self.loops_before = self.forcing_loops if before else 0
        self.loops_after = 0 if before else self.forcing_loops
        # or the marker system solved by conjugate residuals on u~ (tolerance, iterations)
        self.cg = ((ib["cg_tolerance"], ib["cg_max_iterations"])
                   if ib["forcing"] == "cg" and scene["particles"] else None)
        if self.cg:
            self.loops_after = 0
        # most in a sub-step, total, sub-steps, sub-steps stopped at ibm.cg_max_iterations: a
        # diagnostic of this process (summary.json)
        self.cg_iterations = [0, 0, 0, 0]
        self.history: dict[str, list] = {}
        if scene["particles"]:
            d = scene["domain"]
            self.particles = Particles(scene["particles"], fl["density"], scene["gravity"],
                                       d["lx"], d["lz"])
            self.ibm = ImmersedBoundary(self.grid, self.particles.radius, fl["density"],
                                        ib["marker_retraction"])
            lin, ang = self.ibm.inner_integrals(self.fluid.state, self.particles.x)
            self.particles.inner_lin[...] = lin
            self.particles.inner_ang[...] = ang
            self.collisions = self.make_collision_model()
            # forces of the last step, averaged with the RK3 weights (history and summary)
            self._step_force_block = np.zeros_like(self.particles.force_block)
            self._step_forces = {name: self._step_force_block[i] for i, name in enumerate(FORCE_NAMES)}
            self.record_history()
        self.ledger = None
        if scene["budgets"]["enabled"]:
            self.attach_ledger(scene["budgets"]["window_steps"])

    def make_collision_model(self):
        """The [B17] model, only for scenes with free particles and collisions enabled."""
        c, p = self.scene["collisions"], self.particles
        if not c["enabled"] or not p.free.any():
            return None
        fl, wl = self.scene["fluid"], self.scene["walls"]
        params = CollisionParams(
            mu_f=fl["viscosity"], rho_f=fl["density"], h=self.grid.dx,
            gravity=float(np.linalg.norm(self.scene["gravity"])), e_dry=c["e_dry"],
            poisson_ratio=c["poisson_ratio"], mu_s=c["mu_s"], mu_k=c["mu_k"],
            zeta_min=c["zeta_min"], lubrication_range=c["lubrication_range"],
            contact_steps=c["contact_steps"], st_crit=c["st_crit"], substeps=tuple(c["substeps"]))
        d = self.scene["domain"]
        walls = np.array([[wl["bottom_velocity"][0], 0.0, wl["bottom_velocity"][1]],
                          [wl["top_velocity"][0], 0.0, wl["top_velocity"][1]]])
        return CollisionModel(params, p.radius, p.mass, p.inertia, p.free, d["lx"], d["ly"],
                              d["lz"], wall_velocity=walls)

    def collide_function(self, k, dt):
        """The collision-resolving integration of sub-step k, for ``Particles.update``."""
        model, p = self.collisions, self.particles
        t_sub = self.time + C_START[k] * dt
        n_sub = model.params.substeps[k]

        def collide(span, f_ext, t_ext, mass, inertia):
            res = integrate(model, t_sub, dt, span, n_sub, p.x, p.u, p.omega, f_ext, t_ext, mass,
                            inertia, p.free)
            free = p.free
            p.x[free], p.u[free], p.omega[free] = res["x"][free], res["u"][free], res["omega"][free]
            for part in ("normal", "tangential", "lubrication"):
                p.forces[f"force_collision_{part}"][...] = res[f"force_{part}"]
            return res["force"], res["torque"]

        return collide

    def attach_ledger(self, window: int = 1) -> MomentumLedger:
        """Start accumulating the applied x-momentum terms (budgets, momentum balance)."""
        self.ledger = MomentumLedger(self.fluid, self.particles, window)
        self.fluid.ledger = self.ledger
        if self.ibm is not None:
            self.ibm.ledger = self.ledger
        return self.ledger

    def detach_ledger(self) -> MomentumLedger:
        ledger = self.ledger
        self.ledger = self.fluid.ledger = None
        if self.ibm is not None:
            self.ibm.ledger = None
        return ledger

    # ------------------------------------------------------------------ set-up
    def set_initial_flow(self):
        s = self.fluid.state
        if self.scene["initial"]["flow"] == "laminar":
            g, sc = self.grid, self.scene
            mu, f = sc["fluid"]["viscosity"], sc["driving"]["body_force"]
            wb, wt = sc["walls"]["bottom_velocity"], sc["walls"]["top_velocity"]
            s.u[...] = laminar_profile(g.y_centre, g.ly, mu, f[0], wb[0], wt[0])[None, :, None]
            s.w[...] = laminar_profile(g.y_centre, g.ly, mu, f[2], wb[1], wt[1])[None, :, None]

    # ------------------------------------------------------------------ time step
    def stable_dt(self) -> float:
        """dt from the advective CFL number (METHODS 3), limited by the body-force acceleration
        (sqrt(CFL h / |f|), so that a run from rest takes finite steps) and time.dt_max."""
        t = self.scene["time"]
        if t["dt"] is not None:
            return self.graded_start(t["dt"])
        if self._stats is None:
            self._stats = self.fluid.statistics()
        rate = self._stats[2]
        cfl = t["cfl"]
        h = min(self.grid.dx, self.grid.dy, self.grid.dz)
        acc = max(abs(a) for a in self.fluid.body_force) / self.fluid.rho
        if self.particles is not None:
            rate = max(rate, float(np.max(np.abs(self.particles.u).sum(axis=1))) / h)
            acc = max(acc, float(np.linalg.norm(self.scene["gravity"])))
        dt = cfl / rate if rate > 0 else math.inf
        if acc > 0:
            dt = min(dt, math.sqrt(cfl * h / acc))
        if t["dt_max"] is not None:
            dt = min(dt, t["dt_max"])
        if not math.isfinite(dt):
            raise BlowUpError("time.cfl: no flow, no driving and no dt_max: give time.dt or time.dt_max")
        return self.graded_start(dt)

    def graded_start(self, dt: float) -> float:
        """Graded start (``time.startup`` = T): the steps of t_n = T (n/N)^2 with N = 2T/dt, i.e.
        dt(t) = dt sqrt(t/T) + dt^2/(4T) until t = T. A particle that starts with a velocity different
        from the fluid's at its surface feels a force ~ t^(-1/2) (an impulsive start); equal steps
        integrate it with an error ~ dt^(1/2), this grading with one ~ dt. A function of t alone,
        so a resumed run takes the same steps."""
        ramp = self.scene["time"]["startup"]
        if ramp <= 0.0 or self.time >= ramp:
            return dt
        return min(dt, dt * math.sqrt(self.time / ramp) + dt * dt / (4.0 * ramp))

    def next_dt(self) -> float:
        """The step to take now. To land exactly on the next snapshot time or t_end without a
        sudden short step, the rest of the way is divided into equal steps no longer than the
        stable one: dt = rest / ceil(rest / dt_stable). (A sudden change of dt makes the direct
        forcing correct the previous step's slip with a force ~ 1/dt, a transient in F_IBM.)"""
        dt = self.stable_dt()
        targets = [ts for ts in self._snapshot_times if ts > self.time] + [self.scene["time"]["t_end"]]
        remaining = min(targets) - self.time
        n = max(1, math.ceil(remaining / dt * (1 - 1e-12)))
        return remaining / n

    def step(self, dt: float):
        fluid, ibm, parts = self.fluid, self.ibm, self.particles
        if parts is not None:
            self._step_force_block[...] = 0.0
        if self.ledger is not None:
            self.ledger.begin_step()
        for k in range(3):
            fluid.predictor(k, dt)
            if ibm is not None:
                ibm.place(parts.x, parts.u, parts.omega)
                ibm.reset()
                if self.cg is not None:
                    it = ibm.force_converged(k, dt, fluid.star, ALPHA[k], *self.cg)
                    self.cg_iterations[0] = max(self.cg_iterations[0], it)
                    self.cg_iterations[1] += it
                    self.cg_iterations[2] += 1
                    self.cg_iterations[3] += it >= self.cg[1]  # stopped at the iteration limit
                else:
                    for _ in range(1 + self.loops_before):
                        ibm.force(k, dt, fluid.star, ALPHA[k])
            fluid.helmholtz(k, dt)
            if ibm is not None:
                for _ in range(self.loops_after):
                    ibm.force(k, dt, fluid.star, ALPHA[k])
            fluid.project(k, dt)
            if parts is not None:
                self.update_particles(k, dt)
        self.time += dt
        self.step_count += 1
        if self.collisions is not None:
            self.collisions.note_contacts(self.time)
        if self.ledger is not None:
            self.ledger.end_step(self.time)
        self.check_health(dt)
        if parts is not None and self.step_count % self.scene["output"]["history_every"] == 0:
            self.record_history()

    def update_particles(self, k, dt):
        parts, ibm = self.particles, self.ibm
        if self.inner_fluid == "rigid":
            light = parts.free & (parts.mass_rigid <= 0.0)
            if light.any():
                ratio = float(parts.density[light].min() / parts.rho_f)
                raise BlowUpError(
                    f"blow-up at t = {self.time:.6g}, step {self.step_count + 1}: the rigid inner-fluid "
                    f"treatment has no inertia left at rho_p/rho_f = {ratio:g} (m_p - rho_f V_p <= 0); "
                    f"likely cause: density ratio below about 1.2 with ibm.inner_fluid = rigid "
                    f"(use integrated)")
        span = 2.0 * ALPHA[k] * dt
        lin, ang = ibm.inner_integrals(self.fluid.state, parts.x)
        collide = None
        if self.collisions is not None:
            parts.fluid_off[...] = self.collisions.fluid_forces_off(parts.x)
            collide = self.collide_function(k, dt)
        parts.update(span, ibm.f_ibm_particle, ibm.t_ibm_particle, lin, ang, self.inner_fluid,
                     collide)
        self._step_force_block += (span / dt) * parts.force_block
        if self.ledger is not None:
            self.ledger.particle_forces(parts, span)

    def record_history(self):
        """Particle state now and the forces averaged over the last step (RK3 weights)."""
        p = self.particles
        h = self.history
        h.setdefault("time", []).append(self.time)
        for name, arr in zip(STATE_NAMES, (p.x, p.u, p.omega)):
            h.setdefault(name, []).append(arr.copy())
        for name in FORCE_NAMES:
            h.setdefault(name, []).append(self._step_forces[name].copy())

    def check_health(self, dt):
        self._stats = self.fluid.statistics()  # reused by the next stable_dt
        div, vmax, _, finite = self._stats
        self.max_divergence = max(self.max_divergence, div)
        bound = self.scene["limits"]["max_velocity"]
        p = self.particles
        if p is not None:
            state = np.concatenate([p.x.ravel(), p.u.ravel(), p.omega.ravel()])
            finite = finite and bool(np.isfinite(state).all())
            vmax = max(vmax, float(np.abs(p.u).max()) if p.n else 0.0)
        if not finite or not vmax <= bound:
            what = "a non-finite velocity" if not finite else f"|u| = {vmax:.3g} > limits.max_velocity = {bound:g}"
            cause = (f"time step too large (time.cfl = {self.scene['time']['cfl']})"
                     if self.scene["time"]["dt"] is None else f"time step too large (time.dt = {dt:g})")
            ratio = float(np.min(p.density / p.rho_f)) if p is not None else math.inf
            if self.inner_fluid == "rigid" and ratio < 1.2:
                cause = (f"density ratio rho_p/rho_f = {ratio:g} below about 1.2 with "
                         f"ibm.inner_fluid = rigid (use integrated), or {cause}")
            elif ratio < 1.0 and (self.cg or self.forcing_loops > 0):
                forcing = ("ibm.forcing = cg" if self.cg
                           else f"ibm.forcing_loops = {self.forcing_loops}")
                cause = (f"density ratio rho_p/rho_f = {ratio:g} below 1 with {forcing} (the "
                         f"explicit inner-fluid force then feeds back; use a finer grid, or "
                         f"ibm.forcing = loops with ibm.forcing_loops = 0), or {cause}")
            raise BlowUpError(f"blow-up at t = {self.time:.6g}, step {self.step_count}: {what}; "
                              f"likely cause: {cause}")

    # ------------------------------------------------------------------ outputs
    def fields(self) -> dict:
        return {name: arr.copy() for name, arr in self.fluid.state.arrays().items()}

    def particle_positions(self):
        return None if self.particles is None else self.particles.x.copy()

    def take_snapshot(self):
        self.snapshots.append({"time": self.time, "fields": self.fields(),
                               "particle_position": self.particle_positions()})

    def particle_history(self):
        if self.particles is None:
            return None
        out = {name: np.array(v) for name, v in self.history.items()}
        p = self.particles
        out["attrs"] = {"diameter": p.diameter, "density": p.density, "motion": p.motion}
        return out

    def ledger_output(self):
        """The budget ledger for run.h5: whole-run totals and the last window's per-step records
        stacked along a first axis; None without budgets."""
        if self.ledger is None:
            return None
        L = self.ledger
        out = {f"total_{k}": v for k, v in L.totals.items()}
        for k in L.records[0]:
            out[f"step_{k}"] = np.stack([r[k] for r in L.records])
        return {"ledger": out}

    def particle_summary(self) -> list:
        if self.particles is None:
            return []
        p, f = self.particles, self._step_forces
        return [{"position": p.x[n].tolist(), "velocity": p.u[n].tolist(),
                 "angular_velocity": p.omega[n].tolist(),
                 "force_hydro": f["force_hydro"][n].tolist(), "torque_hydro": f["torque_hydro"][n].tolist(),
                 "force_ibm": f["force_ibm"][n].tolist(), "force_inner": f["force_inner"][n].tolist(),
                 "force_collision": f["force_collision"][n].tolist(),
                 "torque_collision": f["torque_collision"][n].tolist(),
                 "first_contact": self._first_contact(n)} for n in range(p.n)]

    def _first_contact(self, n):
        """Time, frozen approach speed u_in and St of particle n's first contact, or None."""
        fc = None if self.collisions is None else self.collisions.first_contact[n]
        if fc is None or not np.isfinite(fc[0]):
            return None
        return {"time": float(fc[0]), "u_in": float(fc[1]),
                "st": float(fc[2]) if np.isfinite(fc[2]) else None}

    def summary(self, wall_time: float) -> dict:
        tb, tt = self.fluid.wall_shear_stress()
        div, vmax, _, _ = self.fluid.statistics()
        return {
            "name": self.scene["name"], "time": self.time, "steps": self.step_count,
            "wall_time_s": wall_time, "cells": list(self.grid.shape), "threads": self.threads,
            "bulk_velocity": self.fluid.bulk_velocity(),
            "wall_shear_stress_bottom": tb, "wall_shear_stress_top": tt,
            "max_divergence": self.max_divergence, "final_divergence": div, "max_velocity": vmax,
            "reference": self.scene["reference"], "particles": self.particle_summary(),
            **({"cg_iterations_max": self.cg_iterations[0],
                "cg_iterations_mean": self.cg_iterations[1] / max(1, self.cg_iterations[2]),
                "cg_substeps_at_iteration_limit": self.cg_iterations[3]}
               if self.cg else {}),
        }

    def write_outputs(self, out_dir: Path, wall_time: float, argv=None):
        out_dir = Path(out_dir)
        prov = io.provenance(self.scene, self.threads, wall_time, argv)
        final = {"time": self.time, "fields": self.fields(), "particle_position": self.particle_positions()}
        h5 = out_dir / "run.h5"
        io.write_run(h5, self.grid, final, self.snapshots, self.particle_history(), prov,
                     self.ledger_output())
        io.write_xdmf(out_dir / "run.xmf", h5.name, self.grid, io.run_xdmf_entries(final, self.snapshots))
        summ = self.summary(wall_time)
        if self.ledger is not None:
            summ["momentum_balance"] = self.ledger.global_balance()
        io.write_json(out_dir / "summary.json", summ)
        return summ

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict:
        """Everything needed to continue the run bitwise: fluid fields (the RK3 history is empty
        at a step boundary, zeta_1 = 0), particles with their inner-fluid integrals, contact
        records, the budget ledger, particle histories and snapshots."""
        d = {f"fluid/{k}": v for k, v in self.fluid.state.arrays().items()}
        if self.particles is not None:
            d.update({f"particles/{k}": v for k, v in self.particles.state_dict().items()})
            d["particles/fluid_off"] = self.particles.fluid_off
            d.update({f"step_forces/{k}": v for k, v in self._step_forces.items()})
            d.update({f"history/{k}": np.array(v) for k, v in self.history.items()})
        if self.collisions is not None:
            d.update({f"collisions/{k}": v for k, v in self.collisions.state_dict().items()})
        if self.cg is not None:
            d["ibm/fm"] = self.ibm.fm  # the first guess of the next sub-step's solve
        if self.ledger is not None:
            d.update({f"ledger/{k}": v for k, v in self.ledger.state_dict().items()})
        for n, snap in enumerate(self.snapshots):
            d[f"snapshots/{n:04d}/time"] = np.array([snap["time"]])
            d.update({f"snapshots/{n:04d}/fields/{k}": v for k, v in snap["fields"].items()})
            if snap["particle_position"] is not None:
                d[f"snapshots/{n:04d}/particle_position"] = snap["particle_position"]
        return d

    def load_state_dict(self, d: dict):
        def sub(prefix):
            return {k[len(prefix):]: v for k, v in d.items() if k.startswith(prefix)}

        for name, arr in self.fluid.state.arrays().items():
            arr[...] = d[f"fluid/{name}"]
        if self.particles is not None:
            self.particles.load_state_dict(sub("particles/"))
            self.particles.fluid_off[...] = d["particles/fluid_off"]
            for k, v in sub("step_forces/").items():
                self._step_forces[k][...] = v
            self.history = {k: list(v) for k, v in sub("history/").items()}
        if self.collisions is not None:
            self.collisions.load_state_dict(sub("collisions/"))
        if self.cg is not None:
            self.ibm.fm[...] = d["ibm/fm"]
        if self.ledger is not None:
            self.ledger.load_state_dict(sub("ledger/"))
        snaps = sorted({k.split("/")[1] for k in d if k.startswith("snapshots/")})
        self.snapshots = []
        for n in snaps:
            s = sub(f"snapshots/{n}/")
            self.snapshots.append({"time": float(s["time"][0]),
                                   "fields": {k[7:]: v for k, v in s.items() if k.startswith("fields/")},
                                   "particle_position": s.get("particle_position")})
        self._stats = None

    # scene keys that may change between a checkpoint and a resumed run
    RESUMABLE_CHANGES = ("input", "name", "description", "output")

    def _scene_for_resume(self, scene):
        out = {k: v for k, v in scene.items() if k not in self.RESUMABLE_CHANGES}
        out["time"] = {k: v for k, v in scene["time"].items() if k != "t_end"}
        return json.loads(io._to_json(out))

    def save_checkpoint(self, path: Path, wall_time: float):
        """Atomic: a run killed while writing keeps the previous checkpoint intact."""
        with io.atomic_output(path) as tmp:
            with h5py.File(tmp, "w") as f:
                f.attrs["format"] = CHECKPOINT_FORMAT
                f.attrs["time"] = self.time
                f.attrs["step"] = self.step_count
                f.attrs["max_divergence"] = self.max_divergence
                io.write_provenance_attrs(f, io.provenance(self.scene, self.threads, wall_time))
                for n, (name, arr) in enumerate(self.state_dict().items()):
                    f.create_dataset(name, data=arr)
                    if n == 1:
                        _fault_injection("checkpoint", self.step_count)

    def load_checkpoint(self, path: Path) -> float:
        """Restore the state; returns the wall time spent before the checkpoint."""
        try:
            with h5py.File(path, "r") as f:
                if f.attrs.get("format") != CHECKPOINT_FORMAT:
                    raise CheckpointError(f"{path}: not a rollsphere checkpoint")
                saved = self._scene_for_resume(json.loads(f.attrs["scene"]))
                if saved != self._scene_for_resume(self.scene):
                    diff = sorted(k for k in saved if saved.get(k) != self._scene_for_resume(self.scene).get(k))
                    raise CheckpointError(f"{path}: made with a different scene (differs in: "
                                          f"{', '.join(diff)}; only time.t_end and output may change)")
                d = {}
                f.visititems(lambda name, obj: d.__setitem__(name, obj[...])
                             if isinstance(obj, h5py.Dataset) else None)
                self.load_state_dict(d)
                self.time = float(f.attrs["time"])
                self.step_count = int(f.attrs["step"])
                self.max_divergence = float(f.attrs["max_divergence"])
                self._snapshot_times = [t for t in self.scene["output"]["snapshots"] if t > self.time]
                return float(f.attrs["wall_time_s"])
        except (OSError, KeyError, ValueError) as exc:
            raise CheckpointError(f"{path}: cannot resume from it ({type(exc).__name__}: "
                                  f"{' '.join(str(exc).split())})") from None

    # ------------------------------------------------------------------ the loop
    def run(self, out_dir, resume: bool = False, progress: bool = True, argv=None) -> dict:
        from tqdm import tqdm

        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        ckpt = out_dir / "checkpoint.h5"
        every = self.scene["output"]["checkpoint_every"]
        wall_before = 0.0
        if resume and ckpt.exists():
            wall_before = self.load_checkpoint(ckpt)
        t_end = self.scene["time"]["t_end"]
        t0 = _time.perf_counter()
        if self.step_count == 0:
            self._snapshots_due()
        bar = tqdm(total=t_end, initial=self.time, unit="t", file=sys.stderr, delay=3.0,
                   disable=not progress, bar_format="{l_bar}{bar}| t={n:.4g}/{total:.4g} [{elapsed}<{remaining}]")
        try:
            while self.time < t_end * (1 - 1e-14):
                dt = self.next_dt()
                self.step(dt)
                self._snapshots_due()
                bar.update(self.time - bar.n)
                if every and self.step_count % every == 0:
                    self.save_checkpoint(ckpt, wall_before + _time.perf_counter() - t0)
                _fault_injection("step", self.step_count)
        finally:
            bar.close()
        if self.cg is not None and self.cg_iterations[3]:
            print(f"rollsphere: warning: the converged forcing stopped at ibm.cg_max_iterations = "
                  f"{self.cg[1]} in {self.cg_iterations[3]} of {self.cg_iterations[2]} sub-steps "
                  f"(raise it, or ibm.cg_tolerance)", file=sys.stderr)
        wall = wall_before + _time.perf_counter() - t0
        return self.write_outputs(out_dir, wall, argv)

    def _snapshots_due(self):
        while self._snapshot_times and self._snapshot_times[0] <= self.time * (1 + 1e-12) + 1e-300:
            self._snapshot_times.pop(0)
            if not any(abs(s["time"] - self.time) <= 1e-12 * max(1.0, self.time) for s in self.snapshots):
                self.take_snapshot()

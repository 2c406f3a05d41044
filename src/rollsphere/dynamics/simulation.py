"""The time loop: builds the solver from a resolved scene and advances it (docs/methods.md §3).

    sim = Simulation(scene, threads=1)
    sim.run(out_dir)          # run.h5, run.xmf, summary.json in out_dir

One step: choose dt (``timestep``), three RK3 sub-steps (fluid predictor, immersed-boundary
forcing, Helmholtz, projection, particle update), blow-up check (``health``), history, snapshot
and checkpoint (``io.checkpoint``); the outputs are written by ``io.outputs``. The forcing is
solved to convergence on u~ (``ibm.forcing: cg``) or done in loops of multi-direct forcing, on u~
or, with ``ibm.loop_stage: helmholtz``, the extra loops after the Helmholtz solve.

Why the extra loops act on u~ by default: with the whole forcing in the right-hand side of the
Crank-Nicolson solve, a steady state satisfies the discrete steady equations with the forcing of
all loops, and its slip at the markers is the residual of the last loop (which falls with the
loops). Forcing u* after the solve adds alpha dt nu L f' to the steady equations, so the forces
then depend on dt much more (measured in docs/ibm_time_accuracy.md).
"""
from __future__ import annotations

import sys
import time as _time
from pathlib import Path

import numpy as np

from ..analysis.exact import laminar_profile
from ..discrete.grid import Grid
from ..discrete.rk3 import C_START, span
from ..discrete.threads import set_threads
from ..io.atomic import OutputWriteError
from ..io.checkpoint import CheckpointError, fault_injection, load_checkpoint, save_checkpoint
from ..io.outputs import write_outputs
from ..scene.bed import bed_particles, bed_record
from .timing import PhaseClock
from .collisions import collision_model, integrate
from .collisions.params import COLLISION_PARTS, I_P, I_Q, I_SLIDE, I_TOUCH
from .fluid import FluidStepper
from .health import check_health, check_rigid_inertia
from .ibm import Forcing, ImmersedBoundary
from .ledger import MomentumLedger
from .particles import FORCE_NAMES, STATE_NAMES, Particles
from .rolling import UNKNOWN, particle_rolling_state, wall_contact_codes
from .timestep import BlowUpError, landing_dt, stable_dt

__all__ = ["Simulation", "BlowUpError", "CheckpointError", "build_grid"]


def build_grid(scene) -> Grid:
    d, g = scene["domain"], scene["grid"]
    return Grid(g["nx"], g["ny"], g["nz"], d["lx"], d["ly"], d["lz"])


def _short_list(a, n: int, most: int = 8) -> str:
    """A list of particle indices for a message: 'all' for all n of them, else the first few."""
    a = [int(i) for i in np.asarray(a).ravel()]
    if a == list(range(n)):
        return "all"
    return str(a) if len(a) <= most else f"[{', '.join(map(str, a[:most]))}, ... ({len(a)} particles)]"


class Simulation:
    def __init__(self, scene: dict, threads: int = 1):
        """``threads``: numba threads (process-wide: set here, with the kernel variant)."""
        self.clock = PhaseClock()  # wall time per phase and jit time (summary.json "timing")
        since = self.clock.mark()
        self.scene = scene
        self.threads = threads
        set_threads(threads)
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
        self._held_bulk = tuple(float(p.mean()) for p in self.laminar_profiles()) \
            if scene["driving"].get("hold_bulk_velocity") else None
        # the scene decides the work: no particle, no IBM, no particle update, no collisions
        self.particles = self.ibm = self.collisions = None
        specs = bed_particles(scene)  # the explicit particles, or a bed's settled grains
        self.bed_record = bed_record(scene)
        self.forcing = Forcing.from_scene(scene["ibm"], bool(specs))
        # most in a sub-step, total, sub-steps, sub-steps stopped at ibm.cg_max_iterations: a
        # diagnostic of this process (summary.json)
        self.cg_iterations = [0, 0, 0, 0]
        self.history: dict[str, list] = {}
        if specs:
            d = scene["domain"]
            self.particles = Particles(specs, fl["density"], scene["gravity"],
                                       d["lx"], d["lz"])
            self.ibm = ImmersedBoundary(self.grid, self.particles.radius, fl["density"],
                                        scene["ibm"]["marker_retraction"],
                                        scene["ibm"]["wall_clearance"])
            lin, ang = self.ibm.inner_integrals(self.fluid.state, self.particles.x)
            self.particles.inner_lin[...] = lin
            self.particles.inner_ang[...] = ang
            self.collisions = collision_model(scene, self.particles, self.grid.dx)
            # forces of the last step, averaged with the RK3 weights (history and summary)
            self.step_force_block = np.zeros_like(self.particles.force_block)
            self.step_forces = {name: self.step_force_block[i] for i, name in enumerate(FORCE_NAMES)}
            self.record_history()
        self.ledger = None
        if scene["budgets"]["enabled"]:
            self.attach_ledger(scene["budgets"]["window_steps"], scene["budgets"].get("average_from"))
        self.clock.add("setup", since)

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
            for part in COLLISION_PARTS:
                p.forces[f"force_collision_{part}"][...] = res[f"force_{part}"]
            return res["force"], res["torque"]

        return collide

    def attach_ledger(self, window: int = 1, average_from=None) -> MomentumLedger:
        """Start accumulating the applied x-momentum terms (budgets, momentum balance); from
        ``average_from`` on the steps are summed into one record."""
        self.ledger = MomentumLedger(self.fluid, self.particles, window, self.time, average_from)
        self.fluid.ledger = self.ledger
        if self.ibm is not None:
            self.ibm.ledger = self.ledger
            self.ledger.start_inner_rows(self.ibm, self.fluid.state, self.particles.x)
        return self.ledger

    def detach_ledger(self) -> MomentumLedger:
        ledger = self.ledger
        self.ledger = self.fluid.ledger = None
        if self.ibm is not None:
            self.ibm.ledger = None
        return ledger

    # ------------------------------------------------------------------ set-up
    def laminar_profiles(self):
        """The exact steady profiles u(y), w(y) of the driving and the walls at the cell centres."""
        g, sc = self.grid, self.scene
        mu, f = sc["fluid"]["viscosity"], sc["driving"]["body_force"]
        wb, wt = sc["walls"]["bottom_velocity"], sc["walls"]["top_velocity"]
        return (laminar_profile(g.y_centre, g.ly, mu, f[0], wb[0], wt[0]),
                laminar_profile(g.y_centre, g.ly, mu, f[2], wb[1], wt[1]))

    def set_initial_flow(self):
        s = self.fluid.state
        if self.scene["initial"]["flow"] == "laminar":
            pu, pw = self.laminar_profiles()
            s.u[...] = pu[None, :, None]
            s.w[...] = pw[None, :, None]

    def hold_bulk_velocity(self):
        """driving.hold_bulk_velocity: the domain means of u and w set back to those of the
        laminar profiles by a uniform shift (the impulse of a uniform pressure gradient; the
        divergence is unchanged)."""
        s = self.fluid.state
        for arr, bulk in zip((s.u, s.w), self._held_bulk):
            arr -= arr.mean() - bulk

    # ------------------------------------------------------------------ time step
    def stable_dt(self) -> float:
        return stable_dt(self)

    def next_dt(self) -> float:
        """The stable step, shortened to land on the next snapshot time or t_end."""
        targets = [ts for ts in self._snapshot_times if ts > self.time] + [self.scene["time"]["t_end"]]
        return landing_dt(self.time, self.stable_dt(), targets)

    def step(self, dt: float):
        parts = self.particles
        if parts is not None:
            self.step_force_block[...] = 0.0
        if self.ledger is not None:
            self.ledger.begin_step(self.time)
        for k in range(3):
            self.substep(k, dt)
        self.time += dt
        self.step_count += 1
        if self.collisions is not None:
            self.collisions.note_contacts(self.time)
        if self.ledger is not None:
            self.ledger.end_step(self.time)
        check_health(self, dt)
        if parts is not None and self.step_count % self.scene["output"]["history_every"] == 0:
            self.record_history()

    def substep(self, k: int, dt: float):
        """RK3 sub-step k (docs/methods.md §3): predictor, forcing on u~, Helmholtz, extra loops on
        u*, projection, particle update."""
        fluid, ibm, parts, plan = self.fluid, self.ibm, self.particles, self.forcing
        fluid.predictor(k, dt)
        if ibm is not None:
            it = ibm.force_predictor(plan, k, dt, fluid.star, parts.x, parts.u, parts.omega)
            if plan.converged:
                self.count_iterations(it)
        fluid.helmholtz(k, dt)
        if ibm is not None:
            ibm.force_helmholtz(plan, k, dt, fluid.star)
        fluid.project(k, dt)
        if self._held_bulk is not None:
            self.hold_bulk_velocity()
        if parts is not None:
            self.update_particles(k, dt)

    def count_iterations(self, it: int):
        """most in a sub-step, total, sub-steps, sub-steps stopped at ibm.cg_max_iterations"""
        c = self.cg_iterations
        c[0] = max(c[0], it)
        c[1] += it
        c[2] += 1
        c[3] += it >= self.forcing.max_iterations

    def update_particles(self, k, dt):
        parts, ibm = self.particles, self.ibm
        if self.forcing.inner_fluid == "rigid":
            check_rigid_inertia(self)
        sub = span(k, dt)
        rows = None if self.ledger is None else self.ledger.inner_rows
        if rows is not None:
            rows[...] = 0.0
        lin, ang = ibm.inner_integrals(self.fluid.state, parts.x, rows)
        collide = None
        if self.collisions is not None:
            parts.fluid_off[...] = self.collisions.fluid_forces_off(parts.x)
            collide = self.collide_function(k, dt)
        parts.update(sub, ibm.f_ibm_particle, ibm.t_ibm_particle, lin, ang,
                     self.forcing.inner_fluid, collide)
        self.step_force_block += (sub / dt) * parts.force_block
        if self.ledger is not None:
            self.ledger.particle_forces(parts, sub, self.forcing.inner_fluid)

    def record_history(self):
        """Particle state now and the forces averaged over the last step (RK3 weights)."""
        p = self.particles
        h = self.history
        h.setdefault("time", []).append(self.time)
        for name, arr in zip(STATE_NAMES, (p.x, p.u, p.omega)):
            h.setdefault(name, []).append(arr.copy())
        listed = self.history_particles()
        for name in FORCE_NAMES:
            h.setdefault(name, []).append(self.step_forces[name][listed])  # a copy
        h.setdefault("wall_contact", []).append(self.wall_contact())
        # the domain mean of u (the fluid inside the grains included): the flow rate of a bed
        h.setdefault("bulk_velocity", []).append(float(self.fluid.state.u.mean()))

    def history_particles(self) -> np.ndarray:
        """Indices of the particles whose forces and torques the history records
        (output.history_particles; all by default), worked out once."""
        if getattr(self, "_history_particles", None) is None:
            listed = self.scene["output"].get("history_particles", "all")
            self._history_particles = (np.arange(self.particles.n) if listed == "all"
                                       else np.asarray(listed, dtype=np.int64))
        return self._history_particles

    def _check_history_particles(self, saved):
        """The resumed history's force columns: the checkpoint's (a checkpoint without the list
        has every particle's), cut down to output.history_particles when that lists some of
        them; a particle the checkpoint did not keep cannot be added."""
        listed = self.history_particles()
        saved = np.arange(self.particles.n) if saved is None else np.asarray(saved, dtype=np.int64)
        cols = next((np.shape(self.history[k][0])[0] for k in FORCE_NAMES
                     if self.history.get(k)), len(saved))
        if cols != len(saved):
            raise ValueError(f"output.history_particles: the checkpoint's force history has {cols} "
                             f"particle columns, its list {len(saved)} (allowed: a checkpoint "
                             f"written by rollsphere)")
        if not np.isin(listed, saved).all():
            raise ValueError(f"output.history_particles: {_short_list(listed, self.particles.n)} "
                             f"is not in the checkpoint's {_short_list(saved, self.particles.n)} "
                             f"(allowed: the checkpoint's particles or some of them)")
        if not np.array_equal(saved, listed):
            keep = np.searchsorted(saved, listed)
            for k in FORCE_NAMES:
                if k in self.history:
                    self.history[k] = [a[keep] for a in self.history[k]]

    def wall_contact(self) -> np.ndarray:
        """(n,) wall-contact code of every particle now: 0 none, 1 sticking, 2 sliding
        (``dynamics.rolling``)."""
        rec = None if self.collisions is None else self.collisions.rec_i
        return wall_contact_codes(self.particles.n, rec, I_Q, I_P, I_TOUCH, I_SLIDE)

    def rolling_state(self) -> list:
        """Per particle, the ``rolling`` entry of summary.json (``dynamics.rolling``): slip of the
        contact point, rolling ratio, |F_c,t|/|F_c,n|, stick or slide now and over the history,
        and the time from which it rolls."""
        p, f, wl = self.particles, self.step_forces, self.scene["walls"]
        walls = {"bottom": tuple(wl["bottom_velocity"]), "top": tuple(wl["top_velocity"])}
        codes = self.wall_contact()
        hist = {k: np.asarray(v) for k, v in self.history.items()}
        column = {int(n): c for c, n in enumerate(self.history_particles())}
        out = []
        for n in range(p.n):
            h = {k: v[:, n] if v.ndim > 1 else v for k, v in hist.items() if k not in FORCE_NAMES}
            if n in column:
                h.update({k: hist[k][:, column[n]] for k in FORCE_NAMES if k in hist})
            out.append(particle_rolling_state(
                radius=float(p.radius[n]), ly=self.grid.ly, wall_velocities=walls, x=p.x[n],
                u=p.u[n], omega=p.omega[n], f_normal=f["force_collision_normal"][n],
                f_tangential=f["force_collision_tangential"][n], contact=codes[n], t_end=self.time,
                history=h))
        return out

    # ------------------------------------------------------------------ state
    def fields(self) -> dict:
        return {name: arr.copy() for name, arr in self.fluid.state.arrays().items()}

    def particle_positions(self):
        return None if self.particles is None else self.particles.x.copy()

    def take_snapshot(self):
        self.snapshots.append({"time": self.time, "fields": self.fields(),
                               "particle_position": self.particle_positions()})

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict:
        """Everything needed to continue the run bitwise: fluid fields (the RK3 history is empty
        at a step boundary, zeta_1 = 0), particles with their inner-fluid integrals, contact
        records, the budget ledger, particle histories and snapshots."""
        d = {f"fluid/{k}": v for k, v in self.fluid.state.arrays().items()}
        if self.particles is not None:
            d.update({f"particles/{k}": v for k, v in self.particles.state_dict().items()})
            d["particles/fluid_off"] = self.particles.fluid_off
            d.update({f"step_forces/{k}": v for k, v in self.step_forces.items()})
            d.update({f"history/{k}": np.array(v) for k, v in self.history.items()})
            d["history_force_particles"] = self.history_particles()
        if self.collisions is not None:
            d.update({f"collisions/{k}": v for k, v in self.collisions.state_dict().items()})
        if self.forcing.converged:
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
                self.step_forces[k][...] = v
            self.history = {k: list(v) for k, v in sub("history/").items()}
            self._check_history_particles(d.get("history_force_particles"))
            if "time" in self.history and "wall_contact" not in self.history:
                # a checkpoint written before the contact state was recorded: unknown there
                self.history["wall_contact"] = [np.full(self.particles.n, UNKNOWN, dtype=np.int64)
                                                for _ in self.history["time"]]
            if "time" in self.history and "bulk_velocity" not in self.history:
                self.history["bulk_velocity"] = [np.nan for _ in self.history["time"]]  # not recorded
        if self.collisions is not None:
            self.collisions.load_state_dict(sub("collisions/"))
        if self.forcing.converged:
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

    def restore_clock(self, time: float, step: int, max_divergence: float):
        """Time, step count and the divergence record of a checkpoint."""
        self.time, self.step_count, self.max_divergence = time, step, max_divergence
        self._snapshot_times = [t for t in self.scene["output"]["snapshots"] if t > self.time]

    # ------------------------------------------------------------------ the loop
    def run(self, out_dir, resume: bool = False, progress: bool = True, argv=None) -> dict:
        from tqdm import tqdm

        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        ckpt = out_dir / "checkpoint.h5"
        every = self.scene["output"]["checkpoint_every"]
        wall_before = 0.0
        clock = self.clock
        if resume and ckpt.exists():
            since = clock.mark()
            wall_before = load_checkpoint(self, ckpt)
            clock.add("setup", since)
        t_end = self.scene["time"]["t_end"]
        t0 = _time.perf_counter()
        since = clock.mark()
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
                    clock.add("stepping", since)
                    since = clock.mark()
                    save_checkpoint(self, ckpt, wall_before + _time.perf_counter() - t0)
                    clock.add("checkpoint", since)
                    since = clock.mark()
                fault_injection("step", self.step_count)
        except OutputWriteError as exc:
            raise OutputWriteError(f"{exc} at step {self.step_count}; {self._kept(ckpt)}") from None
        finally:
            bar.close()
        clock.add("stepping", since)
        if self.forcing.converged and self.cg_iterations[3]:
            print(f"rollsphere: warning: the converged forcing stopped at ibm.cg_max_iterations = "
                  f"{self.forcing.max_iterations} in {self.cg_iterations[3]} of {self.cg_iterations[2]} sub-steps "
                  f"(raise it, or ibm.cg_tolerance)", file=sys.stderr)
        wall = wall_before + _time.perf_counter() - t0
        try:
            return write_outputs(self, out_dir, wall, argv)
        except OutputWriteError as exc:
            raise OutputWriteError(f"{exc}; {self._kept(ckpt)}") from None

    @staticmethod
    def _kept(ckpt: Path) -> str:
        """What a failed write leaves (README "The command line", exit status 4)."""
        if ckpt.exists():
            return (f"{ckpt.name} and the earlier files in {ckpt.parent} are intact (free space, then "
                    f"--resume)")
        return f"the earlier files in {ckpt.parent} are intact (free space, then run again)"

    def _snapshots_due(self):
        while self._snapshot_times and self._snapshot_times[0] <= self.time * (1 + 1e-12) + 1e-300:
            self._snapshot_times.pop(0)
            if not any(abs(s["time"] - self.time) <= 1e-12 * max(1.0, self.time) for s in self.snapshots):
                self.take_snapshot()

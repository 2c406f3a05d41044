"""The ledger of the x-momentum terms that the time stepper applies, with their RK3 weights.

Per time step it accumulates, as x-z plane means (per unit plane area, rho included):

=============  ==========  ==================================================================
term           rows        what was applied
=============  ==========  ==================================================================
viscous        y-faces     mu <du/dy>: alpha_k dt at u^{k-1} and alpha_k dt at u*_H (CN)
convective     y-faces     -rho <u v>: gamma_k dt at u^{k-1} and zeta_k dt at u^{k-2}
viscous_phi    y-faces     the same weighted with phi at the x-y edges, with dv/dx added
convective_phi y-faces     (the particle-phase parts of Eq. 10: mu <phi (du/dy + dv/dx)>, ...)
ibm            u rows      rho <f_ibm,x>: 2 alpha_k dt, every forcing loop
body           scalar      f_b,x: 2 alpha_k dt
=============  ==========  ==================================================================

plus the plane-mean momentum rho <u> at the start and the end of the step and the impulses
(span-weighted forces) on every particle. Summed over the rows j >= J the terms are exactly
rho (<u>_end - <u>_start) dy summed over j >= J, because every other term of the discrete
x-momentum equation (pressure gradient, d(uu)/dx, d(uw)/dz, the x and z viscous fluxes and
<dv/dx>) telescopes to zero over a periodic x-z plane. That makes the step-integrated Eq. 10 and
Eq. 15 of the paper close to round-off (``budgets.py``).

For the particle-phase stress (the locally closed mixture balance, ``budgets.local_mixture``)
every particle's x and y impulses are also kept cell row by cell row (``ROW_TERMS``, (2, n_p, ny)): the
IBM force where the forcing applies it (the markers' kernel supports, ``ibm.plane_profile``) and
at the markers' surface patches (``ibm.marker_rows``), the inner-fluid term rho_f
d/dt of the row's part of the inner integral (or, with the rigid inner fluid, rho_f times the rigid
acceleration of the row's slice), the buoyant weight and the solid's momentum change rho_p times the
rigid acceleration, distributed over the slices of the sphere (``sphere_rows``); and the parts
of the collision force from the bottom and the top wall (``wall_bottom``, ``wall_top``).

The last ``window`` steps are kept (``records``); whole-run totals are kept in ``totals``.

For the balances at one time level (the instantaneous Eqs. 10 and 15 at the end of the run,
``budgets.py``) the ends of the last ``LEVELS`` steps are kept too, whatever the window
(``levels``, newest last): the time, the u field, the particle momenta m u_p, and the averages
over the step that ended there of rho <f_ibm,x> (u rows) and of the particle forces
(``PARTICLE_TERMS``), NaN for the start of the run. The analysis takes d/dt at the end from the
states and the forces at the end from the averages (each average is the value at its step's
midpoint to second order). The sub-step values themselves are RK stage values, not values at a
time level (the forces of the three sub-steps of a step differ by a few per cent on the paper
scene, in a pattern that repeats every step).
"""
from __future__ import annotations

from collections import deque

import numpy as np

from ..discrete import operators as op
from ..discrete.geometry import edge_box_size, edge_fractions
from ..discrete.operators import edge_fluxes_phi_all
from ..discrete.rk3 import ALPHA, GAMMA, ZETA
from .ibm import marker_rows, plane_profile

PROFILE_TERMS = ("viscous", "convective", "viscous_phi", "convective_phi")
PARTICLE_TERMS = ("ibm", "inner", "gravity", "collision")
ROW_TERMS = ("ibm", "ibm_surface", "inner", "gravity", "solid")
ROW_COMPONENTS = 2  # x and y (the wall-normal balance of the particles)
# the rows of each component: x by cell rows [j h, (j + 1) h) (the planes of Eq. 10, the y-faces),
# y by v cells [(j - 1/2) h, (j + 1/2) h) (the planes of the wall-normal balance, the cell centres
# where p lives; the v supports of face j and the v points of the inner integral fall in v cell j)
ROW_SHIFT = (0.0, 0.5)
WALL_TERMS = ("wall_bottom", "wall_top")
# step ends kept for the balances at one time level: three states give the second-order
# backward difference of d/dt, two step averages the second-order extrapolation of a force
LEVELS = 3


_END_KEYS = ("u_end", "momentum_end", "position_end", "time_end", "last_substep_ibm_y")


def _accumulate(into, rec, first):
    """Add step record ``rec`` to the sums ``into``: the start states from the first step, the
    end states from the last, every other term summed (whole-run totals, merged records)."""
    for k, v in rec.items():
        if k in ("u_start", "momentum_start", "time_start"):
            if first:
                into[k][...] = v
        elif k in _END_KEYS:
            into[k][...] = v
        else:
            into[k] += v


def _zero_record(ny, n_p):
    rec = {name: np.zeros(ny + 1) for name in PROFILE_TERMS}
    rec["merged_steps"] = np.ones(1)  # the steps in the record (budgets.average_from)
    rec["time_start"] = np.zeros(1)
    rec["ibm"] = np.zeros(ny)
    rec["body"] = np.zeros(1)
    rec["duration"] = np.zeros(1)
    rec["u_start"] = np.zeros(ny)
    rec["u_end"] = np.zeros(ny)
    rec["time_end"] = np.zeros(1)
    if n_p:
        for name in ("impulse_ibm", "impulse_inner", "impulse_gravity", "impulse_collision",
                     "momentum_start", "momentum_end", "position_end"):
            rec[name] = np.zeros((n_p, 3))
        for name in ROW_TERMS:
            rec[f"rows_{name}"] = np.zeros((ROW_COMPONENTS, n_p, ny))
        for name in WALL_TERMS:
            rec[name] = np.zeros((n_p, 3))
        # the y force of the forcing's supports in the step's last sub-step (a force, not an
        # impulse): what the pressure at the step's end balances (``mixture.wall_normal_mixture``)
        rec["last_substep_ibm_y"] = np.zeros((n_p, ny))
    return rec


def sphere_rows(y_p, radius, dy, ny, shift=0.0):
    """(V, M) of the slices of spheres at heights y_p (n,) with radii (n,) by the rows j
    ((j - shift) dy <= y < (j + 1 - shift) dy: the cell rows for shift 0, the v cells for 1/2):
    V[n, j] the volume, M[n, j] its first moment int (y - y_p) dV. The
    part of a sphere above s = y - y_p has volume pi (R^2 (R - s) - (R^3 - s^3) / 3) and moment
    pi (R^2 - s^2)^2 / 4 (s clipped to [-R, R]). The part of a sphere that overlaps a wall (a
    Hertzian contact) is counted in the wall's row, so that the rows hold the whole sphere."""
    y = (np.arange(ny + 1) - shift) * dy
    y[0], y[-1] = -np.inf, np.inf
    r = np.asarray(radius, dtype=float)[:, None]
    s = np.clip(y[None, :] - np.asarray(y_p, dtype=float)[:, None], -r, r)
    v_up = np.pi * (r * r * (r - s) - (r ** 3 - s ** 3) / 3.0)
    m_up = np.pi * (r * r - s * s) ** 2 / 4.0
    return v_up[:, :-1] - v_up[:, 1:], m_up[:, :-1] - m_up[:, 1:]


class MomentumLedger:
    def __init__(self, fluid, particles=None, window: int = 1, time: float = 0.0,
                 average_from=None):
        self.fluid = fluid
        # budgets.average_from: the steps that start at or after it are summed into one record
        self.average_from = None if average_from is None else float(average_from)
        self.grid = fluid.grid
        self.particles = particles
        self.n_p = 0 if particles is None else particles.n
        self.window = int(window)
        self.records: deque = deque(maxlen=self.window)
        self.totals = _zero_record(self.grid.ny, self.n_p)
        self.totals["merged_steps"][0] = 0.0  # the run's steps
        self.steps = 0
        self._uv_old = np.zeros(self.grid.ny + 1)
        self._uv_phi_old = np.zeros(self.grid.ny + 1)
        # the particles' phi at the x-y edges, one zero-padded box each (geometry.edge_fractions)
        size = 0 if particles is None else edge_box_size(particles.radius, self.grid.dx)
        self._phi_lo = np.zeros((self.n_p, 3), dtype=np.int64)
        self._phi = np.zeros((self.n_p, size, size, size))
        self.current = None
        self.levels: deque = deque(maxlen=LEVELS)
        # the inner integral by rows at the last sub-step (integrated inner fluid) and the
        # particle velocities before the next update (the solid's momentum change)
        self.inner_rows = np.zeros((self.n_p, ROW_COMPONENTS, self.grid.ny))
        self._inner_rows_old = np.zeros((self.n_p, ROW_COMPONENTS, self.grid.ny))
        self._u_old = np.zeros((self.n_p, 3))
        self._omega_old = np.zeros((self.n_p, 3))
        self._push_level(time, None)

    def _push_level(self, time, rec):
        """The state at a step end and the averages over the step that ended there (``rec``;
        None at the start of a run: NaN)."""
        p, ny, n_p = self.particles, self.grid.ny, self.n_p
        lev = {"time": np.array([float(time)]), "u": self.fluid.state.u.copy(),
               "ibm": np.full(ny, np.nan), "momentum": np.zeros((n_p, 3))}
        lev.update({f"force_{name}": np.full((n_p, 3), np.nan) for name in PARTICLE_TERMS})
        if n_p:
            lev["momentum"][...] = p.mass[:, None] * p.u
        if n_p:
            lev.update({f"rows_{name}": np.full((ROW_COMPONENTS, n_p, ny), np.nan)
                        for name in ROW_TERMS})
            lev.update({name: np.full((n_p, 3), np.nan) for name in WALL_TERMS})
            lev["last_substep_ibm_y"] = np.full((n_p, ny), np.nan)
        if rec is not None:
            duration = rec["duration"][0]
            lev["ibm"][...] = rec["ibm"] / duration
            for name in PARTICLE_TERMS if n_p else ():
                lev[f"force_{name}"][...] = rec[f"impulse_{name}"] / duration
            for name in (tuple(f"rows_{n}" for n in ROW_TERMS) + WALL_TERMS) if n_p else ():
                lev[name][...] = rec[name] / duration
            if n_p:
                lev["last_substep_ibm_y"][...] = rec["last_substep_ibm_y"]
        self.levels.append(lev)

    def start_inner_rows(self, ibm, fluid_state, x):
        """The inner integral by rows at the start (and after a restart the ledger keeps it)."""
        if self.n_p:
            ibm.inner_integrals(fluid_state, x, rows=self._inner_rows_old)

    # ------------------------------------------------------------------ state (checkpoints)
    def state_dict(self) -> dict:
        d = {"uv_old": self._uv_old, "uv_phi_old": self._uv_phi_old,
             "steps": np.array([self.steps]), "inner_rows_old": self._inner_rows_old}
        d.update({f"totals/{k}": v for k, v in self.totals.items()})
        for n, rec in enumerate(self.records):
            d.update({f"records/{n:06d}/{k}": v for k, v in rec.items()})
        for n, lev in enumerate(self.levels):
            d.update({f"levels/{n:02d}/{k}": v for k, v in lev.items()})
        return {k: np.array(v) for k, v in d.items()}

    def load_state_dict(self, d: dict):
        self._uv_old[...] = d["uv_old"]
        self._uv_phi_old[...] = d["uv_phi_old"]
        self.steps = int(d["steps"][0])
        self._inner_rows_old[...] = d["inner_rows_old"]
        for k in self.totals:
            if k in ("merged_steps", "time_start") and f"totals/{k}" not in d:  # an older checkpoint
                self.totals[k][...] = self.steps if k == "merged_steps" else 0.0
                continue
            self.totals[k][...] = d[f"totals/{k}"]
        names = sorted({key.split("/")[1] for key in d if key.startswith("records/")})
        self.records.clear()
        for n in names:
            rec = {k.split("/")[2]: np.array(v) for k, v in d.items()
                   if k.startswith(f"records/{n}/")}
            rec.setdefault("merged_steps", np.ones(1))  # a checkpoint from before the window
            rec.setdefault("time_start", rec["time_end"] - rec["duration"])
            self.records.append(rec)
        levels = sorted({key.split("/")[1] for key in d if key.startswith("levels/")})
        if levels:  # (a checkpoint written before the levels were kept has none)
            self.levels.clear()
            for n in levels:
                self.levels.append({k.split("/")[2]: np.array(v) for k, v in d.items()
                                    if k.startswith(f"levels/{n}/")})

    # ------------------------------------------------------------------ step bracket
    def begin_step(self, time):
        fl = self.fluid
        rec = _zero_record(self.grid.ny, self.n_p)
        rec["time_start"][0] = time
        rec["u_start"][...] = fl.rho * op.plane_mean_u(fl.state.u)
        if self.n_p:
            p = self.particles
            rec["momentum_start"][...] = p.mass[:, None] * p.u
            self._u_old[...] = p.u
            self._omega_old[...] = p.omega
        self.current = rec

    def end_step(self, time):
        fl, rec = self.fluid, self.current
        rec["u_end"][...] = fl.rho * op.plane_mean_u(fl.state.u)
        rec["time_end"][0] = time
        if self.n_p:
            p = self.particles
            rec["momentum_end"][...] = p.mass[:, None] * p.u
            rec["position_end"][...] = p.x
        _accumulate(self.totals, rec, first=self.steps == 0)
        last = self.records[-1] if self.records else None
        if last is not None and self._averaging(last) and self._averaging(rec):
            _accumulate(last, rec, first=False)  # budgets.average_from: one record of the window
        else:
            self.records.append(rec)
        self.steps += 1
        self.current = None
        self._push_level(time, rec)

    def _averaging(self, rec) -> bool:
        """Whether record ``rec`` started inside the averaging window (budgets.average_from)."""
        return self.average_from is not None and rec["time_start"][0] >= self.average_from

    # ------------------------------------------------------------------ hooks of the stepper
    def _edge_phi_profiles(self, u, v):
        """(<phi (du/dy + dv/dx)>, <phi v u>) at the y-faces for the particles' current positions."""
        g, fl = self.grid, self.fluid
        visc = np.zeros(g.ny + 1)
        conv = np.zeros(g.ny + 1)
        if self.n_p:
            edge_fluxes_phi_all(u, v, fl.wall_bottom[0], fl.wall_top[0], g.dx, g.dy, self._phi,
                                self._phi_lo, visc, conv)
        scale = 1.0 / (g.nx * g.nz)
        return visc * scale, conv * scale

    def fluid_explicit(self, fluid, k, dt):
        s, rec, g = fluid.state, self.current, self.grid
        if self.n_p:
            p = self.particles
            edge_fractions(p.x, p.radius, g.dx, g.ny, self._phi_lo, self._phi)
        uv = op.plane_mean_uv(s.u, s.v)
        visc_phi, uv_phi = self._edge_phi_profiles(s.u, s.v)
        rec["convective"] -= fluid.rho * (GAMMA[k] * dt * uv + ZETA[k] * dt * self._uv_old)
        rec["convective_phi"] -= fluid.rho * (GAMMA[k] * dt * uv_phi + ZETA[k] * dt * self._uv_phi_old)
        self._uv_old, self._uv_phi_old = uv, uv_phi
        rec["viscous"] += fluid.mu * ALPHA[k] * dt * op.plane_mean_dudy(
            s.u, fluid.wall_bottom[0], fluid.wall_top[0], g.dy)
        rec["viscous_phi"] += fluid.mu * ALPHA[k] * dt * visc_phi
        rec["body"] += 2.0 * ALPHA[k] * dt * fluid.body_force[0]
        rec["duration"] += 2.0 * ALPHA[k] * dt

    def fluid_viscous(self, fluid, k, dt):
        t, rec, g = fluid.star, self.current, self.grid
        rec["viscous"] += fluid.mu * ALPHA[k] * dt * op.plane_mean_dudy(
            t.u, fluid.wall_bottom[0], fluid.wall_top[0], g.dy)
        rec["viscous_phi"] += fluid.mu * ALPHA[k] * dt * self._edge_phi_profiles(t.u, t.v)[0]

    def ibm_force(self, ibm, k, dt, c):
        g = self.grid
        rec = self.current
        for comp in range(ROW_COMPONENTS):
            # the v lattice has ny + 1 rows of supports (faces); the top wall face goes to row ny - 1
            prof = np.zeros((len(ibm.radius), g.ny + comp))
            plane_profile(comp, ibm.index, ibm.weights,
                          np.ascontiguousarray(ibm.fm[:, comp]) * ibm.dv, ibm.active, ibm.owner, prof)
            if comp:
                prof[:, -2] += prof[:, -1]
                prof = prof[:, :-1]
            else:
                rec["ibm"] += ibm.rho_f * c * prof.sum(axis=0) / (g.cell_volume * g.nx * g.nz)
            # the force on the particles, -rho_f F_l dV_l, by rows: where the forcing applies it
            # (the kernel supports) and at the markers' surface patches
            rec["rows_ibm"][comp] -= ibm.rho_f * c * prof
            if comp == 1 and k == 2:
                rec["last_substep_ibm_y"] -= ibm.rho_f * prof
            marker_rows(comp, ibm.owner, ibm.xm, ibm.unit, ibm.fm, ibm.dv, ibm.active,
                        -ibm.rho_f * c, g.dy, ROW_SHIFT[comp], rec["rows_ibm_surface"][comp])

    def particle_forces(self, particles, span, inner_fluid="integrated"):
        """After the particle update of a sub-step of length ``span``: the impulses, and by rows
        the inner-fluid term, the buoyant weight and the solid's momentum change (x and y)."""
        rec, p, g = self.current, particles, self.grid
        for name in PARTICLE_TERMS:
            rec[f"impulse_{name}"] += span * particles.forces[f"force_{name}"]
        for name in WALL_TERMS:
            rec[name] += span * particles.forces[f"force_collision_{name}"]
        (vol, mom), (vol_y, mom_y) = (sphere_rows(p.x[:, 1], p.radius, g.dy, g.ny, shift)
                                      for shift in ROW_SHIFT)
        du, dw, w = p.u - self._u_old, p.omega - self._omega_old, p.omega
        # the momentum change of a rigid slice: V du + dw x m with m = (0, M, 0), plus the
        # centripetal w x (w x m) over the span (Eqs. 2-3 on the slice): x: V du_x - dw_z M +
        # w_x w_y M; y (v cells): V du_y - (w_x^2 + w_z^2) M
        rigid = np.stack([vol * du[:, :1] - mom * dw[:, 2:] + span * mom * (w[:, :1] * w[:, 1:2]),
                          vol_y * du[:, 1:2] - span * mom_y * (w[:, :1] ** 2 + w[:, 2:] ** 2)])
        rec["rows_solid"] += p.density[None, :, None] * rigid
        if inner_fluid == "integrated":
            change = self.inner_rows - self._inner_rows_old
            rec["rows_inner"] += self.fluid.rho * np.moveaxis(change, 1, 0)
            self._inner_rows_old[...] = self.inner_rows
        else:
            rec["rows_inner"] += self.fluid.rho * rigid
        weight = p.forces["force_gravity"][:, :ROW_COMPONENTS] / p.volume[:, None]
        rec["rows_gravity"] += span * weight.T[:, :, None] * np.stack([vol, vol_y])
        self._u_old[...] = p.u
        self._omega_old[...] = p.omega

    # ------------------------------------------------------------------ closure
    def global_balance(self, rec=None) -> dict:
        """The x-momentum balance of the whole channel (per unit plane area) over the run (default)
        or one record: fluid momentum change against driving, wall shear and the IBM force; the
        particles' momentum change against their impulses."""
        rec = self.totals if rec is None else rec
        g = self.grid
        dy, area = g.dy, g.lx * g.lz
        out = {
            "duration": float(rec["duration"][0]),
            "driving": float(rec["body"][0]) * g.ly,
            "wall_bottom": -float(rec["viscous"][0]),
            "wall_top": float(rec["viscous"][-1]),
            "ibm_on_fluid": float(np.sum(rec["ibm"]) * dy),
            "fluid_momentum_change": float(np.sum(rec["u_end"] - rec["u_start"]) * dy),
        }
        out["fluid_residual"] = (out["driving"] + out["wall_top"] + out["wall_bottom"]
                                 + out["ibm_on_fluid"] - out["fluid_momentum_change"])
        if self.n_p:
            free = self.particles.free
            imp = {k[8:]: float(rec[k][free, 0].sum()) / area for k in rec if k.startswith("impulse_")}
            out["particle_impulse"] = imp
            out["ibm_on_particles"] = float(rec["impulse_ibm"][:, 0].sum()) / area
            out["ibm_reaction_residual"] = out["ibm_on_fluid"] + out["ibm_on_particles"]
            d_p = float((rec["momentum_end"] - rec["momentum_start"])[free, 0].sum()) / area
            out["particle_momentum_change"] = d_p
            out["particle_residual"] = sum(imp.values()) - d_p
            # the mixture: driving = walls + collisions + d/dt (fluid outside the particles + particles)
            # (the fluid inside a free particle changes by the impulse of F_r, exactly)
            fixed_ibm = out["ibm_on_particles"] - imp["ibm"]
            out["total_residual"] = (out["driving"] + out["wall_top"] + out["wall_bottom"]
                                     + imp["collision"] + imp["gravity"] - fixed_ibm
                                     - (out["fluid_momentum_change"] - imp["inner"]) - d_p)
        return out

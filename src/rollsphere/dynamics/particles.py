"""Particle state and the Newton-Euler update (paper Eqs. 2-3, docs/methods.md §5).

Per RK3 sub-step k (span 2 alpha_k dt) the hydrodynamic force is

    F_h = F_IBM + F_r,   F_IBM = -rho_f sum_l F_l dV_l (all forcing loops),
                         F_r   = rho_f (I_u^k - I_u^{k-1}) / (2 alpha_k dt)          (Eq. 2)

and likewise the torques (Eq. 3), with I_u = sum alpha u h^3 the fluid momentum inside the particle
(``inner_fluid: integrated``, [KF12]); ``rigid`` uses Uhlmann's I_u = V_p u_p instead, which moves
rho_f V_p to the left-hand side (reduced mass m_p - rho_f V_p). The buoyant weight is
F_g = (rho_p - rho_f) V_p g. F_h + F_g are frozen over the sub-step; the collision force is
re-evaluated in the particle sub-steps of ``collisions.integrate``.

I_u^k is evaluated from u^k at the particle position of the start of the sub-step and kept for the
next sub-step, so that the sum of F_r over a run telescopes exactly (the budgets rely on it).
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..discrete.grid import wrap

FREE, FIXED, PRESCRIBED = 0, 1, 2
MOTION_CODES = {"free": FREE, "fixed": FIXED, "prescribed": PRESCRIBED}

FORCE_NAMES = ("force_ibm", "torque_ibm", "force_inner", "torque_inner", "force_hydro",
               "torque_hydro", "force_gravity", "force_collision", "torque_collision",
               "force_collision_normal", "force_collision_tangential", "force_collision_lubrication",
               "force_collision_wall_bottom", "force_collision_wall_top")
STATE_NAMES = ("position", "velocity", "angular_velocity")


class Particles:
    def __init__(self, specs, rho_f, gravity, lx, lz):
        n = len(specs)
        self.n = n
        self.rho_f = float(rho_f)
        self.lx, self.lz = lx, lz
        self.diameter = np.array([p["diameter"] for p in specs], dtype=float)
        self.radius = self.diameter / 2
        self.density = np.array([p["density"] for p in specs], dtype=float)
        self.volume = math.pi / 6 * self.diameter ** 3
        self.mass = self.density * self.volume
        self.inertia = 0.4 * self.mass * self.radius ** 2  # 8 pi rho_p R^5 / 15
        # rigid inner fluid [U05]: rho_f V_p du_p/dt moves to the left-hand side
        self.mass_rigid = self.mass - self.rho_f * self.volume
        self.inertia_rigid = self.inertia * (1.0 - self.rho_f / self.density)
        self.inertia_inner = self.rho_f / self.density * self.inertia  # rho_f I_p / rho_p
        self.motion = np.array([MOTION_CODES[p["motion"]] for p in specs], dtype=np.int64)
        self.free = self.motion == FREE
        self.prescribed = self.motion == PRESCRIBED
        self.x = np.array([p["position"] for p in specs], dtype=float).reshape(n, 3)
        self.u = np.array([p["velocity"] for p in specs], dtype=float).reshape(n, 3)
        self.omega = np.array([p["angular_velocity"] for p in specs], dtype=float).reshape(n, 3)
        self.gravity = np.asarray(gravity, dtype=float)
        # forces of the last sub-step (what the update used) and the inner-fluid integrals
        # one block, so that a caller can accumulate them all in one operation; the dict holds views
        self.force_block = np.zeros((len(FORCE_NAMES), n, 3))
        self.forces = {name: self.force_block[i] for i, name in enumerate(FORCE_NAMES)}
        self.forces["force_gravity"][...] = ((self.density - self.rho_f) * self.volume)[:, None] \
            * self.gravity[None, :]
        self.inner_lin = np.zeros((n, 3))
        self.inner_ang = np.zeros((n, 3))
        self.fluid_off = np.zeros(n, dtype=np.bool_)

    # ------------------------------------------------------------------ state for checkpoints
    def state_dict(self) -> dict:
        d = {"x": self.x, "u": self.u, "omega": self.omega, "inner_lin": self.inner_lin,
             "inner_ang": self.inner_ang}
        d.update({f"forces/{k}": v for k, v in self.forces.items()})
        return {k: np.array(v) for k, v in d.items()}

    def load_state_dict(self, d: dict):
        for key in ("x", "u", "omega", "inner_lin", "inner_ang"):
            getattr(self, key)[...] = d[key]
        for k in self.forces:
            self.forces[k][...] = d[f"forces/{k}"]

    # ------------------------------------------------------------------ the update
    def update(self, span, f_ibm, t_ibm, inner_lin, inner_ang, inner_fluid, collide=None):
        """Advance over one RK3 sub-step of length ``span`` = 2 alpha_k dt.

        ``collide(span, F_ext, T_ext, mass, inertia)`` integrates the free particles with the collision
        model and returns the time-averaged collision force and torque; without it the update is the
        exact one for constant forces.
        """
        fz = self.forces
        integrated = inner_fluid == "integrated"
        f_ext = np.empty((self.n, 3))
        t_ext = np.empty((self.n, 3))
        _hydro_forces(span, self.rho_f, f_ibm, t_ibm, inner_lin, inner_ang, self.inner_lin,
                      self.inner_ang, integrated, self.fluid_off, fz["force_gravity"],
                      fz["force_ibm"], fz["torque_ibm"], fz["force_inner"], fz["torque_inner"],
                      f_ext, t_ext)
        mass, inertia = (self.mass, self.inertia) if integrated else (self.mass_rigid,
                                                                      self.inertia_rigid)
        u0, om0 = self.u.copy(), self.omega.copy()
        if collide is not None:
            f_c, t_c = collide(span, f_ext, t_ext, mass, inertia)
        else:
            f_c = np.zeros_like(f_ext)
            t_c = np.zeros_like(t_ext)
            free = self.free
            du = span * f_ext / mass[:, None]
            self.u[free] += du[free]
            self.omega[free] += (span * t_ext / inertia[:, None])[free]
            self.x[free] += 0.5 * span * (u0[free] + self.u[free])
        _finish_update(span, self.rho_f, integrated, self.prescribed, self.fluid_off,
                       self.volume, self.inertia_inner, self.x, self.u,
                       self.omega, u0, om0, f_c, t_c, self.lx, self.lz, fz["force_collision"],
                       fz["torque_collision"], fz["force_ibm"], fz["torque_ibm"],
                       fz["force_inner"], fz["torque_inner"], fz["force_hydro"],
                       fz["torque_hydro"])


@nb.njit(cache=True)
def _hydro_forces(span, rho, f_ibm, t_ibm, inner_lin, inner_ang, prev_lin, prev_ang, integrated,
                  fluid_off, f_grav, out_f_ibm, out_t_ibm, f_inner, t_inner, f_ext, t_ext):
    """F_IBM, and with the integrated inner fluid F_r = rho_f (I_u^k - I_u^{k-1}) / span (Eq. 2,
    torques Eq. 3), into the force records; the integrals kept for the next sub-step; the external
    force F_h + F_g and torque T_h of the update (F_h, T_h = 0 while the fluid forces are off)."""
    for p in range(f_ibm.shape[0]):
        on = not fluid_off[p]
        for d in range(3):
            out_f_ibm[p, d] = f_ibm[p, d]
            out_t_ibm[p, d] = t_ibm[p, d]
            fh, th = f_ibm[p, d], t_ibm[p, d]
            if integrated:
                f_inner[p, d] = rho * (inner_lin[p, d] - prev_lin[p, d]) / span
                t_inner[p, d] = rho * (inner_ang[p, d] - prev_ang[p, d]) / span
                fh += f_inner[p, d]
                th += t_inner[p, d]
            prev_lin[p, d] = inner_lin[p, d]
            prev_ang[p, d] = inner_ang[p, d]
            f_ext[p, d] = (fh if on else 0.0) + f_grav[p, d]
            t_ext[p, d] = th if on else 0.0


@nb.njit(cache=True)
def _finish_update(span, rho, integrated, prescribed, fluid_off, volume, inner_inertia, x, u,
                   omega, u0, om0, f_c, t_c, lx, lz, f_coll, t_coll, f_ibm, t_ibm, f_inner, t_inner,
                   f_hydro, t_hydro):
    """After the particle step: prescribed particles move with their velocity, x and z wrap; the
    collision force records; with the rigid inner fluid F_r = rho_f V_p du_p/dt and the torque
    inner_inertia domega_p/dt (inner_inertia = rho_f I_p/rho_p) from the step; F_h = F_IBM + F_r
    (0 while the fluid forces are off)."""
    for p in range(x.shape[0]):
        on = not fluid_off[p]
        for d in range(3):
            if prescribed[p]:
                x[p, d] += span * u[p, d]
            f_coll[p, d] = f_c[p, d]
            t_coll[p, d] = t_c[p, d]
            if not integrated:
                f_inner[p, d] = rho * volume[p] * (u[p, d] - u0[p, d]) / span
                t_inner[p, d] = inner_inertia[p] * (omega[p, d] - om0[p, d]) / span
            f_hydro[p, d] = f_ibm[p, d] + f_inner[p, d] if on else 0.0
            t_hydro[p, d] = t_ibm[p, d] + t_inner[p, d] if on else 0.0
        x[p, 0] = wrap(x[p, 0], lx)
        x[p, 2] = wrap(x[p, 2], lz)

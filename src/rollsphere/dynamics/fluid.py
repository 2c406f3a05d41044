"""One low-storage RK3 / Crank-Nicolson sub-step of the fractional-step method (docs/methods.md §3).

The sub-step is split into the stages that the immersed boundary and the particles slot between:

    predictor(k, dt)       u~ = u + dt [2 a nu L u - 2 a G p - g N(u) - z N(u_old) + 2 a f_b]
    (immersed boundary)    u~ += 2 a dt f_ibm, then the extra loops u~ += 2 a dt f_ibm'
                           (ibm.py, writes into ``star``; ibm.loop_stage = predictor)
    helmholtz(k, dt)       (1 - a dt nu L) u* = u~ - a dt nu L u      (for u* - u, exact solve)
    (extra forcing loops)  u* += 2 a dt f_ibm'                 (only with ibm.loop_stage = helmholtz)
    project(k, dt)         L phi = div u* / (2 a dt); u = u* - 2 a dt G phi; p += phi

with (g, z, a) = (gamma_k, zeta_k, alpha_k). Every term applied is reported, with its weight, to an
optional ledger (``ledger.py``) so that the stress budgets can be closed exactly.
"""
from __future__ import annotations

import numpy as np

from ..discrete import operators as op
from ..discrete.poisson import ChannelSolvers
from ..discrete.rk3 import ALPHA, GAMMA, ZETA


class FluidState:
    """Everything the fluid needs to continue a run: velocity, pressure and the convective term of
    the previous sub-step (zero at a step boundary, where zeta_1 = 0 drops it)."""

    NAMES = ("u", "v", "w", "p")

    def __init__(self, grid):
        self.u = grid.zeros()
        self.v = grid.zeros_v()
        self.w = grid.zeros()
        self.p = grid.zeros()

    def arrays(self) -> dict:
        return {name: getattr(self, name) for name in self.NAMES}


class FluidStepper:
    """Integrates the incompressible Navier-Stokes equations in a plane channel.

    Parameters are in consistent units: ``rho`` density, ``mu`` dynamic viscosity, ``body_force``
    (f_x, f_y, f_z) force per unit volume, ``wall_bottom``/``wall_top`` the (u, w) wall velocities.
    """

    def __init__(self, grid, rho, mu, body_force=(0.0, 0.0, 0.0), wall_bottom=(0.0, 0.0),
                 wall_top=(0.0, 0.0), threads=1, fft_backend="auto"):
        self.grid = grid
        self.rho = float(rho)
        self.mu = float(mu)
        self.nu = self.mu / self.rho
        self.body_force = tuple(float(f) for f in body_force)
        self.wall_bottom = tuple(float(a) for a in wall_bottom)
        self.wall_top = tuple(float(a) for a in wall_top)
        self.state = FluidState(grid)
        self.star = FluidState(grid)  # u~ then u*; its p holds phi
        # FFTW (or scipy.fft) with the same thread count as the numba kernels; its pool and
        # numba's OpenMP threads share the cores because OpenMP waits passively
        # (discrete/threads.py): 1.8 times faster on two threads at 48^3, against 1.6 with the
        # FFTs on one thread (docs/performance.md)
        self.solvers = ChannelSolvers(grid, threads, fft_backend)
        self._n_new = [grid.zeros(), grid.zeros_v(), grid.zeros()]
        self._n_old = [grid.zeros(), grid.zeros_v(), grid.zeros()]
        self.ledger = None

    # ------------------------------------------------------------------ stages
    def predictor(self, k: int, dt: float):
        g = self.grid
        s, t = self.state, self.star
        a2 = 2.0 * ALPHA[k] * dt
        n_new, n_old = self._n_new, self._n_old
        if k == 0:
            for arr in n_old:
                arr[...] = 0.0
        op.convection(s.u, s.v, s.w, g.dx, g.dy, g.dz, *n_new)
        cv, cp, cn, co = a2 * self.nu, a2 / self.rho, GAMMA[k] * dt, ZETA[k] * dt
        fb = self.body_force
        op.predictor_uw(s.u, s.p, n_new[0], n_old[0], self.wall_bottom[0], self.wall_top[0], 0,
                        g.dx, g.dy, g.dz, cv, cp, cn, co, a2 * fb[0] / self.rho, t.u)
        op.predictor_v(s.v, s.p, n_new[1], n_old[1], g.dx, g.dy, g.dz, cv, cp, cn, co,
                       a2 * fb[1] / self.rho, t.v)
        op.predictor_uw(s.w, s.p, n_new[2], n_old[2], self.wall_bottom[1], self.wall_top[1], 2,
                        g.dx, g.dy, g.dz, cv, cp, cn, co, a2 * fb[2] / self.rho, t.w)
        if self.ledger is not None:
            self.ledger.fluid_explicit(self, k, dt)
        # N(u^{k-1}) becomes N(u^{k-2}) of the next sub-step
        self._n_new, self._n_old = n_old, n_new

    def helmholtz(self, k: int, dt: float):
        """Crank-Nicolson viscous solve for the increment over the sub-step (docs/methods.md §3):
        (1 - c L0) (u* - u) = u~ - u, i.e. (1 - c L) u* = u~ - c L u, with L0 the Laplacian of
        homogeneous walls (u~ and u carry the same wall velocity). No Laplacian is evaluated:
        two array passes and one solve per component."""
        sol = self.solvers
        s, t = self.state, self.star
        c = ALPHA[k] * dt * self.nu
        for a_star, a_old, tr in ((t.u, s.u, sol.tc), (t.w, s.w, sol.tc), (t.v, s.v, sol.tv)):
            np.subtract(a_star, a_old, out=tr.real)
            sol.helmholtz(tr, c)
            np.add(a_old, tr.real, out=a_star)
        if self.ledger is not None:
            self.ledger.fluid_viscous(self, k, dt)

    def project(self, k: int, dt: float):
        """Pressure projection; the new velocity and pressure go into ``state``."""
        g, sol = self.grid, self.solvers
        s, t = self.state, self.star
        c = 2.0 * ALPHA[k] * dt
        op.divergence_p(t.u, t.v, t.w, g.dx, g.dy, g.dz, self.rho / c, sol.tc.real)
        sol.poisson()
        phi = sol.tc.real
        # u^k = u* - c/rho G phi, p^k = p^{k-1} + phi
        s.u[...] = t.u
        s.v[...] = t.v
        s.w[...] = t.w
        op.project(s.u, s.v, s.w, s.p, phi, g.dx, g.dy, g.dz, c / self.rho)

    def substep(self, k: int, dt: float):
        """A sub-step without immersed boundary."""
        self.predictor(k, dt)
        self.helmholtz(k, dt)
        self.project(k, dt)

    def step(self, dt: float):
        for k in range(3):
            self.substep(k, dt)

    # ------------------------------------------------------------------ diagnostics
    def statistics(self):
        g, s = self.grid, self.state
        return op.flow_statistics(s.u, s.v, s.w, g.dx, g.dy, g.dz)

    def wall_shear_stress(self) -> tuple[float, float]:
        """Plane-averaged mu du/dy (x component) at the bottom and the top wall."""
        g, s = self.grid, self.state
        dudy = op.plane_mean_dudy(s.u, self.wall_bottom[0], self.wall_top[0], g.dy)
        return self.mu * dudy[0], self.mu * dudy[-1]

    def bulk_velocity(self) -> float:
        return float(np.mean(self.state.u))

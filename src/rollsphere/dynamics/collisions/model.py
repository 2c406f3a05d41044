"""The collision model of a scene (docs/methods.md §5-6): per-particle constants, the contact
records and their checkpoint state; ``collision_model``, which builds it only for scenes with
free particles and collisions enabled; ``integrate`` and ``dry_step``, the particle motion over
a span with the model (the sub-step kernels are in ``integrator``)."""
from __future__ import annotations

import math

import numpy as np

from .contact import _fluid_off, _start_contact, tangential_lubrication
from ...discrete.rk3 import SPANS as RK3_SPANS
from .integrator import _forces, _integrate
from .params import (COLLISION_PARTS, F_DN, F_DT, F_KN, F_KT, F_STP, F_STQ, F_UIN, FLOAT_COLUMNS,
                     I_P, I_Q, I_TOUCH, INT_COLUMNS, N_F, N_I, WALL_BOTTOM, WALL_TOP, CollisionParams)
from .search import _pair_candidates


def _params(scene: dict, h: float) -> CollisionParams:
    c, fl = scene["collisions"], scene["fluid"]
    return CollisionParams(
        mu_f=fl["viscosity"], rho_f=fl["density"], h=h,
        gravity=float(np.linalg.norm(scene["gravity"])), e_dry=c["e_dry"],
        poisson_ratio=c["poisson_ratio"], mu_s=c["mu_s"], mu_k=c["mu_k"],
        zeta_min=c["zeta_min"], lubrication_range=c["lubrication_range"],
        tangential_range=c["tangential_range"], contact_steps=c["contact_steps"], st_crit=c["st_crit"], substeps=tuple(c["substeps"]),
        tangential_lubrication=c["tangential_lubrication"],
        lubrication_stability=c["lubrication_stability"])


def _wall_velocities(scene: dict) -> np.ndarray:
    wl = scene["walls"]
    return np.array([[wl["bottom_velocity"][0], 0.0, wl["bottom_velocity"][1]],
                     [wl["top_velocity"][0], 0.0, wl["top_velocity"][1]]])


def wall_lubrication_model(scene: dict, particles, h: float):
    """F_lt and its torque with the walls (docs/methods.md §6) for the non-free (fixed or
    prescribed) particles, which the collision model does not move: what it would add to their
    resolved force, for the near-wall validation. (n, 3) force and torque, zero for free
    particles and beyond the resolved gap."""
    n = particles.n
    F, T, Fl = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    prm = _params(scene, h).packed()
    walls, ly = _wall_velocities(scene), scene["domain"]["ly"]
    x, u, w, r = particles.x, particles.u, particles.omega, particles.radius
    for p in np.flatnonzero(~particles.free):
        for q, gap, ny in ((WALL_BOTTOM, x[p, 1] - r[p], -1.0), (WALL_TOP, ly - x[p, 1] - r[p], 1.0)):
            tangential_lubrication(p, q, gap, 0.0, ny, 0.0, u, w, r, walls, prm, F, T, Fl)
    return Fl, T


def collision_model(scene: dict, particles, h: float):
    """The [B17] model of a resolved scene, or None without free particles or with collisions
    off (the scene decides the work)."""
    if not scene["collisions"]["enabled"] or not particles.free.any():
        return None
    d = scene["domain"]
    return CollisionModel(_params(scene, h), particles.radius, particles.mass, particles.inertia,
                          particles.free, d["lx"], d["ly"], d["lz"],
                          wall_velocity=_wall_velocities(scene))


class CollisionModel:
    """Collision forces and contact records of a particle scene.

    Parameters
    ----------
    params : CollisionParams
    radius, mass, inertia : (n,) float arrays (inertia = 2/5 m R^2 for the solid sphere)
    free : (n,) bool; non-free (fixed or prescribed) particles are not integrated, free particles
        still collide with them; a pair of two non-free particles is skipped, and so are the walls
        for a non-free particle.
    lx, ly, lz : domain; x and z periodic, walls at y = 0 and y = ly.
    wall_velocity : optional (2, 3) velocities of the bottom and the top wall (default at rest).
    """

    def __init__(self, params: CollisionParams, radius, mass, inertia, free, lx, ly, lz,
                 wall_velocity=None):
        if not isinstance(params, CollisionParams):
            raise TypeError("params must be a CollisionParams")
        self.params = params
        self.radius = np.ascontiguousarray(radius, dtype=np.float64).reshape(-1)
        n = self.radius.size
        self.n = n
        self.mass = np.ascontiguousarray(mass, dtype=np.float64).reshape(-1)
        self.inertia = np.ascontiguousarray(inertia, dtype=np.float64).reshape(-1)
        self.free = np.ascontiguousarray(free, dtype=np.bool_).reshape(-1)
        for name, arr in (("mass", self.mass), ("inertia", self.inertia), ("free", self.free)):
            if arr.size != n:
                raise ValueError(f"collisions: {name} has {arr.size} entries, radius has {n}")
        if n == 0:
            raise ValueError("collisions: the scene has no particles")
        if np.any(~(self.radius > 0.0)):
            raise ValueError("collisions: radius must be > 0")
        fm = self.free
        if np.any(~(self.mass[fm] > 0.0)) or np.any(~np.isfinite(self.mass[fm])):
            raise ValueError("collisions: mass of a free particle must be finite and > 0")
        self.lx, self.ly, self.lz = float(lx), float(ly), float(lz)
        if not (self.lx > 0 and self.ly > 0 and self.lz > 0):
            raise ValueError("collisions: lx, ly, lz must be > 0")
        wv = np.zeros((2, 3)) if wall_velocity is None else np.array(wall_velocity, dtype=float)
        if wv.shape != (2, 3):
            raise ValueError("collisions: wall_velocity must have shape (2, 3)")
        self.wall_velocity = wv
        self._prm = params.packed()
        vol = 4.0 / 3.0 * math.pi * self.radius ** 3
        safe_m = np.where(fm, self.mass, 1.0)
        # per-particle constants; zero for non-free particles (they never set a contact's scales)
        self._rho = np.where(fm, safe_m / vol, 0.0)
        # u_crit = 9 St_crit mu_f / (rho_p D_p) (docs/methods.md §6)
        self._u_crit = np.where(fm, 9.0 * params.st_crit * params.mu_f
                                / (np.where(fm, self._rho, 1.0) * 2.0 * self.radius), 0.0)
        self._k_grav = np.where(fm, safe_m * params.gravity
                                * (params.rest_overlap * self.radius) ** -1.5, 0.0)
        self._reach = params.reach(float(self.radius.max()))
        self.rec_f = np.zeros((0, N_F))
        self.rec_i = np.zeros((0, N_I), dtype=np.int64)
        self.n_pair_searches = 0
        # per particle: time, frozen approach speed u_in and St of its first contact (NaN: none)
        self.first_contact = np.full((n, 3), np.nan)

    # ---------------------------------------------------------------- search
    def pair_search(self, x) -> np.ndarray:
        """Pairs (p, q), p < q, with gap <= reach (cell lists, minimum image in x and z)."""
        self.n_pair_searches += 1
        return _pair_candidates(np.ascontiguousarray(x, dtype=np.float64), self.radius, self.free,
                                self.lx, self.ly, self.lz, self._reach)

    # ---------------------------------------------------------------- forces
    def forces(self, t, dt, x, u, omega):
        """Collision force F (n,3) and torque T (n,3) at state (x, u, omega) and time t.

        Uses the current records, adds records for pairs/walls that came within reach, and starts
        a record (k_n, d_n, k_t, d_t, u_in, St frozen) for a contact that begins now (gap <= 0,
        not separating). dt is the fluid time step (T_c = contact_steps dt). ``parts`` holds the
        per-particle normal-contact, tangential and lubrication forces and the parts from the
        bottom and the top wall (n,3).
        """
        x = np.ascontiguousarray(x, dtype=np.float64)
        u = np.ascontiguousarray(u, dtype=np.float64)
        omega = np.ascontiguousarray(omega, dtype=np.float64)
        if not dt > 0:
            raise ValueError(f"collisions: dt = {dt!r} must be > 0")
        self.n_pair_searches += self.n > 1
        self.rec_f, self.rec_i, F, T, Fn, Ft, Fl, Fw = _forces(
            float(t), float(dt), x, u, omega, *self._kernel_args())
        return F, T, {"normal": Fn, "tangential": Ft, "lubrication": Fl,
                      "wall_bottom": Fw[:, :3], "wall_top": Fw[:, 3:]}

    def _kernel_args(self):
        """The model's constants and records, in ``_forces``'s order after t, dt, x, u, omega;
        the last, None for one particle, drops the pair search from the compiled kernels."""
        return (self.radius, self.mass, self.free, self._u_crit, self._k_grav, self._rho, self.lx,
                self.ly, self.lz, self.wall_velocity, self._prm, self.rec_f, self.rec_i,
                self._reach, True if self.n > 1 else None)

    def fluid_forces_off(self, x) -> np.ndarray:
        """bool (n): particles in a contact with gap <= 0 whose impact Stokes number
        St = rho_p u_in D_p / (9 mu_f) exceeds st_crit ([B17] Eqs. 21-22)."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        return _fluid_off(x, self.radius, self.lx, self.ly, self.lz, self._prm, self.rec_f,
                          self.rec_i, self.n)

    def contact_coefficients(self, p, q, u_in, dt) -> dict:
        """k_n, d_n, k_t, d_t, St_p, St_q that a contact (p, q) starting at approach speed u_in
        would get (including the slow-contact rule and the gravity floor)."""
        rf = np.zeros(N_F)
        _start_contact(rf, int(p), int(q), float(u_in), 0.0, float(dt), self.radius, self.mass,
                       self.free, self._u_crit, self._k_grav, self._rho, self._prm)
        return {"k_n": rf[F_KN], "d_n": rf[F_DN], "k_t": rf[F_KT], "d_t": rf[F_DT],
                "st_p": rf[F_STP], "st_q": rf[F_STQ]}

    @property
    def u_crit(self) -> np.ndarray:
        """Per-particle critical approach speed 9 St_crit mu_f / (rho_p D_p)."""
        return self._u_crit.copy()

    def note_contacts(self, t):
        """Keep, for each particle not yet in contact, time t, u_in and St of the first touching
        record (a wall or a partner) it appears in."""
        fc = self.first_contact
        if not self.rec_i.shape[0] or not np.isnan(fc[:, 0]).any():
            return
        rows = np.nonzero(self.rec_i[:, I_TOUCH] == 1)[0]
        for col, st_col in ((I_P, F_STP), (I_Q, F_STQ)):
            who = self.rec_i[rows, col]
            keep = who >= 0
            r, w = rows[keep], who[keep]
            new = np.isnan(fc[w, 0])
            w_new, first = np.unique(w[new], return_index=True)
            r_new = r[new][first]
            fc[w_new, 0] = t
            fc[w_new, 1] = self.rec_f[r_new, F_UIN]
            fc[w_new, 2] = self.rec_f[r_new, st_col]

    # ---------------------------------------------------------------- records
    @property
    def n_records(self) -> int:
        return int(self.rec_i.shape[0])

    def records(self) -> dict:
        """The contact records as named columns (copies)."""
        out = {name: self.rec_f[:, k].copy() for k, name in enumerate(FLOAT_COLUMNS)}
        out.update({name: self.rec_i[:, k].copy() for k, name in enumerate(INT_COLUMNS)})
        return out

    def state_dict(self) -> dict:
        """Everything needed to continue bitwise: the records, as numpy arrays (copies)."""
        return {"collision_records_f": self.rec_f.copy(),
                "collision_records_i": self.rec_i.copy(),
                "collision_n_particles": np.array(self.n, dtype=np.int64),
                "collision_first_contact": self.first_contact.copy()}

    def load_state_dict(self, d: dict):
        rf = np.ascontiguousarray(d["collision_records_f"], dtype=np.float64)
        ri = np.ascontiguousarray(d["collision_records_i"], dtype=np.int64)
        n = int(np.asarray(d["collision_n_particles"]))
        if n != self.n:
            raise ValueError(f"collisions: checkpoint has {n} particles, the model {self.n}")
        if rf.ndim != 2 or rf.shape[1] != N_F or ri.ndim != 2 or ri.shape[1] != N_I \
                or rf.shape[0] != ri.shape[0]:
            raise ValueError("collisions: checkpoint records have the wrong shape")
        if ri.shape[0] and (ri[:, I_P].min() < 0 or ri[:, I_P].max() >= n or ri[:, I_Q].min() < -2
                            or ri[:, I_Q].max() >= n):
            raise ValueError("collisions: checkpoint records name particles that do not exist")
        self.rec_f = rf.copy()
        self.rec_i = ri.copy()
        if "collision_first_contact" in d:
            self.first_contact[...] = d["collision_first_contact"]


# ----------------------------------------------------------------------------- integration


def integrate(model: CollisionModel, t, dt, span, n_sub, x, u, omega, F_ext, T_ext, mass, inertia,
              free) -> dict:
    """Advance the free particles over ``span`` in ``n_sub`` equal sub-steps delta = span/n_sub
    with the external force F_ext and torque T_ext frozen. Each sub-step (Heun):

        F_c0 = F_c(x, u);  u~ = u + delta/m (F_ext + F_c0);  x~ = x + delta/2 (u + u~)
        F_c1 = F_c(x~, u~); u' = u + delta/m (F_ext + (F_c0 + F_c1)/2);  x' = x + delta/2 (u + u')

    omega alike with I and the torques, then the spring update and the periodic wrap in x and z.
    Non-free particles keep x, u, omega (their motion belongs to the caller).

    Returns a dict: ``x``, ``u``, ``omega`` (new arrays) and the time averages over the span of
    what was applied, sum(delta (F_c0 + F_c1)/2) / span: ``force``, ``torque``, and per part
    ``force_normal``, ``force_tangential``, ``force_lubrication``, and the parts from the bottom
    and the top wall, ``force_wall_bottom``, ``force_wall_top``.
    """
    n_sub = int(n_sub)
    if n_sub < 1:
        raise ValueError(f"collisions: n_sub = {n_sub} must be >= 1")
    if not span > 0:
        raise ValueError(f"collisions: span = {span!r} must be > 0")
    x = np.ascontiguousarray(x, dtype=np.float64)
    u = np.ascontiguousarray(u, dtype=np.float64)
    omega = np.ascontiguousarray(omega, dtype=np.float64)
    F_ext = np.ascontiguousarray(F_ext, dtype=np.float64)
    T_ext = np.ascontiguousarray(T_ext, dtype=np.float64)
    free = np.ascontiguousarray(free, dtype=np.bool_)
    mass = np.asarray(mass, dtype=np.float64)
    inertia = np.asarray(inertia, dtype=np.float64)
    inv_m = np.where(free, 1.0 / np.where(free, mass, 1.0), 0.0)
    inv_i = np.where(free, 1.0 / np.where(free, inertia, 1.0), 0.0)
    if not dt > 0:
        raise ValueError(f"collisions: dt = {dt!r} must be > 0")
    args = model._kernel_args()
    x, u, omega, *acc, model.rec_f, model.rec_i, searches = _integrate(
        float(t), float(dt), float(span), n_sub, x, u, omega, F_ext, T_ext, inv_m, inv_i, free,
        *args)
    model.n_pair_searches += searches
    names = ("force", "torque") + tuple(f"force_{part}" for part in COLLISION_PARTS)
    out = {k: v / span for k, v in zip(names, acc)}
    out.update(x=x, u=u, omega=omega)
    return out


def dry_step(model: CollisionModel, t, dt, x, u, omega, F_ext, T_ext, mass=None, inertia=None,
             free=None) -> dict:
    """One fluid step dt of particle motion alone: the RK3 spans (8/15, 2/15, 5/15) dt integrated
    with substeps = (8, 2, 5) sub-steps (each dt/15 by default), F_ext and T_ext frozen.
    Returns the dict of :func:`integrate` with the averages taken over dt."""
    mass = model.mass if mass is None else mass
    inertia = model.inertia if inertia is None else inertia
    free = model.free if free is None else free
    acc = None
    t0 = t
    for frac, n_sub in zip(RK3_SPANS, model.params.substeps):
        span = frac * dt
        res = integrate(model, t0, dt, span, n_sub, x, u, omega, F_ext, T_ext, mass, inertia, free)
        x, u, omega = res["x"], res["u"], res["omega"]
        if acc is None:
            acc = {k: v * (span / dt) for k, v in res.items() if k not in ("x", "u", "omega")}
        else:
            for k in acc:
                acc[k] += res[k] * (span / dt)
        t0 += span
    acc.update(x=x, u=u, omega=omega)
    return acc

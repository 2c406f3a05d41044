"""Particle-wall and particle-particle collisions of [B17] (docs/methods.md §5-6).

Model (all forces act on particle p; particle q receives the opposite force):

* gap ``zeta_n = |x_q - x_p| - R_p - R_q`` (minimum image in the periodic x and z), or the
  distance to the wall minus R_p; ``n`` the unit vector from p towards q (or towards the wall);
  ``g_cp = u_p - u_q + R_p omega_p x n + R_q omega_q x n`` (wall: ``u_q`` the wall velocity, no
  ``omega_q`` term), ``g_n = (g_cp . n) n``, ``g_t = g_cp - g_n``.
* lubrication, ``0 < zeta_n <= lubrication_range h``:
  ``F_l = -6 pi mu_f R_eff^2 g_n / max(zeta_n, zeta_min)`` with ``zeta_min = zeta_min R_mean``.
* tangential lubrication (paper Eq. 4 F_lt, ``tangential_lubrication``), ``zeta_n < zeta_res =
  lubrication_range h``: the log-singular sliding and rolling resistance of [GCB67a] / [JO84]
  counted below zeta_res, ``L = ln(zeta_res / max(zeta_n, zeta_min))``, force and torque
  (:func:`contact.tangential_lubrication`; docs/methods.md §6).
* normal contact, ``zeta_n <= 0`` (adaptive collision time [KF12b] with the explicit fit of [R15]):
  ``F_n = -k_n |zeta_n|^{3/2} n - d_n g_n``, k_n and d_n frozen at the start of the contact
  (see :func:`actm_coefficients`), contact time ``T_c = contact_steps dt``.
* tangential contact: ``F_t = -k_t xi_t - d_t g_t`` capped at ``mu |F_n|`` (``mu_s`` while sticking,
  ``mu_k`` once sliding), ``k_t = kappa m_eff pi^2 / T_c^2``, ``kappa = 2 (1 - nu_P) / (2 - nu_P)``,
  ``d_t = 2 sqrt(m_eff k_t) (-ln e) / sqrt(pi^2 + ln^2 e)``; torque on p ``R_p n x F_t`` and on q
  ``R_q n x F_t``.

References: [B17] Biegert, Vowinckel & Meiburg, J. Comput. Phys. 340:105 (2017); [KF12b] Kempe &
Froehlich, J. Fluid Mech. 709:445 (2012); [R15] Ray, Kempe & Froehlich, Int. J. Multiphase Flow
(2015).

Contact records
---------------
One record per interacting pair (p, q): q >= 0 another particle (q > p), q = -1 the bottom wall
(y = 0), q = -2 the top wall (y = ly). A record exists while the pair is within lubrication range
(``touching = 0``) or in a contact that has started (``touching = 1``). Records are kept sorted by
the key ``p (n + 2) + q + 2`` so that every operation on them is deterministic (bitwise restarts).
Float columns (``rec_f``): start time, u_in, k_n, d_n, k_t, d_t, xi_t (3), St of p, St of q.
Integer columns (``rec_i``): p, q, touching, sliding.

Modules: ``params`` (parameters, record layout), ``search`` (walls and pairs within reach),
``contact`` (the contact law), ``integrator`` (sub-steps), ``model`` (the model of a scene).

Time integration
----------------
:func:`integrate` advances the particles over a span in equal sub-steps with a predictor-corrector
(Heun) and the external force frozen; :func:`dry_step` applies the three spans (8/15, 2/15, 5/15) dt
of one fluid RK3 step with (8, 2, 5) sub-steps each ([B17], docs/methods.md §5), so that every particle
sub-step is dt/15.
"""
from __future__ import annotations

from .model import (RK3_SPANS, CollisionModel, collision_model, dry_step, integrate,
                    wall_lubrication_model)
from .params import WALL_BOTTOM, WALL_TOP, CollisionParams, actm_coefficients

__all__ = ["CollisionParams", "CollisionModel", "collision_model", "actm_coefficients",
           "integrate", "dry_step", "wall_lubrication_model", "WALL_BOTTOM", "WALL_TOP", "RK3_SPANS"]

"""The rolling state of a particle at a wall (summary.json ``particles[i].rolling``, README "Output
files"): the slip of its contact point, the rolling ratio, the ratio of the tangential to the
normal collision force, stick or slide, and when it starts to roll.

Conventions. The wall is the nearer one (bottom at y = 0, top at y = ly); n is the unit vector
from the centre towards it (bottom: -e_y, top: +e_y). The velocity of the contact point relative
to the wall is u_p + omega_p x (R_p n) - u_wall; its tangential part (the y component dropped) is
the slip velocity. On the bottom wall omega x (R n) = R (omega_z, 0, -omega_x), so

    slip_x = u_p,x + omega_p,z R_p - u_wall,x,

zero for a sphere rolling without slip in +x (omega_z = -u_p,x / R_p). The rolling ratio is
1 - slip_x / (u_p,x - u_wall,x), which is -omega_z R_p / u_p,x on the bottom wall at rest:
1 rolling without slip, 0 sliding without rotation.

Wall-contact codes (the ``wall_contact`` history): 0 no wall contact, 1 sticking, 2 sliding
(a wall record of the particle with ``touching`` = 1, and its ``sliding`` flag); -1 unknown
(samples of a checkpoint written before the code was recorded).

Pure numpy on arrays; :meth:`Simulation.rolling_state` hands in the run's history and state.
"""
from __future__ import annotations

import math

import numpy as np

NO_CONTACT, STICK, SLIDE, UNKNOWN = 0, 1, 2, -1
CONTACT_NAMES = {NO_CONTACT: "none", STICK: "stick", SLIDE: "slide"}

# rolling: |slip| below this fraction of |u_p - u_wall| (tangential parts)
ROLLING_SLIP_FRACTION = 0.01


def wall_contact_codes(n: int, rec_i, q_col: int, p_col: int, touch_col: int, slide_col: int):
    """(n,) int64 wall-contact code of every particle from the contact records (``rec_i`` of the
    collision model, or None without one). A particle in contact with both walls counts as
    sliding if either contact slides."""
    codes = np.zeros(n, dtype=np.int64)
    if rec_i is None or not len(rec_i):
        return codes
    for row in np.asarray(rec_i):
        if row[q_col] < 0 and row[touch_col] == 1:
            p = int(row[p_col])
            codes[p] = max(codes[p], SLIDE if row[slide_col] else STICK)
    return codes


def nearest_wall(y, radius, ly):
    """'bottom' or 'top' (the nearer wall of a centre at height y) and the gap to it."""
    gap_b, gap_t = y - radius, ly - y - radius
    return ("bottom", gap_b) if gap_b <= gap_t else ("top", gap_t)


def slip_velocity(u, omega, radius, wall: str, wall_velocity):
    """Tangential velocity of the contact point relative to the wall, (..., 3) with y = 0:
    u + omega x (R n) - u_wall, n = -e_y (bottom) or +e_y (top). ``wall_velocity``: (u, w) of
    that wall."""
    u = np.asarray(u, dtype=float)
    omega = np.asarray(omega, dtype=float)
    s = -1.0 if wall == "bottom" else 1.0   # n = s e_y
    # omega x (s e_y) = s (-omega_z, 0, omega_x)
    out = np.empty(np.broadcast_shapes(u.shape, omega.shape))
    out[..., 0] = u[..., 0] - s * radius * omega[..., 2] - wall_velocity[0]
    out[..., 1] = 0.0
    out[..., 2] = u[..., 2] + s * radius * omega[..., 0] - wall_velocity[1]
    return out


def rolling_ratio(u, slip, wall_velocity):
    """1 - slip_x / (u_x - u_wall,x) (= -omega_z R / u_x on the bottom wall at rest); NaN where
    the particle does not move relative to the wall in x."""
    rel = np.asarray(u, dtype=float)[..., 0] - wall_velocity[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(rel != 0.0, 1.0 - np.asarray(slip)[..., 0] / np.where(rel != 0, rel, 1.0),
                        np.nan)


def force_ratio(f_tangential, f_normal):
    """|F_c,t| / |F_c,n|; NaN without a normal force."""
    ft = np.linalg.norm(np.asarray(f_tangential, dtype=float), axis=-1)
    fn = np.linalg.norm(np.asarray(f_normal, dtype=float), axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(fn > 0.0, ft / np.where(fn > 0, fn, 1.0), np.nan)


def is_rolling(u, slip, wall_velocity, fraction=ROLLING_SLIP_FRACTION):
    """|slip| < fraction |u - u_wall| (tangential parts), elementwise over (..., 3)."""
    rel = np.asarray(u, dtype=float).copy()
    rel[..., 0] -= wall_velocity[0]
    rel[..., 1] = 0.0
    rel[..., 2] -= wall_velocity[1]
    return np.linalg.norm(slip, axis=-1) < fraction * np.linalg.norm(rel, axis=-1)


def rolling_since(times, rolling, t_end, rolling_at_end):
    """The earliest sample time from which the particle rolls at every later sample and at t_end
    (``rolling``: bool per sample, times ascending), or None. A stretch that is only the final
    state (no earlier sample, or one at t_end itself) is not sustained: None."""
    if not rolling_at_end:
        return None
    times = np.asarray(times, dtype=float)
    rolling = np.asarray(rolling, dtype=bool)
    k = len(rolling)
    while k > 0 and rolling[k - 1]:
        k -= 1
    if k == len(rolling) or times[k] >= t_end:
        return None
    return float(times[k])


def _number(x):
    x = float(x)
    return x if math.isfinite(x) else None


def _stats(values):
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not v.size:
        return None
    return {"mean": float(v.mean()), "min": float(v.min()), "max": float(v.max())}


def particle_rolling_state(*, radius, ly, wall_velocities, x, u, omega, f_normal, f_tangential,
                           contact, t_end, history=None) -> dict:
    """The ``rolling`` entry of one particle in summary.json.

    Final state: ``x``, ``u``, ``omega`` (3,), the collision force parts ``f_normal`` and
    ``f_tangential`` (3,) of the last step, ``contact`` its wall-contact code now, ``t_end`` the time of
    that state. ``wall_velocities``: {"bottom": (u, w), "top": (u, w)}. ``history`` (optional):
    dict of arrays over the samples, ``time`` (m,), ``position``, ``velocity``,
    ``angular_velocity``, ``force_collision_normal``, ``force_collision_tangential`` (m, 3) and
    ``wall_contact`` (m,) for this particle (the forces may be missing: then no force-ratio
    statistics); its statistics leave out the sample at t = 0 (no
    step has ended there: no forces, no contact state).
    """
    wall, gap = nearest_wall(x[1], radius, ly)
    wv = wall_velocities[wall]
    slip = slip_velocity(u, omega, radius, wall, wv)
    rolls_now = bool(is_rolling(u, slip, wv))
    out = {
        "wall": wall, "gap": float(gap),
        "slip_velocity": slip.tolist(),
        "rolling_ratio": _number(rolling_ratio(u, slip, wv)),
        "force_ratio_tangential_normal": _number(force_ratio(f_tangential, f_normal)),
        "contact": CONTACT_NAMES[int(contact)],
        "rolling": rolls_now,
        "rolling_slip_fraction": ROLLING_SLIP_FRACTION,
    }
    h = history or {}
    t = np.asarray(h.get("time", []), dtype=float)
    codes = np.asarray(h.get("wall_contact", np.full(t.shape, UNKNOWN)), dtype=np.int64)
    keep = t > 0.0
    known = keep & (codes != UNKNOWN)
    in_contact = known & (codes > 0)
    n_known, n_contact = int(known.sum()), int(in_contact.sum())
    out["samples"] = int(keep.sum())
    out["contact_fraction"] = n_contact / n_known if n_known else None
    out["sliding_fraction"] = (int((codes[in_contact] == SLIDE).sum()) / n_contact
                               if n_contact else None)
    stats = {"slip_velocity_x": None, "rolling_ratio": None, "force_ratio_tangential_normal": None}
    since = None
    if t.size:
        hu = np.asarray(h["velocity"], dtype=float)
        hw = np.asarray(h["angular_velocity"], dtype=float)
        hy = np.asarray(h["position"], dtype=float)[:, 1]
        # each sample relative to the wall it is nearer to
        walls = np.where(hy - radius <= ly - hy - radius, "bottom", "top")
        hslip = np.empty_like(hu)
        hroll = np.empty(t.shape, dtype=bool)
        hratio = np.empty(t.shape)
        for name in ("bottom", "top"):
            sel = walls == name
            if sel.any():
                hslip[sel] = slip_velocity(hu[sel], hw[sel], radius, name, wall_velocities[name])
                hroll[sel] = is_rolling(hu[sel], hslip[sel], wall_velocities[name])
                hratio[sel] = rolling_ratio(hu[sel], hslip[sel], wall_velocities[name])
        stats = {"slip_velocity_x": _stats(hslip[in_contact, 0]),
                 "rolling_ratio": _stats(hratio[in_contact]), "force_ratio_tangential_normal": None}
        if "force_collision_normal" in h:  # not for a particle left out of output.history_particles
            fr = force_ratio(h["force_collision_tangential"], h["force_collision_normal"])
            stats["force_ratio_tangential_normal"] = _stats(fr[in_contact])
        since = rolling_since(t, hroll, t_end, rolls_now)
    out["in_contact"] = stats
    out["rolling_since"] = since
    return out

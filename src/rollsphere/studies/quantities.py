"""The quantities of a run that the studies compare (u_p, omega_p, F_hx, ... from summary.json),
and the small expression language of the validation scenes' ``quantity`` entries."""
from __future__ import annotations

import math
import re

# name -> (path in summary.json, label, description). Solver units; in the paper scene
# rho_f = ly = u_ref = 1, so these are also reference units (t_ref = ly/u_ref).
QUANTITIES = {
    "u_p": ("particles.0.velocity.0", r"$u_p$", "streamwise particle velocity"),
    "omega_p": ("particles.0.angular_velocity.2", r"$\omega_{p,z}$", "spanwise angular velocity"),
    "F_hx": ("particles.0.force_hydro.0", r"$F_{h,x}$", "streamwise hydrodynamic force"),
    "F_cx": ("particles.0.force_collision.0", r"$F_{c,x}$", "streamwise collision force"),
    "F_hx_film": ("particles.0.force_hydro_with_film.0", r"$F_{h,x} + F_{l,x}$",
                  "streamwise fluid force with the modelled lubrication films"),
    "F_cx_contact": ("particles.0.force_collision_contact.0", r"$F_{c,x} - F_{l,x}$",
                     "streamwise contact force (the collision force without the lubrication films)"),
    "tau_bottom_film": ("wall_shear_stress_bottom_with_film", r"$\tau_{w,bottom} - F_{l,x}/A$",
                        "bottom wall shear stress with the modelled films' share"),
    "tau_bottom": ("wall_shear_stress_bottom", r"$\tau_{w,bottom}$", "bottom wall shear stress"),
    "tau_top": ("wall_shear_stress_top", r"$\tau_{w,top}$", "top wall shear stress"),
    "u_bulk": ("bulk_velocity", r"$u_b$", "bulk velocity"),
    # the rolling state (summary.json particles[i].rolling, dynamics/rolling.py)
    "u_slip": ("particles.0.rolling.slip_velocity.0", r"$u_{slip}$",
               "slip velocity of the contact point, u_p,x + omega_p,z R_p on the bottom wall"),
    "rolling_ratio": ("particles.0.rolling.rolling_ratio", r"$-\omega_{p,z} R_p/u_p$",
                      "rolling ratio -omega_p,z R_p / u_p,x (1: rolling without slip)"),
    "F_ratio": ("particles.0.rolling.force_ratio_tangential_normal", r"$|F_{c,t}|/|F_{c,n}|$",
                "tangential over normal collision force (mu_k while sliding)"),
    "sliding_fraction": ("particles.0.rolling.sliding_fraction", "sliding fraction",
                         "fraction of the history samples in wall contact that slide"),
}


# the quantities whose convergence order the pipeline reports by default
CONVERGENCE_QUANTITIES = ("u_p", "omega_p", "F_hx", "F_cx", "F_hx_film", "F_cx_contact", "tau_bottom",
                          "tau_bottom_film", "tau_top", "u_bulk", "u_slip", "rolling_ratio")


def summary_value(summary: dict, path: str):
    """The number at a dotted path of summary.json (``particles.0.velocity.1``); list items by
    index. None when the path does not exist or does not end at a number."""
    node = summary
    for part in path.strip().split("."):
        if isinstance(node, list):
            if not re.fullmatch(r"-?\d+", part):
                return None
            i = int(part)
            if not -len(node) <= i < len(node):
                return None
            node = node[i]
        elif isinstance(node, dict):
            if part not in node:
                return None
            node = node[part]
        else:
            return None
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        return None
    return float(node)


_ABS = re.compile(r"^abs\((.*)\)$")


_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


_COMPONENT = {"x": "0", "y": "1", "z": "2"}


# where the expression of "name = expression at t_end (...)" ends
_EXPR_END = re.compile(r"\s+(?:at|if|for|in|with|when)\s|[,;]")


def measured_value(summary: dict, quantity: str):
    """Evaluate a validation quantity against a run's outcome (the convention of the validation
    table). ``quantity`` is

    * an expression: a term, or a ratio ``term / term``; a term is a name of :data:`QUANTITIES`
      (``u_p``, ``omega_p``, ``F_hx``, ...) or a path into summary.json, with list items as
      ``.0`` or ``[0]`` and vector components also as ``_x``, ``_y``, ``_z``
      (``particles.0.velocity.1`` = ``particles[0].velocity_y``), optionally in ``abs(...)`` or
      after a ``-``, or a number (but not numbers only);
    * or ``name = expression [at t_end ...]``: the name when it resolves itself, else the
      expression, read up to the first " at ", " if ", "," and the like.

    Returns None ("not measured") when nothing resolves.
    """
    text = " ".join(str(quantity).split())
    candidates = [text]
    if "=" in text:
        name, _, rhs = text.partition("=")
        candidates += [name.strip(), _EXPR_END.split(rhs.strip(), maxsplit=1)[0].strip()]
    else:
        candidates.append(_EXPR_END.split(text, maxsplit=1)[0].strip())
    for cand in candidates:
        v = _expression(summary, cand)
        if v is not None:
            return v
    return None


def _expression(summary, text):
    parts = [p.strip() for p in text.split("/")]
    if len(parts) > 2 or not all(parts):
        return None
    if all(_NUMBER.match(p.lstrip("-").strip()) for p in parts):
        return None  # a number alone is not a measurement
    vals = [_term(summary, p) for p in parts]
    if any(v is None for v in vals):
        return None
    if len(vals) == 2:
        return vals[0] / vals[1] if vals[1] != 0 else None
    return vals[0]


def _term(summary, text):
    text = text.strip()
    sign = 1.0
    if text.startswith("-"):
        sign, text = -1.0, text[1:].strip()
    m = _ABS.match(text)
    if m:
        v = _term(summary, m.group(1))
        return None if v is None else sign * abs(v)
    if _NUMBER.match(text):
        return sign * float(text)
    exact = summary.get(text)  # a top-level name that holds a dot itself ("e_0.1D")
    if isinstance(exact, (int, float)) and not isinstance(exact, bool):
        return sign * float(exact)
    if text in QUANTITIES:
        text = QUANTITIES[text][0]
    path = re.sub(r"\[\s*(-?\d+)\s*\]", r".\1", text)
    v = summary_value(summary, path)
    if v is None:  # vector components as _x, _y, _z
        parts = [re.sub(r"^(.+)_([xyz])$", lambda mm: f"{mm.group(1)}.{_COMPONENT[mm.group(2)]}", q)
                 for q in path.split(".")]
        v = summary_value(summary, ".".join(parts))
    return None if v is None else sign * v


def run_quantities(summary: dict, names=None) -> dict:
    """The study quantities of one run (NaN for a missing one)."""
    out = {}
    for name in names or QUANTITIES:
        v = summary_value(summary, QUANTITIES[name][0])
        out[name] = math.nan if v is None else v
    return out

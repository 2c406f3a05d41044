"""Wet sphere-wall impacts: effective restitution against the Stokes number (issue 4, acceptance).

A sphere (rho_p/rho_f about 8, like the steel spheres of Gondret et al.) is driven onto the bottom wall
(y = 0) through fluid at rest, with gravity, fluid forces, lubrication and the [B17] contact model on.
The scenes are ``config/scenes/validation/wet_impact_st*.yaml`` (16 cells per diameter, published
reference values in their ``validation:`` lists); ``docs/validation_wet_impact.md`` has the set-up,
the table and what falls short. The tests here run three of them at 12 cells per diameter.

Measured quantities (``measure``):

* ``u_in``, ``St_in``: the normal approach speed the model freezes when the contact starts, and
  St = rho_p u_in D_p / (9 mu_f) from it (the contact record's ``u_in``, ``st_p``).
* ``u_app``, ``St_app``: the approach speed when the gap falls through 0.5 D_p, before the wall is felt
  (the experiments' St is based on the speed just before impact, before the lubrication film slows the
  sphere, i.e. about this one).
* ``u_out``: the largest rebound speed (step ends) after the contact started; ``e_contact`` = u_out/u_in
  (the definition of the issue), ``e_max`` = u_out/u_app.
* ``e_0.1D``: the rebound speed when the gap rises through 0.1 D_p over the nominal approach speed
  u_app (0 if the sphere does not rise that far): the experiments' definition ([G02] read the
  rebound speed at about 0.1 D_p and divide by their approach speed u_in), what we compare with the
  experiments and the fit [L05].
* ``e_0.1D_local`` (a record): the same rebound speed over the approach speed when the gap fell
  through 0.1 D_p, the definition used before issue 13 (larger by u_app/u_0.1D, 1.08 at St = 27).
* ``rebound_height_over_D``, ``peak_time_over_tref``: largest gap after the first contact, / D_p, and
  the time from the contact start to it, / sqrt(D_p/g).

References (public values only):
[G02] Gondret, Lance & Petit, Phys. Fluids 14:643 (2002): e = 0 below St_c ~ 10, e -> e_dry at large
      St; the trajectories of their St = 27 and St = 152 cases as distributed with the PARTIES code
      (m-jalabert/PARTIES-VoF-IBM, PARTIES/testcases/Gondret_Testcase/Reference_data/gondret27_expy.dat
      and gondret152_expy.dat), read here: St = 27: rebound peak 0.329 D_p at 0.775 t_ref, rebound speed
      at 0.1 D_p 0.197 m/s for u_in = 0.518 m/s (e_0.1D = 0.38 +- 0.03); St = 152: 0.49 m/s at 0.1 D_p for
      0.59 m/s (e_0.1D = 0.84 +- 0.03), gap 1.157 D_p at 0.5 t_ref.
[J01] Joseph, Zenit, Hunt & Rosenwinkel, J. Fluid Mech. 433:329 (2001): no rebound below St ~ 10,
      e close to the dry value above St ~ 500.
[L05] Legendre, Daniel & Guiraud, Phys. Fluids 17:097105 (2005), and Legendre, Zenit, Daniel & Guiraud,
      Chem. Eng. Sci. 61:3543 (2006): fit e/e_dry = exp(-35/St) of the data of [G02] and [J01].
[B17] Biegert, Vowinckel & Meiburg, J. Comput. Phys. 340:105 (2017), Sec. 4: zeta_min = 3e-3 R_p from
      the St = 27 trajectory of [G02]; fluid forces off during contacts with St > St_crit = 5.
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np
import pytest

try:
    import rollsphere  # noqa: F401
except ImportError:  # a bare checkout without the installed package
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from rollsphere.analysis.measures import crossing as _crossing  # noqa: E402
from rollsphere.scene import apply_override, parse_override, read_scene_file, resolve  # noqa: E402
from rollsphere.dynamics.simulation import Simulation  # noqa: E402

SCENES = Path(__file__).resolve().parents[1] / "config" / "scenes" / "validation"
E_DRY = 0.97


def legendre_fit(st: float) -> float:
    """[L05]: e = e_dry exp(-35/St)."""
    return E_DRY * math.exp(-35.0 / st)


def load(name: str, cells_per_diameter: float | None = None, overrides=()) -> dict:
    """The scene ``wet_impact_<name>.yaml``, optionally at another resolution and with ``--set``
    style overrides (``key.path=value`` strings, e.g. ``collisions.zeta_min=0.01``)."""
    raw = read_scene_file(SCENES / f"wet_impact_{name}.yaml")
    if cells_per_diameter is not None:
        raw["grid"] = {"cells_per_diameter": cells_per_diameter}
    for item in overrides:
        apply_override(raw, *parse_override(item))
    return resolve(raw)


def measure(scene: dict, wall_limit: float = 300.0) -> dict:
    """Run one impact scene (to its t_end, or until the rebound peak has passed) and measure it."""
    t_wall = time.perf_counter()
    sim = Simulation(scene, threads=1)
    p = sim.particles
    R, D, rho_p = p.radius[0], p.diameter[0], p.density[0]
    mu = scene["fluid"]["viscosity"]
    g = float(np.linalg.norm(scene["gravity"]))
    t_ref = math.sqrt(D / g) if g > 0 else float("nan")
    h = sim.grid.dx
    t_end = scene["time"]["t_end"]
    ts, gaps, vs = [sim.time], [p.x[0, 1] - R], [p.u[0, 1]]
    u_in = st_in = t_c = None
    u_out = 0.0
    peak_passed = False
    while sim.time < t_end * (1 - 1e-12):
        sim.step(sim.next_dt())
        gap, v = p.x[0, 1] - R, p.u[0, 1]
        ts.append(sim.time)
        gaps.append(gap)
        vs.append(v)
        rec = sim.collisions.records()
        touching = np.nonzero((rec["q"] == -1) & (rec["touching"] == 1))[0]
        if u_in is None and touching.size:
            u_in, st_in, t_c = rec["u_in"][touching[0]], rec["st_p"][touching[0]], sim.time
        if t_c is not None:
            u_out = max(u_out, v)
            if u_out > 0 and v < 0 and not touching.size and gap > 2 * h:
                peak_passed = True
                break
        if time.perf_counter() - t_wall > wall_limit:
            raise RuntimeError(f"{scene['name']}: over {wall_limit} s of wall time")
    ts, gaps, vs = np.array(ts), np.array(gaps), np.array(vs)
    _, u_app = _crossing(ts, gaps, vs, 0.5 * D, rising=False)
    _, u_01_in = _crossing(ts, gaps, vs, 0.1 * D, rising=False)
    out = {"name": scene["name"], "cells_per_diameter": D / h, "rho_ratio": rho_p / scene["fluid"]["density"],
           "St_app": rho_p * u_app * D / (9 * mu), "u_app": u_app, "u_in": u_in, "St_in": st_in,
           "u_out": u_out, "steps": sim.step_count, "wall_s": time.perf_counter() - t_wall,
           "peak_passed": peak_passed, "t_ref": t_ref}
    if t_c is None:
        raise AssertionError(f"{scene['name']}: the sphere never touched the wall")
    after = ts >= t_c - 1e-12
    ta, ga, va = ts[after], gaps[after], vs[after]
    _, u_01_out = _crossing(ta, ga, va, 0.1 * D, rising=True)
    k = int(np.argmax(ga))
    out.update(
        e_contact=u_out / u_in, e_max=u_out / u_app,
        e_01=(u_01_out / u_app) if u_01_out is not None else 0.0,
        e_01_local=(u_01_out / u_01_in) if u_01_out is not None else 0.0,
        u_01_in=u_01_in, u_01_out=u_01_out if u_01_out is not None else 0.0,
        rebound_height_over_D=max(float(ga[k]), 0.0) / D,
        peak_time_over_tref=(ta[k] - t_c) / t_ref if peak_passed else float("nan"),
        min_gap_over_D=float(gaps.min()) / D)
    for frac in (0.5, 1.0):
        tt = t_c + frac * t_ref
        out[f"gap_over_D_at_{frac:g}tref"] = (float(np.interp(tt, ta, ga)) / D if tt <= ta[-1]
                                              else float("nan"))
    return out


QUANTITY = {"e_0.1D": "e_01", "e_0.1D_local": "e_01_local", "e_contact": "e_contact", "rebound_height_over_D": "rebound_height_over_D",
            "peak_time_over_tref": "peak_time_over_tref", "gap_over_D_at_0.5tref": "gap_over_D_at_0.5tref"}


def check(scene: dict, res: dict):
    """Every ``validation:`` entry of the scene: (quantity, measured, published, tolerance, ok)."""
    rows = []
    for item in scene["validation"]:
        got = res[QUANTITY[item["quantity"]]]
        ref, tol = item["value"], item.get("tolerance", 0.0)
        allowed = tol * abs(ref) if item.get("relative", True) else tol
        rows.append((item["quantity"], got, ref, allowed, abs(got - ref) <= allowed, item["source"]))
    return rows


# ----------------------------------------------------------------------------- the tests (12 cells per D)
@pytest.fixture(scope="module")
def coarse():
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = measure(load(name, cells_per_diameter=12))
        return cache[name]
    return get


def test_low_stokes_no_rebound(coarse):
    """St_app ~ 7.5 < St_c ~ 10 [G02, J01]: the sphere must not leave the wall. It rises 0.0010 D_p at
    12 and 0.0008 D_p at 16 cells per diameter, inside the roughness layer (zeta_min = 0.0015 D_p), from
    a contact that starts at St_in < 1 (the lubrication film has taken 90 % of the approach speed). The
    bound 0.01 D_p is about 7 zeta_min."""
    r = coarse("st8")
    assert 6.0 < r["St_app"] < 10.0, r
    assert r["St_in"] < 5.0, r   # enduring-contact regime: fluid forces stay on ([B17] Eq. 22)
    assert r["rebound_height_over_D"] < 0.01, r
    assert r["e_01"] == 0.0, r


def test_high_stokes_rebound_gondret_152(coarse):
    """Gondret's St = 152 case (rho_p/rho_f, Re and Froude number matched). [G02]'s trajectory gives
    e_0.1D = 0.84 +- 0.03 (reading); measured 0.794 at 12 and 0.798 at 16 cells per diameter (over the
    approach speed at 0.5 D_p; 0.819 and 0.821 over the speed at 0.1 D_p, the definition before issue 13):
    tolerance 0.06 = reading 0.03 + resolution and box 0.03.
    Against the fit [L05] the tolerance is the fit's own distance from [G02]'s trajectory here, 0.07."""
    r = coarse("st152")
    assert 130 < r["St_app"] < 160, r
    assert abs(r["e_01"] - 0.84) <= 0.06, r
    assert abs(r["e_01"] - legendre_fit(r["St_app"])) <= 0.07, r
    # fluid forces are off during the contact (St_in > St_crit): the contact itself returns e_dry
    # (R15 fit error 1.5 %, buoyant-weight impulse and step-end sampling: 0.04)
    assert r["St_in"] > 5.0
    assert abs(r["e_contact"] - E_DRY) <= 0.04, r
    assert r["rebound_height_over_D"] > 0.5, r


def test_rebound_rises_with_stokes(coarse):
    """Gondret's St = 27 case: a rebound, weaker than at St = 152. e_0.1D = 0.340 at 12 and 0.348 at
    16 cells per diameter with the scene's forcing (0.381 at 16 with the default forcing and the
    zeta_min calibrated for it, docs/validation_wet_impact.md); [G02]: 0.38 +- 0.03 (reading).
    Tolerance 0.05 = reading 0.03 + resolution 0.02 (0.34, 0.356, 0.360 at 12, 16, 24 cells per
    diameter in a 4 D_p box, an earlier series over the speed at 0.1 D_p)."""
    r27, r152 = coarse("st27"), coarse("st152")
    assert 20 < r27["St_app"] < 30, r27
    assert abs(r27["e_01"] - 0.38) <= 0.05, r27
    assert 0.0 < r27["e_01"] < r152["e_01"]
    assert 0.0 < r27["rebound_height_over_D"] < r152["rebound_height_over_D"]


# ----------------------------------------------------------------------------- the full cases
def main(argv):
    """python tests/test_validation_wet_impact.py [--cells N] [--set KEY.PATH=VALUE ...] [NAME ...]:
    run the full cases (the scenes' 16 cells per D unless --cells) and print the table of
    docs/validation_wet_impact.md and every validation entry."""
    import argparse

    ap = argparse.ArgumentParser(prog="test_validation_wet_impact.py")
    ap.add_argument("names", nargs="*", metavar="NAME", help="st8 st16 st27 st42 st86 st152 st500 (default all)")
    ap.add_argument("--cells", type=float, default=None, help="cells per diameter (default: the scene's)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE",
                    help="scene override (repeatable), e.g. --set collisions.zeta_min=0.01")
    ap.add_argument("--wall-limit", type=float, default=1800.0, help="wall seconds per case (default 1800)")
    args = ap.parse_args(argv)
    names = args.names or ["st8", "st16", "st27", "st42", "st86", "st152", "st500"]
    results = []
    for name in names:
        scene = load(name, args.cells, args.set)
        res = measure(scene, wall_limit=args.wall_limit)
        results.append((scene, res))
        print(f"{name}: {res['steps']} steps, {res['wall_s']:.1f} s", flush=True)
    print()
    print("| case | rho_p/rho_f | St_app | St_in | e_contact | e_max | e_0.1D | e_0.1D_local | fit [L05] | "
          "rebound height / D |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for scene, r in results:
        print(f"| {r['name']} | {r['rho_ratio']:.3g} | {r['St_app']:.1f} | {r['St_in']:.2f} | "
              f"{r['e_contact']:.3f} | {r['e_max']:.3f} | {r['e_01']:.3f} | {r['e_01_local']:.3f} | "
              f"{legendre_fit(r['St_app']):.3f} | {r['rebound_height_over_D']:.4f} |")
    print()
    failed = 0
    for scene, r in results:
        extra = (f" peak_time/t_ref {r['peak_time_over_tref']:.3f}, gap/D at 0.5 t_ref "
                 f"{r['gap_over_D_at_0.5tref']:.3f}, at 1 t_ref {r['gap_over_D_at_1tref']:.3f}, "
                 f"min gap/D {r['min_gap_over_D']:.4f}")
        print(f"{r['name']}:{extra}")
        for q, got, ref, allowed, ok, src in check(scene, r):
            failed += not ok
            print(f"   {'ok  ' if ok else 'FAIL'} {q}: measured {got:.3f}, published {ref:.3f} +- {allowed:.3f}"
                  f"  ({src[:60]}...)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

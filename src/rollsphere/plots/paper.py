"""The paper's figures from a run folder (run.h5 + the budget tables): 1b, 3a-d, 4.

Budget figures follow the paper: the stress <sigma_x>/sigma_ref on the horizontal axis against
y/Ly on the vertical one, with the closure residual drawn on each budget plot.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .. import io  # noqa: E402
from . import FIGURE_TABLES, FIGURES  # noqa: E402,F401  (the lists live where no matplotlib is imported)


def _profile_axes(title):
    fig, ax = plt.subplots(figsize=(4.2, 4.6), layout="constrained")
    ax.axvline(0.0, color="0.8", lw=0.8)
    ax.set_xlabel(r"$\langle\sigma_x\rangle/\sigma_{ref}$")
    ax.set_ylabel(r"$y/L_y$")
    ax.set_ylim(0, 1)
    ax.set_title(title, fontsize=10)
    return fig, ax


def _particle_band(ax, run):
    p = run.get("particles") or {}
    if "position" in p:
        ly = run["grid"].ly
        for pos, d in zip(p["position"][-1], p["attrs"]["diameter"]):
            ax.axhspan((pos[1] - d / 2) / ly, (pos[1] + d / 2) / ly, color="0.93", zorder=0)


def _lines(ax, df, spec):
    for col, label, style in spec:
        ax.plot(df[col], df["y_over_ly"], style, label=label, lw=1.4)
    ax.legend(fontsize=7, frameon=False, loc="best")


def fig1b(run, path):
    """u contours in the x-y plane through the particle centre, with the particle outline."""
    g = run["grid"]
    uc = run["centred"]["u"]
    p = run.get("particles") or {}
    zc = p["position"][-1][0][2] if "position" in p else g.lz / 2
    k = int(np.clip(np.floor(zc / g.dz), 0, g.nz - 1))
    u_ref = run["scene"]["reference"]["u_ref"]
    # periodic in x: shift the plane so that the (first) particle sits in the middle
    x0 = p["position"][-1][0][0] if "position" in p else g.lx / 2
    shift = int(round(x0 / g.dx - g.nx / 2))
    plane = np.roll(uc[:, :, k], -shift, axis=0)
    x = g.x_centre + shift * g.dx - x0
    wb = run["scene"]["walls"]["bottom_velocity"][0]
    wt = run["scene"]["walls"]["top_velocity"][0]
    plane = np.hstack([np.full((g.nx, 1), wb), plane, np.full((g.nx, 1), wt)])  # add the walls
    y = np.concatenate([[0.0], g.y_centre, [g.ly]])
    fig, ax = plt.subplots(figsize=(5.2, 4.4), layout="constrained")
    cs = ax.contourf(x / g.ly, y / g.ly, plane.T / u_ref, levels=20, cmap="viridis")
    fig.colorbar(cs, ax=ax, label=r"$u/u_{ref}$")
    if "position" in p:
        for pos, d in zip(p["position"][-1], p["attrs"]["diameter"]):
            r = np.sqrt(max(0.0, (d / 2) ** 2 - (zc - pos[2]) ** 2))
            dx = (pos[0] - x0 + g.lx / 2) % g.lx - g.lx / 2
            ax.add_patch(plt.Circle((dx / g.ly, pos[1] / g.ly), r / g.ly, fill=False,
                                    color="white", lw=1.5))
    ax.set_aspect("equal")
    ax.set_xlabel(r"$(x - x_p)/L_y$")
    ax.set_ylabel(r"$y/L_y$")
    ax.set_title(f"Fig. 1b: streamwise velocity, t = {run['time'] / run['scene']['reference']['t_ref']:.3g} "
                 r"$t_{ref}$", fontsize=10)
    _save(fig, path)


# budget figures: (table, title, [(column, label, line style), ...])
PROFILE_FIGURES = {
    # the step-integrated terms (the ledger's, over the last budgets.window_steps steps), with the
    # unsteady term; the paper plots the steady form, whose residual is drawn beside (the
    # balance at one time level is the eq10_instantaneous table)
    "fig3a": (FIGURE_TABLES["fig3a"], "Fig. 3a: fluid-phase balance (Eq. 10)\nstep-integrated, unsteady term "
              "included",
              [("external", "external", "k-"), ("fluid", "fluid", "C0-"),
               ("particle", "particle", "C1-"), ("unsteady", "unsteady", "C2--"),
               ("residual", "residual", "r:"),
               ("residual_steady", "residual, steady form (paper)", "m:")]),
    "fig3b": (FIGURE_TABLES["fig3b"], "Fig. 3b: particle-phase balance (Eq. 15)",
              [("acceleration", r"$m_p\,du_p/dt$", "k-"), ("force_ibm", r"$F_{IBM}$", "C0-"),
               ("force_inner", r"$F_r$", "C1-"), ("force_collision", r"$F_c$", "C3-"),
               ("force_gravity", r"$F_g$", "C2--"), ("residual", "residual", "r:")]),
    "fig3c": (FIGURE_TABLES["fig3c"], "Fig. 3c: fluid stress",
              [("fluid", "fluid", "k-"), ("fluid_viscous", "viscous", "C0-"),
               ("fluid_convective", "convective", "C1-")]),
    "fig3d": (FIGURE_TABLES["fig3d"], "Fig. 3d: particle stress (fluid phase)",
              [("particle", "particle", "k-"), ("particle_ibm", "IBM", "C0-"),
               ("particle_viscous", "viscous", "C1-"), ("particle_convective", "convective", "C2-")]),
    "fig4": (FIGURE_TABLES["fig4"], "Fig. 4: mixture balance (Eq. 16)",
             [("external", "external", "k-"), ("fluid", "fluid", "C0-"),
              ("collision", "collision", "C3-"), ("total", "fluid + collision", "C4--"),
              ("particle_fluid_phase", "particle (fluid phase)", "C1:"), ("gap", "gap", "r:")]),
    "fig4_local": (FIGURE_TABLES["fig4_local"], "Mixture balance closed inside the layer\n"
                   "(plane cut, the particles' internal stress)",
                   [("external_mixture", "external", "k-"), ("fluid", "fluid", "C0-"),
                    ("particle_stress", "particle (internal stress)", "C3-"),
                    ("unsteady", "unsteady", "C2--"), ("total", "total", "C4--"),
                    ("gap", "gap", "r:")]),
    "fig4_gap_parts": (FIGURE_TABLES["fig4_gap_parts"], "The gap of Fig. 4, by its parts",
                       [("gap", "gap (Fig. 4)", "k-"),
                        ("hydro_at_surface", "$F_{IBM}$ at the surface, not the centre", "C0-"),
                        ("unsteady_fluid", "unsteady fluid", "C2--"),
                        ("inner_fluid_stress", "inner fluid's stress", "C1-"),
                        ("inertia_weight", r"$m_p du_p/dt - F_g$ at the centre", "C4:"),
                        ("inner_fluid", "$F_r$ over the volume", "C5:"),
                        ("local", "sharp surface against the forcing's supports", "r:")]),
}


def profile_figure(run, table, title, lines, path):
    """Stress profiles against y/Ly with the particle layer shaded."""
    fig, ax = _profile_axes(title)
    _particle_band(ax, run)
    _lines(ax, table, lines)
    _save(fig, path)


def _save(fig, path):
    path = Path(path)
    for ext in (".png", ".pdf"):
        with io.atomic_output(path.with_suffix(ext)) as tmp:
            fig.savefig(tmp, dpi=150, format=ext[1:])
    plt.close(fig)


def make_all(run_dir, out_dir, tables=None) -> list[Path]:
    """All figures of a run with budgets; returns the PNG paths."""
    from ..analysis import budgets

    run = budgets.load_run(run_dir)
    if tables is None:  # the tables of `rollsphere budgets` when they are up to date
        tables = io.read_budgets(run_dir) or budgets.compute(run_dir, run=run)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    fig1b(run, out / "fig1b")
    for name, (table, title, lines) in PROFILE_FIGURES.items():
        if table in tables:  # particle-free runs have no Eq. 15 and 16
            profile_figure(run, tables[table], title, lines, out / name)
    return sorted(out.glob("fig*.png"))

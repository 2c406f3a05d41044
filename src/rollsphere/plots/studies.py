"""The studies' figures (docs/methods.md §9): convergence in space or time, run time against
error, the density sweep (end state and histories) and the stability map. Each function takes the
study's data frame (the tables the workflow writes) and the output path; the workflow scripts only
read and write files.
"""
from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ..io import atomic_output  # noqa: E402
from ..studies.quantities import QUANTITIES  # noqa: E402


def save_figure(fig, path):
    try:
        with atomic_output(path) as tmp:
            fig.savefig(tmp, dpi=150, format=os.path.splitext(path)[1][1:] or "png")
    finally:
        plt.close(fig)


def log_ticks(axis, values=None):
    """Readable ticks on a log axis spanning less than a few decades: at ``values`` (e.g. the
    levels of a sweep) or at 1, 2, 5 x 10^k, labelled as plain numbers, no minor labels."""
    from matplotlib import ticker

    if values is not None:
        axis.set_major_locator(ticker.FixedLocator(sorted(set(float(v) for v in values))))
    else:
        axis.set_major_locator(ticker.LogLocator(subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(ticker.FuncFormatter(lambda v, _: f"{v:.3g}"))
    axis.set_minor_formatter(ticker.NullFormatter())


def convergence(levels: pd.DataFrame, orders: pd.DataFrame, quantities, h_col: str, axis: str, path):
    """Log-log relative error of every level against the extrapolated value (``levels`` with the
    ``<q>_rel_error`` columns, ``orders`` of ``rollsphere.studies.convergence``), the level size
    in ``h_col``, ``axis`` "space" or "time"; slopes 1 and 2 for reference."""
    x = levels[h_col].to_numpy(float)
    fig, ax = plt.subplots(figsize=(6.0, 4.6), layout="constrained")
    markers = "osD^v<>"
    for i, q in enumerate(quantities):
        e = levels[f"{q}_rel_error"].to_numpy(float)
        ok = np.isfinite(e) & (e > 0)
        if not ok.any():
            continue
        row = orders.set_index("quantity").loc[q]
        lab = QUANTITIES[q][1] + (f" (p = {row['order']:.2f})" if np.isfinite(row["order"])
                                  else f" ({row['kind']})")
        ax.loglog(x[ok], e[ok], marker=markers[i % len(markers)], lw=1.2, label=lab)
    # reference slopes through the coarsest level's median error
    finite = [levels[f"{q}_rel_error"].to_numpy(float) for q in quantities]
    e0 = np.nanmedian([v[0] for v in finite if np.isfinite(v[0]) and v[0] > 0] or [1e-2])
    xs = np.array([x.min(), x.max()])
    for p, style in ((1, "k--"), (2, "k:")):
        ax.loglog(xs, e0 * (xs / x.max()) ** p, style, lw=0.8, label=f"slope {p}")
    log_ticks(ax.xaxis, x)
    ax.set_xlabel(r"$h/D_p$" if axis == "space" else r"$\Delta t/t_{ref}$ (mean step)")
    ax.set_ylabel(r"$|f - f^*|/|f^*|$")
    ax.set_title(f"Convergence in {'space' if axis == 'space' else 'time'}", fontsize=10)
    ax.legend(fontsize=7, frameon=False, loc="best")
    save_figure(fig, path)


def runtime_error(runs: pd.DataFrame, quantities, path):
    """One panel per quantity: relative error against the cost (stepping and output time, no jit:
    column ``cost_s``) of every run of the space and
    time sweeps (column ``sweep``), the Pareto front (``<q>_pareto``) joined in red."""
    n = len(quantities)
    ncol = min(n, 4)
    nrow = int(np.ceil(n / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.2 * ncol, 2.9 * nrow), layout="constrained",
                             squeeze=False)
    for ax, q in zip(axes.flat, quantities):
        for sweep, marker in (("space", "o"), ("time", "s")):
            sel = runs[runs["sweep"] == sweep]
            ok = sel[f"{q}_rel_error"] > 0
            ax.loglog(sel.loc[ok, "cost_s"], sel.loc[ok, f"{q}_rel_error"], marker, mfc="none",
                      label=f"{sweep} sweep")
            for _, r in sel[ok].iterrows():
                lab = f"{r['cells_per_diameter']:g}" if sweep == "space" else f"CFL {r['cfl']:g}"
                ax.annotate(lab, (r["cost_s"], r[f"{q}_rel_error"]), fontsize=6,
                            xytext=(3, 3), textcoords="offset points")
        front = runs[runs[f"{q}_pareto"] & (runs[f"{q}_rel_error"] > 0)].sort_values("cost_s")
        if len(front):
            ax.loglog(front["cost_s"], front[f"{q}_rel_error"], "r-", lw=1.0, zorder=0,
                      label="Pareto front")
            ax.loglog(front["cost_s"], front[f"{q}_rel_error"], "r.", ms=4)
        log_ticks(ax.xaxis)
        log_ticks(ax.yaxis)
        ax.set_title(QUANTITIES[q][1], fontsize=9)
        ax.set_xlabel("stepping + output time [s]", fontsize=8)
        ax.set_ylabel("relative error", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=6, frameon=False)
    save_figure(fig, path)


def density_sweep(df: pd.DataFrame, path):
    """End state against rho_p/rho_f (the density sweep's table, sorted by ``density_ratio``)."""
    fig, axes = plt.subplots(2, 3, figsize=(10, 5.6), layout="constrained")
    panels = [("u_p", r"$u_p/u_{ref}$"), ("omega_p", r"$\omega_{p,z}\,t_{ref}$"),
              ("rolling_ratio", r"$-\omega_{p,z} D_p/(2u_p)$"), ("F_hx", r"$F_{h,x}$"),
              ("F_cx", r"$F_{c,x}$"), ("tau_bottom", r"$\tau_w$")]
    for ax, (col, label) in zip(axes.flat, panels):
        ax.plot(df["density_ratio"], df[col], "o-", label="bottom" if col == "tau_bottom" else None)
        if col == "tau_bottom":
            ax.plot(df["density_ratio"], -df["tau_top"], "s--", label="top (sign flipped)")
            ax.legend(fontsize=7, frameon=False)
        ax.set_xscale("log")
        log_ticks(ax.xaxis, df["density_ratio"])
        ax.set_xlabel(r"$\rho_p/\rho_f$")
        ax.set_ylabel(label)
    fig.suptitle("Density sweep at fixed |g|: end state", fontsize=10)
    save_figure(fig, path)


def density_history(histories: dict, path):
    """Particle histories of the density sweep: ``{density ratio: DataFrame with the columns
    t_over_tref, u_p, omega_p, y_p_over_dp}``, one line per density ratio."""
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.6), layout="constrained")
    for rho, h in sorted(histories.items(), key=lambda item: item[0]):
        t = h["t_over_tref"].to_numpy()
        axes[0].plot(t, h["u_p"].to_numpy(), lw=1.2, label=rf"$\rho_p/\rho_f$ = {rho:g}")
        axes[1].plot(t, h["omega_p"].to_numpy(), lw=1.2)
        axes[2].plot(t, h["y_p_over_dp"].to_numpy(), lw=1.2)
    for ax, label in zip(axes, (r"$u_p/u_{ref}$", r"$\omega_{p,z}\,t_{ref}$", r"$y_p/D_p$")):
        ax.set_xlabel(r"$t/t_{ref}$")
        ax.set_ylabel(label)
    axes[0].legend(fontsize=7, frameon=False)
    fig.suptitle("Density sweep: particle histories", fontsize=10)
    save_figure(fig, path)


def stability_map(df: pd.DataFrame, path):
    """Stable and unstable cases over density ratio and CFL, one panel per inner-fluid treatment
    (the stability table: ``inner_fluid, cfl, density_ratio, status, steps, steps_requested,
    cells_per_diameter``)."""
    treatments = list(dict.fromkeys(df["inner_fluid"]))
    cfls = sorted(df["cfl"].unique())
    rhos = sorted(df["density_ratio"].unique())
    colours = {"stable": "tab:green", "unstable": "tab:red", "failed": "tab:gray"}
    markers = {"stable": "o", "unstable": "X", "failed": "s"}
    fig, axes = plt.subplots(1, len(treatments), figsize=(4.4 * len(treatments), 3.8),
                             layout="constrained", squeeze=False, sharey=True)
    for ax, inner in zip(axes.flat, treatments):
        sub = df[df["inner_fluid"] == inner]
        for status in ("stable", "unstable", "failed"):
            s = sub[sub["status"] == status]
            if len(s):
                ax.scatter(s["density_ratio"], s["cfl"], c=colours[status], marker=markers[status],
                           s=90, label=status, edgecolors="k", linewidths=0.5)
        for _, r in sub[sub["status"] != "stable"].iterrows():
            ax.annotate(f"{int(r['steps'])}", (r["density_ratio"], r["cfl"]), fontsize=6,
                        xytext=(0, 8), textcoords="offset points", ha="center")
        ax.set_xscale("log")
        ax.set_xticks(rhos)
        ax.set_xticklabels([f"{r:g}" for r in rhos], fontsize=7)
        ax.minorticks_off()
        ax.set_yticks(cfls)
        ax.set_xlabel(r"$\rho_p/\rho_f$")
        ax.set_title(f"inner fluid: {inner}", fontsize=10)
        ax.set_ylim(0, max(cfls) * 1.15)
    axes.flat[0].set_ylabel("CFL")
    axes.flat[0].legend(fontsize=7, frameon=True, loc="lower right")
    fig.suptitle(f"Stability map ({int(df['steps_requested'].iloc[0])} steps, "
                 f"D_p/h = {df['cells_per_diameter'].iloc[0]:g}; number: step of the blow-up)",
                 fontsize=9)
    save_figure(fig, path)


def bed_flow_rate(df, fits, reference, path):
    """The bed study against the bed's Shields number (the window's means, bars one standard
    deviation of theta): left the viscous-scaled particle flow rate q_v, right q_p / q_f with the
    reference cases; each with its fitted laws (``fits`` keyed by the column)."""
    fig, axes = plt.subplots(1, 2, figsize=(9.6, 4.0))
    th = np.linspace(max(df["theta"].min() * 0.8, 1e-3), df["theta"].max() * 1.2, 100)
    for ax, col, label in ((axes[0], "q_viscous", "q_v = q_p mu / ((rho_p - rho_f) g D^3)"),
                           (axes[1], "q_p_over_q_f", "q_p / q_f")):
        f = fits[col]
        ax.errorbar(df["theta"], df[col], xerr=df["theta_std"], fmt="o", color="C0",
                    label="rollsphere (window means)")
        if np.isfinite(f.get("threshold", np.nan)):
            tc = f["threshold"]
            q3 = f["cubic_prefactor"] * np.clip(th - tc, 0, None) ** 3
            ax.plot(th[q3 > 0], q3[q3 > 0], "C0--",
                    label=f"A (theta - theta_c)^3 (fit, theta_c = {tc:.3g})")
        if np.isfinite(f.get("exponent", np.nan)):
            ax.plot(th, f["prefactor"] * th ** f["exponent"], "C1:",
                    label=f"a theta^{f['exponent']:.2f} (fit)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        log_ticks(ax.xaxis)
        ax.set_xlabel("bed Shields number theta = 6 mu q_f / (h_f^2 (rho_p - rho_f) g D)",
                      fontsize=8)
        ax.set_ylabel(label)
    for i, (case, theta, q, lo, hi) in enumerate(reference):
        axes[1].errorbar([theta], [q], yerr=[[q - lo], [hi - q]], fmt="s", color="C3", mfc="none",
                         label="Aussillous et al. 2013 (via Biegert et al. 2017)" if i == 0 else None)
    for ax in axes:
        ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)


def bed_budgets(profiles, path):
    """The bed study's budgets: per run, the locally closed mixture balance (its total stress and
    gap) and the paper-form Eq. 16 gap against y, in sigma_ref (the budget tables' own unit)."""
    fig, axes = plt.subplots(1, 2, figsize=(8.0, 4.0), sharey=True)
    for i, (label, closed, eq16) in enumerate(profiles):
        c = f"C{i}"
        axes[0].plot(closed["total"], closed["y_over_ly"], c, label=f"{label}: total")
        axes[0].plot(eq16["gap"], eq16["y_over_ly"], c + "--", label=f"{label}: Eq. 16 gap")
        axes[1].plot(closed["gap"], closed["y_over_ly"], c, label=label)
    axes[0].set_xlabel("stress / sigma_ref")
    axes[0].set_ylabel("y / L_y")
    axes[0].legend(fontsize=6)
    axes[1].set_xlabel("gap of the locally closed balance / sigma_ref")
    from matplotlib import ticker

    axes[1].xaxis.set_major_formatter(ticker.FormatStrFormatter("%.0e"))
    axes[1].tick_params(axis="x", labelrotation=45, labelsize=7)
    fig.tight_layout()
    save_figure(fig, path)

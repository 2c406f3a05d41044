"""Largest budget residuals of every study run (rollsphere.budgets.residual_summary of the CSV
tables, the physical checks of the checks table among them) and the whole-run momentum balance
of summary.json; and what each closure proves (a bookkeeping identity or a physical check, and
what it would catch). A run without particles has only the fluid-phase tables (params.tables:
the tables of each run); its particle columns stay empty."""
import json
import os
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
from _common import log_to, write_csv, write_html  # noqa: E402

import pandas as pd  # noqa: E402

from rollsphere.analysis import budgets  # noqa: E402

sm = snakemake  # noqa: F821
log_to(sm)
rows = []
for run, run_tables, spath in zip(sm.params.runs, sm.params.tables, sm.input.summaries):
    run_dir = os.path.dirname(spath)
    tables = {t: pd.read_csv(os.path.join(run_dir, f"budget_{t}.csv")) for t in run_tables}
    with open(spath) as fh:
        s = json.load(fh)
    mb = s.get("momentum_balance", {})
    row = {"run": run, "steps": s["steps"], **budgets.residual_summary(tables)}
    for key in ("fluid_residual", "particle_residual", "total_residual", "ibm_reaction_residual"):
        if key in mb:
            row[f"momentum.{key}"] = abs(mb[key])
    row["max_divergence"] = s["max_divergence"]
    rows.append(row)
df = pd.DataFrame(rows)
write_csv(sm.output.csv, df)
print(df.to_string(index=False))

# What each closure proves (docs/methods.md §8): the bookkeeping identities hold to round-off for
# any phi and any split of a term between the phases; the physical checks compare a term with a
# quantity computed another way.
IDENTITY, CHECK, RESULT = "bookkeeping identity", "physical check", "physical result"
CLOSURES = [
    ("eq10_step.residual", IDENTITY,
     "plane-mean x-momentum over the last step: a term the stepper applies that the ledger misses "
     "or weights wrongly (an RK weight off, the IBM force dropped); blind to phi and to the split"),
    ("eq15_step.residual", IDENTITY,
     "the particle update: an impulse (F_IBM, F_r, F_g, F_c) applied but not recorded, or with "
     "the wrong span"),
    ("eq15_instantaneous.residual", IDENTITY,
     "the same at t_end (the backward d(m u_p)/dt is the extrapolated step-mean force)"),
    ("eq16.gap_unsteady_wall", IDENTITY,
     "Eq. 10's identity with the kernel's unit integral: a coarse-graining that loses part of a "
     "force (with the wall footprint: the stress on the fluid inside the sphere where its "
     "Hertzian contact cuts the wall)"),
    ("eq16.gap_unsteady_clear_fluid", IDENTITY, "the same above the particle layer"),
    ("momentum.total_residual", IDENTITY,
     "the whole channel: driving, wall stresses, IBM reaction, collisions, particle momentum"),
    ("eq10_instantaneous.residual", CHECK,
     "the state at t_end against the balance at one time level (fields at t_end, forces "
     "extrapolated from the step means, d/dt backward, both second order): a field-based term at "
     "the wrong place, time or sign; residual_steady (the paper's form) measures the unsteadiness"),
    ("checks.particle_stress_gap", CHECK,
     "the particle stress of Eq. 10 across the layer against the x-momentum the fields carry into "
     "a control box around the particle (no IBM force used): the IBM part of the particle stress "
     "with a wrong sign, weight or normalisation"),
    ("checks.fluid_stress_exact_phi", CHECK,
     "the fluid-phase stress against the same with the exact sphere indicator in place of phi: phi "
     "at the wrong place, time or value (random phi gives 0.2-0.3)"),
    ("checks.step_against_instantaneous", CHECK,
     "each Eq. 10 term of the ledger against the same term from the fields at t_end (they differ "
     "by the change over a step): a term the ledger drops or splits wrongly"),
    ("checks.volume", CHECK,
     "sum alpha h^3 against V_p, the volume the inner-fluid integrals see (second order in h)"),
    ("eq16.gap_unsteady_layer", RESULT,
     "the paper's finding: inside the layer the coarse-grained collision stress does not sit where "
     "the IBM forces act"),
    ("mixture_local.gap", IDENTITY,
     "the locally closed mixture balance (plane cut, IBM force where the forcing applies it): Eq. 10 "
     "with each particle's row impulses; a row term dropped or misplaced (a slice of the solid's "
     "momentum change, the inner fluid's rows, a wall's contact force) opens it"),
    ("mixture_local_instantaneous.gap", CHECK,
     "the same at t_end (fields at t_end, row forces extrapolated, d/dt backward): a row term at the "
     "wrong time or sign"),
    ("mixture_checks.row_sums", CHECK,
     "each particle's rows (kernel weights by owner, surface patches, inner integral by rows, the "
     "sphere's slices) against its totals: a slice or a row term that loses or invents momentum"),
    ("mixture_checks.stress_at_wall", CHECK,
     "the solid's internal stress at the wall against the bottom wall's contact force"),
    ("mixture_wall_normal.gap_last_substep", CHECK,
     "the wall-normal mixture at t_end (pressure, v v, the particles' load), with the forcing of the "
     "last sub-step that the pressure balances (gap: with the forcing extrapolated to t_end)"),
    ("mixture_local_surface.gap", RESULT,
     "the same with the IBM force on the sharp surface (each marker's surface patch) instead of "
     "the forcing's kernel supports: how far from its marker the forcing acts, O(h)"),
]
paper = df[df["run"] == sm.params.paper]
legend = pd.DataFrame([{"closure": c, "kind": k, "what it would catch": what,
                        "paper run": float(paper.iloc[0][c]) if len(paper) and c in paper else float("nan")}
                       for c, k, what in CLOSURES])

note = ("Largest |residual| over y of each balance, in units of sigma<sub>ref</sub>: "
        "eq10_step / eq15_step integrate every term with the weights the solver applied over the "
        "last step (exact to round-off); residual_steady omits the unsteady term; the "
        "*_instantaneous tables are the balances at one time level, t<sub>end</sub> (docs/methods.md "
        "§8); eq16 gap: mixture balance (Eq. 16) without, gap_unsteady with the unsteady terms; "
        "checks.*: the physical checks (the table below; particle_stress_box and _eq10_particle are "
        "the two forces, in sigma<sub>ref</sub> per plane area). momentum.*: whole-run x-momentum "
        "balance of summary.json (solver units).")


def closes(value, limit=1e-3):
    return f"closes to {value:.1e}" if value < limit else f"leaves a gap of {value:.1e}"


if len(paper) and "eq16.gap_unsteady_wall" in paper and pd.notna(paper.iloc[0]["eq16.gap_unsteady_wall"]):
    r = paper.iloc[0]
    note += (
        f"<br><br>What the figures of the paper run ({sm.params.paper}) show, from these numbers: "
        f"the step-integrated Eq. 10 and Eq. 15 close to {r['eq10_step.residual']:.0e} and "
        f"{r['eq15_step.residual']:.0e} (identities); Eq. 10 at t<sub>end</sub> "
        f"{closes(r['eq10_instantaneous.residual'])} with its unsteady term and misses by "
        f"{r['eq10_instantaneous.residual_steady']:.1e} without it (the flow is still developing at "
        f"t<sub>end</sub>; Fig. 3a draws the step-integrated terms, with the unsteady one). The "
        f"particle stress of Eq. 10 across the layer agrees with the control-box force of the fields "
        f"to {r['checks.particle_stress_gap']:.1e} (of {abs(r['checks.particle_stress_eq10_particle']):.3f}); "
        f"the fluid-phase stress with the exact sphere in place of phi to "
        f"{r['checks.fluid_stress_exact_phi']:.1e}. The mixture balance (Eq. 16, Fig. 4) "
        f"{closes(r['eq16.gap_unsteady_wall'])} at the bottom wall, where the collision force takes "
        f"the whole particle load, and {closes(r['eq16.gap_unsteady_clear_fluid'])} in the clear fluid "
        f"above the particle layer; inside the layer the coarse-grained collision stress leaves a gap of "
        f"up to {r['eq16.gap_unsteady_layer']:.3f} (at y/L<sub>y</sub> = "
        f"{r['eq16.gap_unsteady_layer_y_over_ly']:.3f}): there the hydrodynamic force is spread by the "
        f"kernel, while the fluid-phase particle stress sits where the IBM forces act.")
if len(paper) and "mixture_local.gap" in paper and pd.notna(paper.iloc[0]["mixture_local.gap"]):
    r = paper.iloc[0]
    note += (
        f"<br><br>With every force where it acts and the particles' internal stress (the new "
        f"figure beside Fig. 4, fig4_local) the mixture balance closes at every height: largest gap "
        f"{r['mixture_local.gap']:.1e} step-integrated and {r['mixture_local_instantaneous.gap']:.1e} "
        f"at t<sub>end</sub>, against {r['eq16.gap']:.3f} for the paper's Eq. 16 (fig4_gap_parts "
        f"splits that gap: it is the hydrodynamic force acting on the particle's surface, not at its "
        f"centre). With the IBM force on the sharp surface instead of the forcing's supports the gap "
        f"is {r['mixture_local_surface.gap']:.1e}; the kernel version of width w R<sub>p</sub> "
        f"leaves {r['mixture_width_sweep.gap_w1']:.1e} at w = 1 and "
        f"{r['mixture_width_sweep.gap_w0.25']:.1e} at w = 0.25.")
    if "mixture_wall_normal.gap" in paper and pd.notna(r.get("mixture_wall_normal.gap")):
        note += (f" The wall-normal mixture balance at t<sub>end</sub> (the fluid's pressure and the "
                 f"particles' load) leaves {r['mixture_wall_normal.gap']:.1e}, and "
                 f"{r['mixture_wall_normal.gap_last_substep']:.1e} with the forcing of the last "
                 f"sub-step, which the pressure at t<sub>end</sub> balances.")
legend_note = ("Bookkeeping identities hold to round-off whatever phi is and however a term is split "
               "between the phases; they stay in the report as the proof that the ledger records what "
               "the stepper applied. Physical checks compare a term with a quantity computed another "
               "way; tests/test_checks.py holds them to tolerances and shows that a randomised phi, an "
               "RK weight 1 % off or a force dropped from the ledger turns at least one of them red. "
               "It also checks what needs no run: the plane-averaged phi against the exact "
               "cross-section (second order), the inner integrals of a rigid-body motion, the Eq. 15 "
               "kernel by quadrature, and the traction on a sphere around a fixed particle.")
write_html(sm.output.html, "Budget residuals",
           [(None, df, note), ("What each closure proves", legend, legend_note)])

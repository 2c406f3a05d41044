"""Convergence in space (resolution sweep) or time (CFL sweep): table of the levels with their
errors, observed orders and Richardson-extrapolated values, and a log-log error plot."""
import html
import json
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
from _common import log_to, write_csv, write_html, write_text  # noqa: E402

import pandas as pd  # noqa: E402

from rollsphere import studies  # noqa: E402
from rollsphere.plots import studies as plots  # noqa: E402

sm = snakemake  # noqa: F821
log_to(sm)
sweep = sm.wildcards.sweep
axis = sm.params.axis  # "space" (the sweep varies D_p/h) or "time" (it varies the CFL number)
quantities = list(sm.params.quantities)

rows = []
for run, par, path in zip(sm.params.runs, sm.params.parameters, sm.input.summaries):
    with open(path) as fh:
        s = json.load(fh)
    t_ref = s["reference"]["t_ref"]
    tm = s["timing"]  # rollsphere.dynamics.timing: the run's cost is its stepping and output, not the jit
    rows.append({"run": run, **par, "steps": s["steps"], "time_over_tref": s["time"] / t_ref,
                 "dt_over_tref": s["time"] / s["steps"] / t_ref,
                 "h_over_dp": 1.0 / par["cells_per_diameter"], "wall_time_s": s["wall_time_s"],
                 "cost_s": tm["stepping_s"] + tm["checkpoint_s"] + tm["output_s"],
                 "jit_s": tm["jit_s"], "setup_s": tm["setup_s"],
                 "max_divergence": s["max_divergence"], "threads": s.get("threads"),
                 **studies.run_quantities(s, quantities)})
levels = pd.DataFrame(rows)
# space: h = h/D_p; time: the mean step dt = t/steps (the CFL sets dt only approximately)
h_col = "h_over_dp" if axis == "space" else "dt_over_tref"
levels, orders = studies.convergence(levels, h_col, quantities)
orders.insert(1, "description", [studies.QUANTITIES[q][2] for q in orders["quantity"]])
orders.insert(0, "sweep", sweep)
write_csv(sm.output.levels, levels)
write_csv(sm.output.orders, orders)
print(orders.to_string(index=False))
# the sentence the report's caption and the table page open with (rollsphere.studies.NON_MONOTONE)
finest = levels.tail(3)
finest_text = (f"D_p/h = {', '.join(f'{c:g}' for c in finest['cells_per_diameter'])}"
               if axis == "space" else f"CFL = {', '.join(f'{c:g}' for c in finest['cfl'])}")
monotone_text = studies.non_monotone_text(sweep, orders, finest_text)
write_text(sm.output.monotone, monotone_text + "\n")
print(monotone_text)

# ---------------------------------------------------------------- html
what = ("resolution D<sub>p</sub>/h at CFL = " + ", ".join(f"{c:g}" for c in levels["cfl"].unique())
        if axis == "space" else
        "CFL number at D<sub>p</sub>/h = " + ", ".join(f"{c:g}" for c in levels["cells_per_diameter"].unique()))
note_orders = ("Observed order p from the three finest levels (general Richardson formula for "
               "unequal refinement ratios), the extrapolated value f*, and the grid convergence index "
               "of the finest level. The errors are against f*, or against the finest level where "
               f"p < {studies.P_MIN_REFERENCE:g} (not yet the asymptotic range) or f* is undefined. "
               "kind: monotone (p and f* defined), oscillatory (differences change "
               "sign: no order; errors against the finest level), divergent (p &le; 0), exact. "
               "Values in solver units (rho<sub>f</sub> = L<sub>y</sub> = u<sub>ref</sub> = 1).")
show_orders = orders[["quantity", "description", "order", "kind", "extrapolated", "finest", "gci_fine", "levels"]]
cols = ["cells_per_diameter", "cfl", "steps", h_col, "cost_s", "jit_s", "setup_s"]
values = levels[cols + quantities]
errors = levels[cols[:2] + [f"{q}_rel_error" for q in quantities]].rename(
    columns={f"{q}_rel_error": f"{q} rel. error" for q in quantities})
write_html(sm.output.html, f"Convergence in {sweep}: {what}", [
    ("Monotone convergence", None, html.escape(monotone_text)),
    ("Observed order and Richardson extrapolation", show_orders, note_orders),
    ("Values of every level", values, None),
    ("Relative error of every level against the extrapolated value", errors,
     "|f - f*| / |f*| (against the finest level when f* is not defined)."),
])

plots.convergence(levels, orders, quantities, h_col, axis, sm.output.plot)

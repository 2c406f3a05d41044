"""Run time against error of every run of the space and time sweeps, the Pareto front marked."""
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
from _common import log_to, write_csv, write_html  # noqa: E402

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from rollsphere import studies  # noqa: E402
from rollsphere.plots import studies as plots  # noqa: E402

sm = snakemake  # noqa: F821
log_to(sm)
quantities = list(sm.params.quantities)
space, time = pd.read_csv(sm.input.space), pd.read_csv(sm.input.time)
space_o = pd.read_csv(sm.input.space_orders).set_index("quantity")
time_o = pd.read_csv(sm.input.time_orders).set_index("quantity")
shared = sm.params.shared_run

refs = {}
for q in quantities:
    shared_value = float(time.loc[time["run"] == shared, q].iloc[0]) if shared else np.nan
    refs[q] = studies.combined_reference(space_o.loc[q, "reference"], time_o.loc[q, "reference"],
                                         shared_value)
runs = pd.concat([space.assign(sweep="space"), time.assign(sweep="time")], ignore_index=True)
runs = runs.drop_duplicates("run", keep="first")[["run", "sweep", "cells_per_diameter", "cfl",
                                                    "steps", "threads", "cost_s", "jit_s",
                                                    "setup_s", *quantities]]
for q in quantities:
    err = np.abs(runs[q] - refs[q]) / abs(refs[q]) if refs[q] else np.nan
    runs[f"{q}_rel_error"] = err
    runs[f"{q}_pareto"] = studies.pareto_front(runs["cost_s"], runs[f"{q}_rel_error"])
runs = runs.sort_values("cost_s").reset_index(drop=True)
write_csv(sm.output.csv, runs)
print(runs.to_string(index=False))

ref_table = pd.DataFrame({"quantity": quantities,
                          "space extrapolated": [space_o.loc[q, "reference"] for q in quantities],
                          "time extrapolated": [time_o.loc[q, "reference"] for q in quantities],
                          "reference f(0, 0)": [refs[q] for q in quantities]})
show = runs[["run", "cells_per_diameter", "cfl", "steps", "threads", "cost_s", "jit_s"]].copy()
for q in quantities:
    show[f"{q} rel. error"] = runs[f"{q}_rel_error"]
    show[f"{q} Pareto"] = runs[f"{q}_pareto"]
note = ("Reference value of each quantity: the spatially extrapolated value (at the CFL of the "
        "space sweep) corrected by the temporal error of the run the two sweeps share, "
        "f(0,0) = f*<sub>space</sub> - (f<sub>shared</sub> - f*<sub>time</sub>)"
        + ("" if shared else " (no shared run in this config: f*<sub>space</sub> alone)")
        + ". Where an extrapolation is not defined the finest level stands in for it.")
write_html(sm.output.html, "Run time against error", [
    ("Reference values", ref_table, note),
    ("Every run, ordered by its cost: cost_s is the wall time of stepping, checkpoints and "
     "output (rollsphere.dynamics.timing), without set-up and without jit_s, the time numba spent "
     "compiling kernels or loading them from its cache, which depends on which job of the "
     "study ran first; threads as run. Pareto: not dominated in both cost and error", show, None)])

plots.runtime_error(runs, quantities, sm.output.plot)

"""The bed study (issue 17): per Shields number the bed's measures over the averaging window and
its budgets' gaps; the fits of the flow rate against the bed's Shields number; the figures."""
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
from _common import log_to, write_csv, write_html  # noqa: E402

import pandas as pd  # noqa: E402

from rollsphere.analysis import bed  # noqa: E402
from rollsphere.io.runfile import read_run  # noqa: E402
from rollsphere.plots import studies as plots  # noqa: E402

sm = snakemake  # noqa: F821
log_to(sm)
rows, profiles = [], []
for run_id, theta_set, h5 in zip(sm.params.runs, sm.params.shields, sm.input.h5):
    run = read_run(h5)
    run_dir = h5.rsplit("/", 1)[0]
    tables = {t: pd.read_csv(f"{run_dir}/budget_{t}.csv")
              for t in ("eq16", "mixture_local", "mixture_local_surface")}
    t0 = sm.params.window_time  # solver time: bed.window_start in the bed scene's t_ref
    row = {"run": run_id, "shields_clear_channel": theta_set, **bed.study_row(run, t0, tables)}
    rows.append(row)
    profiles.append((f"theta_set {theta_set:g}", tables["mixture_local"], tables["eq16"]))
df = pd.DataFrame(rows).sort_values("theta").reset_index(drop=True)
mobile = df["q_p_over_q_f"] > bed.MOBILE_Q
fits = {q: bed.flow_rate_fits(df["theta"], df[q], mobile) for q in ("q_viscous", "q_p_over_q_f")}
write_csv(sm.output.csv, df)
print(df.to_string(index=False))
fit_df = pd.DataFrame([{"flow_rate": q, **f} for q, f in fits.items()])
print(fit_df.to_string(index=False))
write_html(sm.output.html, "Mobile bed: flow rate against the Shields number", [
    (None, df.drop(columns=["run"]),
     "Means over the window t >= bed.window_start (solver units; theta is the bed's Shields "
     "number from the clear fluid's laminar stress, q_p/q_f the particle over the fluid flow rate, "
     "h_f the clear fluid's height, h_m the mobile layer, gap_* the largest gaps of the mixture "
     "balance in sigma_ref: Eq. 16 in the paper's form, and locally closed)."),
    ("Fits over the runs with q_p/q_f > 1e-4", fit_df,
     "exponent: q = a theta^n; threshold: q = A (theta - theta_c)^3, for the viscous-scaled "
     "particle flow rate q_v = q_p mu / ((rho_p - rho_f) g D^3) and for q_p/q_f. References: n = 3 "
     "above the threshold (Aussillous et al. 2013, Kidanemariam & Uhlmann 2014); 1.75 +- 0.25 for "
     "the Einstein number against theta - theta_c (Lobkovsky et al. 2008)."),
])
plots.bed_flow_rate(df, fits, bed.AUSSILLOUS_B17, sm.output.plot)
plots.bed_budgets(profiles, sm.output.budgets)

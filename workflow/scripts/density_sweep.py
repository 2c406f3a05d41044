"""Density sweep at fixed |g|: the particle's end state against rho_p/rho_f, and its histories."""
import json
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
from _common import log_to, write_csv, write_html  # noqa: E402

import h5py  # noqa: E402
import pandas as pd  # noqa: E402

from rollsphere import studies  # noqa: E402
from rollsphere.plots import studies as plots  # noqa: E402

sm = snakemake  # noqa: F821
log_to(sm)
names = list(studies.CONVERGENCE_QUANTITIES)
rows, hist = [], {}
for run, rho, spath, hpath in zip(sm.params.runs, sm.params.density_ratios, sm.input.summaries,
                                  sm.input.h5):
    with open(spath) as fh:
        s = json.load(fh)
    with h5py.File(hpath, "r") as f:
        p = f["particles"]
        d = float(p.attrs["diameter"][0])
        t = p["time"][...] / s["reference"]["t_ref"]
        hist[rho] = pd.DataFrame({"t_over_tref": t, "u_p": p["velocity"][:, 0, 0],
                                  "omega_p": p["angular_velocity"][:, 0, 2],
                                  "y_p_over_dp": p["position"][:, 0, 1] / d})
    q = studies.run_quantities(s, names)
    u_ref = s["reference"]["u_ref"]
    # rolling_ratio = -omega_z R_p / u_p (bottom wall) and u_slip from summary.json's rolling state
    rows.append({"density_ratio": rho, "run": run, "steps": s["steps"],
                 "wall_time_s": s["wall_time_s"], **q, "u_p_over_uref": q["u_p"] / u_ref,
                 "y_p_over_dp": hist[rho]["y_p_over_dp"].iloc[-1]})
df = pd.DataFrame(rows).sort_values("density_ratio").reset_index(drop=True)
write_csv(sm.output.csv, df)
print(df.to_string(index=False))
write_html(sm.output.html, "Density sweep (|g| fixed)", [
    (None, df.drop(columns=["run"]),
     "End state at t<sub>end</sub>, solver units (rho<sub>f</sub> = L<sub>y</sub> = u<sub>ref</sub> = 1). "
     "rolling_ratio = -omega<sub>z</sub> D<sub>p</sub> / (2 u<sub>p</sub>): 1 for rolling without "
     "slip, 0 for sliding without rotation; u_slip = u<sub>p</sub> + omega<sub>z</sub> D<sub>p</sub>/2, the slip of the "
     "contact point on the bottom wall. y_p_over_dp: height of the centre (0.5: touching the wall).")])

plots.density_sweep(df, sm.output.plot)
plots.density_history(hist, sm.output.history)

"""Measured against published values of every validation scene (rollsphere.studies.validation_rows;
the quantity convention is that of rollsphere.studies.measured_value, documented in
config/README.md). A quantity is looked up in the run's summary.json, in the quantities measured
from its run.h5 (rollsphere.measures: e_0.1D, e_contact, rebound_height_over_D, peak_time_over_tref,
gap_over_D_at_0.5tref, slip_velocity, ...), plus `blow_up` (1 when the run ended with exit status 3)
and `exit_status`; anything else is "not measured"."""
import json
import sys

sys.path.insert(0, snakemake.scriptdir)  # noqa: F821
from _common import log_to, write_csv, write_html  # noqa: E402

import pandas as pd  # noqa: E402

from rollsphere import studies  # noqa: E402
from rollsphere.scene import read_scene_file  # noqa: E402

sm = snakemake  # noqa: F821
log_to(sm)
COLUMNS = ["scene", "quantity", "published", "measured", "deviation", "tolerance", "relative",
           "status", "source", "note"]
rows = []
for name, scene, opath in zip(sm.params.names, sm.input.scenes, sm.input.outcomes):
    entries = read_scene_file(scene).get("validation") or []
    with open(opath) as fh:
        outcome = json.load(fh)
    summary = dict(outcome["summary"] or {}, **outcome.get("measures", {}),
                   blow_up=outcome["blow_up"], exit_status=outcome["exit_status"])
    if not entries:
        rows.append({"scene": name, "status": "no validation values"})
    rows += studies.validation_rows(name, entries, summary)
df = pd.DataFrame(rows, columns=COLUMNS)
write_csv(sm.output.csv, df)
print(df.to_string(index=False))
counts = df["status"].value_counts().rename_axis("status").reset_index(name="entries")
note = ("deviation: |measured - published| / |published| when relative (the default), else "
        "|measured - published|; pass when it is at most the tolerance. A quantity is an expression "
        "of summary.json paths (particles.0.velocity.1 or particles[0].velocity_y), study quantities "
        "(u_p, omega_p, F_hx, F_cx, tau_bottom, tau_top, u_bulk), the run.h5 measures of "
        "rollsphere.measures (e_0.1D, e_contact, rebound_height_over_D, peak_time_over_tref, "
        "gap_over_D_at_0.5tref, slip_velocity), blow_up and exit_status: a term "
        "or a ratio, with abs(...) and -; or 'name = expression at ...'. Anything else is "
        "'not measured'.")
write_html(sm.output.html, "Validation: measured against published values", [
    ("Summary", counts, None if len(df) else "No validation scenes."), ("Every value", df, note)])

"""The budgets file: DIR/budgets.h5 (one group per table) and DIR/budget_<table>.csv."""
from __future__ import annotations

from pathlib import Path

import h5py
import pandas as pd

from .atomic import atomic_outputs, hdf5_output
from .provenance import provenance, write_provenance_attrs

BUDGETS_FORMAT = "rollsphere-budgets-2"  # 2: the locally closed mixture balance


def write_budgets(run_dir, tables: dict, scene: dict | None = None, wall_time_s: float | None = None):
    """DIR/budgets.h5 (one group per table) and DIR/budget_<table>.csv, atomically."""
    run_dir = Path(run_dir)
    csvs = [run_dir / f"budget_{name}.csv" for name in tables]
    # all files or none; budgets.h5 (read_budgets' mark of complete budgets) last
    with atomic_outputs(csvs + [run_dir / "budgets.h5"]) as tmps:
        for tmp, df in zip(tmps, tables.values()):
            df.to_csv(tmp, index=False, float_format="%.17g")
        with hdf5_output(tmps[-1]) as f:
            f.attrs["format"] = BUDGETS_FORMAT
            f.attrs["units"] = "stresses in units of sigma_ref; y in solver units"
            for name, df in tables.items():
                grp = f.create_group(name)
                for col in df.columns:
                    grp.create_dataset(col, data=df[col].to_numpy())
            if scene is not None:
                write_provenance_attrs(f, provenance(scene, 1, wall_time_s))


def read_budgets(run_dir) -> dict | None:
    """The tables of DIR/budgets.h5, or None when it is missing or older than DIR/run.h5."""
    run_dir = Path(run_dir)
    path, run = run_dir / "budgets.h5", run_dir / "run.h5"
    if not path.exists() or (run.exists() and path.stat().st_mtime < run.stat().st_mtime):
        return None
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("format") != BUDGETS_FORMAT:
                return None
            return {name: pd.DataFrame({col: grp[col][()] for col in grp}) for name, grp in f.items()}
    except OSError:
        return None

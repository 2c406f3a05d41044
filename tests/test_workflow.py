"""The Snakemake pipeline (issue 6): the quick config end to end in a copy of the workflow (results
never land in the checkout), its figures and tables, up-to-date detection, selective reruns,
config validation, the default config's dry run and the linter."""
import json
import math
import os
import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import yaml

from workflow_support import QUICK, ROOT, copy_workflow, job_counts, runtime_only_env, snakemake


def test_runtime_only_guard_refuses_the_test_extra_and_allows_the_runtime():
    """The guard the workflow tests run under: pytest (the test extra) cannot be imported,
    every runtime dependency, the report's pygments included, can."""
    code = ("import importlib, sys\n"
            "for m in sys.argv[1:]:\n"
            "    try:\n        importlib.import_module(m); print(m, 'ok')\n"
            "    except ModuleNotFoundError: print(m, 'refused')\n")
    mods = ["pytest", "numpy", "numba", "scipy", "h5py", "pandas", "matplotlib", "snakemake",
            "yaml", "jsonschema", "tqdm", "pygments", "rollsphere.cli"]
    res = subprocess.run([sys.executable, "-c", code, *mods], capture_output=True, text=True,
                         env=runtime_only_env(), timeout=120)
    out = dict(line.split() for line in res.stdout.splitlines())
    assert out.pop("pytest") == "refused", res.stdout + res.stderr
    assert set(out.values()) == {"ok"}, out


@pytest.mark.slow
def test_quick_study_runs_end_to_end_and_writes_the_report(quick):
    work, res = quick
    print(f"quick study: {res.elapsed:.0f} s")  # a measure, not a test: the machine may be shared
    assert "report: results/quick/report.html" in res.text
    assert (work / QUICK / "runs").is_dir()  # in the copy, not in the checkout


@pytest.mark.slow
def test_quick_figures_exist(quick):
    work, _ = quick
    cfg = yaml.safe_load((work / "config/quick.yaml").read_text())
    cpd = cfg["paper"]["cells_per_diameter"]
    paper = work / QUICK / "figures" / "paper" / f"cpd{cpd:g}_cfl0.5_rho2.1"
    figures = [paper / f"{n}.png" for n in ("fig1b", "fig3a", "fig3b", "fig3c", "fig3d", "fig4",
                                            "fig4_local", "fig4_gap_parts")]
    figures += [work / QUICK / "figures" / f"{n}.png" for n in (
        "convergence_space", "convergence_time", "runtime_error", "density_sweep",
        "density_history", "stability_map")]
    for png in figures:
        assert png.is_file(), png
        data = png.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000, png
    assert (paper / "fig4.pdf").is_file()


# The quantities of the quick study that have an order to expect, with the order and the range
# the test accepts (3 x the distance of the measured order from the expected one):
# - space: the top-wall stress, far from the particle, converges as the channel solver does, at
#   second order (measured 2.12 through 8, 10, 12 cells per diameter);
# - time: none at present. Without the tangential lubrication the hydrodynamic force at t = 0.1
#   t_ref was dominated by the impulsive start, whose force ~ t^(-1/2) integrated with equal steps has
#   an error ~ dt^(1/2) (docs/ibm_time_accuracy.md §1; measured 0.60). With F_lt on (issue 13) the
#   sphere's start is damped by the film and the measured orders are 4.3 (F_hx) and 1.4 (F_hx_film):
#   no longer the start singularity, and not yet an order to expect; F_hx is still checked to
#   converge monotonically.
# The other quantities at 6-12 cells per diameter and t = 0.1 t_ref are not in their asymptotic
# range (the particle's oscillate between levels; the top-wall stress in time changes by 2e-5 per
# halving, at the level of the start-up error): only their kind is checked.
EXPECTED_ORDERS = {"space": {"tau_top": (2.0, 1.64, 2.36)}, "time": {}}
MONOTONE = {"space": ["tau_top"], "time": ["F_hx"]}


@pytest.mark.slow
def test_quick_convergence_tables_are_sane(quick):
    work, _ = quick
    quantities = yaml.safe_load((work / "config/config.yaml").read_text())["convergence"]["quantities"]
    assert {"u_slip", "rolling_ratio"} <= set(quantities)  # the rolling state is in the tables
    kinds = {"monotone", "oscillatory", "divergent", "exact", "degenerate"}
    for sweep, n_levels in (("space", 4), ("time", 3)):
        levels = pd.read_csv(work / QUICK / "tables" / f"convergence_{sweep}.csv")
        orders = pd.read_csv(work / QUICK / "tables" / f"convergence_{sweep}_orders.csv")
        assert len(levels) == n_levels
        assert list(orders["quantity"]) == quantities
        assert set(orders["kind"]) <= kinds
        for q in quantities:
            assert levels[q].map(math.isfinite).all(), (sweep, q)
            assert levels[f"{q}_rel_error"].map(math.isfinite).all(), (sweep, q)
        assert orders["reference"].map(math.isfinite).all()
        monotone = orders[orders["kind"] == "monotone"]
        assert monotone["order"].map(lambda p: math.isfinite(p) and p > 0).all()
        by_q = orders.set_index("quantity")
        for q in MONOTONE[sweep]:
            assert by_q.loc[q]["kind"] == "monotone", (sweep, q, by_q.loc[q]["kind"])
        for q, (_, lo, hi) in EXPECTED_ORDERS[sweep].items():
            row = by_q.loc[q]
            assert row["kind"] == "monotone", (sweep, q, row["kind"])
            assert lo < row["order"] < hi, (sweep, q, row["order"])
            # monotone: the differences between successive levels keep their sign and shrink
            d = levels.sort_values("h_over_dp" if sweep == "space" else "cfl", ascending=False)[q].diff().dropna()
            assert (d > 0).all() or (d < 0).all(), (sweep, q, d.tolist())
            assert d.abs().is_monotonic_decreasing, (sweep, q, d.tolist())
        assert (levels["cost_s"] > 0).all() and (levels["steps"] > 0).all()
        assert (levels["jit_s"] >= 0).all()
        html = (work / QUICK / "tables" / f"convergence_{sweep}.html").read_text()
        assert "Observed order" in html and "<table>" in html
        # the sentence naming the non-monotone quantities, in the table and in the report
        sentence = (work / QUICK / "tables" / f"convergence_{sweep}_monotone.txt").read_text().strip()
        bad = orders[orders["kind"].isin(["oscillatory", "divergent", "degenerate"])]
        assert sentence.startswith(f"Sweep {sweep}: ")
        if len(bad):
            assert f"{len(bad)} of {len(quantities)} quantities do not converge monotonically" in sentence
            assert sentence.endswith(", ".join(f"{q} ({k})" for q, k in zip(bad["quantity"], bad["kind"])) + ".")
        else:
            assert "every quantity converges monotonically" in sentence
        assert sentence in html
        assert sentence in (work / QUICK / "report.html").read_text(errors="replace"), sweep
    time_levels = pd.read_csv(work / QUICK / "tables" / "convergence_time.csv")
    assert sorted(time_levels["cfl"]) == [0.125, 0.25, 0.5]
    # a smaller CFL takes more steps
    assert time_levels.sort_values("cfl")["steps"].is_monotonic_decreasing


@pytest.mark.slow
def test_quick_summaries_hold_the_rolling_state(quick):
    """Every run's summary.json has the rolling state of its sphere (README "Output files")."""
    work, _ = quick
    summaries = sorted((work / QUICK / "runs").glob("*/*/summary.json"))
    assert len(summaries) >= 8
    for path in summaries:
        r = json.loads(path.read_text())["particles"][0]["rolling"]
        assert {"slip_velocity", "rolling_ratio", "force_ratio_tangential_normal", "contact",
                "contact_fraction", "sliding_fraction", "rolling_since"} <= set(r), path
        assert r["wall"] == "bottom" and r["contact"] in ("none", "stick", "slide"), path
        assert math.isfinite(r["slip_velocity"][0]) and math.isfinite(r["rolling_ratio"]), path
    dens = pd.read_csv(work / QUICK / "tables" / "density_sweep.csv")
    assert dens[["u_slip", "rolling_ratio"]].map(math.isfinite).all().all()


@pytest.mark.slow
def test_quick_bed_study_gaps_are_the_budget_tables_in_sigma_ref(quick):
    """The bed study's gaps are the largest of the runs' budget tables, which are in sigma_ref
    already (analysis.budgets), and the closed balance's total stress falls by 2 sigma_ref per
    channel height in the clear fluid (the Poiseuille slope f_x ly / sigma_ref = 2): a second
    division by sigma_ref (the session-9 bug) fails both."""
    work, _ = quick
    table = pd.read_csv(work / QUICK / "tables" / "bed_flow_rate.csv")
    assert len(table) >= 2
    for _, row in table.iterrows():
        run = work / QUICK / "runs" / row["run"]
        surface = pd.read_csv(run / "budget_mixture_local_surface.csv")
        assert row["gap_closed_surface"] == pytest.approx(surface["gap"].abs().max(), rel=1e-12)
        closed = pd.read_csv(run / "budget_mixture_local.csv")
        top = closed[closed["y_over_ly"] > 0.8]
        slope = np.polyfit(top["y_over_ly"], top["total"], 1)[0]
        assert slope == pytest.approx(-2.0, rel=0.05), (row["run"], slope)


@pytest.mark.slow
def test_quick_runtime_error_density_and_budgets(quick):
    work, _ = quick
    tables = work / QUICK / "tables"
    rt = pd.read_csv(tables / "runtime_error.csv")
    assert len(rt) == 4 + 3 - 1  # the shared run counted once
    for q in ("u_p", "tau_bottom"):
        finite = rt[f"{q}_rel_error"].map(math.isfinite)
        assert finite.all()
        assert rt.loc[rt[f"{q}_pareto"], "cost_s"].size >= 1
        # the cheapest run is always on the front, and the table is ordered by cost
        assert bool(rt.sort_values("cost_s")[f"{q}_pareto"].iloc[0])
    assert rt["cost_s"].is_monotonic_increasing
    dens = pd.read_csv(tables / "density_sweep.csv")
    assert sorted(dens["density_ratio"]) == [1.5, 2.1, 8.0]
    assert dens[["u_p", "omega_p", "F_hx", "F_cx", "rolling_ratio"]].map(math.isfinite).all().all()
    res = pd.read_csv(tables / "budget_residuals.csv")
    assert len(res) == len(set(res["run"])) >= 8
    # the step-integrated balances close to round-off, in units of sigma_ref
    assert (res["eq10_step.residual"] < 1e-10).all()
    assert (res["eq15_step.residual"] < 1e-10).all()
    assert (res["momentum.total_residual"] < 1e-10).all()
    bench = pd.read_csv(tables / "benchmarks_per_rule.csv").set_index("rule")
    assert bench.loc["simulate", "jobs"] == len(res)
    assert (bench["total_s"] > 0).all()


@pytest.mark.slow
def test_quick_stability_map(quick):
    work, _ = quick
    df = pd.read_csv(work / QUICK / "tables" / "stability.csv", keep_default_na=False)
    cfg = yaml.safe_load((work / "config/quick.yaml").read_text())["stability"]
    assert len(df) == 2 * len(cfg["cfl"]) * len(cfg["density_ratios"])
    assert set(df["status"]) <= {"stable", "unstable"}
    assert set(df["inner_fluid"]) == {"integrated", "rigid"}
    # Uhlmann's rigid inner fluid cannot carry a sphere lighter than the fluid
    light = df[(df["inner_fluid"] == "rigid") & (df["density_ratio"] == 0.3)]
    assert (light["status"] == "unstable").all()
    assert (df.loc[df["status"] == "stable", "steps"] == cfg["steps"]).all()
    assert (df.loc[df["status"] == "unstable", "message"].str.len() > 0).all()


@pytest.mark.slow
def test_quick_report_holds_every_figure_and_table(quick):
    work, _ = quick
    report = work / QUICK / "report.html"
    assert report.is_file() and report.stat().st_size > 100_000
    text = report.read_text(errors="replace")
    for name in ("fig1b.png", "fig3a.png", "fig3b.png", "fig3c.png", "fig3d.png", "fig4.png",
                 "fig4_local.png", "fig4_gap_parts.png", "convergence_space.html", "convergence_time.html", "convergence_space.png",
                 "convergence_time.png", "runtime_error.html", "runtime_error.png",
                 "density_sweep.html", "density_sweep.png", "density_history.png",
                 "stability.html", "stability_map.png", "budget_residuals.html",
                 "benchmarks.html"):
        assert name in text, name


@pytest.mark.slow
def test_quick_second_run_does_nothing_and_a_changed_resolution_reruns_only_its_dependants(quick):
    work, _ = quick
    again = snakemake(work, "-c2", "--configfile", "config/quick.yaml")
    assert again.returncode == 0, again.text[-3000:]
    assert "Nothing to be done" in again.text
    cfg = yaml.safe_load((work / "config/quick.yaml").read_text())
    levels = cfg["sweeps"]["space"]["levels"]
    (work / "changed.yaml").write_text(yaml.safe_dump(
        {"sweeps": {"space": {"levels": levels[:-1] + [levels[-1] + 2]}}}))
    dry = snakemake(work, "-n", "--configfile", "config/quick.yaml", "changed.yaml")
    assert dry.returncode == 0, dry.text[-3000:]
    counts = job_counts(dry.text)
    assert counts == {"simulate": 1, "budgets": 1, "convergence": 1, "runtime_error": 1,
                      "budget_residuals": 1, "benchmarks": 1, "all": 1}, counts
    assert f"cpd{levels[-1] + 2:g}_cfl0.5" in dry.text


def test_invalid_config_fails_at_once_naming_the_key(tmp_path):
    work = copy_workflow(tmp_path / "wf")
    cases = {
        "bad_type.yaml": ({"sweeps": {"space": {"levels": [12, "sixteen", 24]}}},
                          "sweeps.space.levels.1"),
        "unknown.yaml": ({"stability": {"stepz": 5}}, "stepz"),
        "range.yaml": ({"sweeps": {"time": {"levels": [0.5, 0.25, 3.0]}}}, "sweeps.time.levels.2"),
        "short.yaml": ({"sweeps": {"time": {"levels": [0.5, 0.25]}}}, "sweeps.time.levels"),
        "scene.yaml": ({"paper": {"scene": "config/scenes/nope.yaml"}}, "paper.scene"),
    }
    for name, (cfg, key) in cases.items():
        (work / name).write_text(yaml.safe_dump(cfg))
        res = snakemake(work, "-n", "--configfile", name, timeout=120)
        assert res.returncode != 0, name
        assert "invalid workflow config" in res.text and key in res.text, (name, res.text[-2000:])
        assert res.elapsed < 60
        assert not (work / "results").exists()


def test_default_config_dry_run_and_lint_are_clean(tmp_path):
    work = copy_workflow(tmp_path / "wf")
    dry = snakemake(work, "-n", timeout=120)
    assert dry.returncode == 0, dry.text[-3000:]
    counts = job_counts(dry.text)
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    params = ("cells_per_diameter", "cfl", "density_ratio")
    runs = set()
    for sweep in cfg["sweeps"].values():
        point = {p: sweep.get("at", {}).get(p, cfg["paper"][p]) for p in params}
        runs |= {tuple(dict(point, **{sweep["vary"]: v})[p] for p in params) for v in sweep["levels"]}
    assert counts["simulate"] == counts["budgets"] == len(runs)
    assert counts["stability_cases"] == 2 and counts["figures"] == 1 and counts["all"] == 1
    assert not (work / "results").exists()
    lint = snakemake(work, "--lint", timeout=120)
    assert lint.returncode == 0 and "Congratulations" in lint.text, lint.text[-3000:]


def test_threads_at_raises_the_threads_of_its_level_only(tmp_path):
    """config sweeps.space.threads_at {48: 2}: the 48-cells-per-diameter run is one two-thread
    job, the other levels use `threads` (1); snakemake caps it at --cores."""
    work = copy_workflow(tmp_path / "wf")
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    assert 48 in cfg["sweeps"]["space"]["levels"] and cfg["sweeps"]["space"]["threads_at"] == {48: 2}
    runs = [f"results/runs/paper/cpd{c}_cfl0.5_rho2.1/summary.json" for c in (32, 48)]

    def threads(cores):
        dry = snakemake(work, "-n", "-p", f"-c{cores}", *runs, timeout=120)
        assert dry.returncode == 0, dry.text[-3000:]
        cmds = [line for line in dry.text.splitlines() if "rollsphere run " in line]
        return {int(re.search(r"cells_per_diameter=(\d+)", c).group(1)):
                int(re.search(r"--threads (\d+)", c).group(1)) for c in cmds}

    assert threads(2) == {32: 1, 48: 2}
    assert threads(1) == {32: 1, 48: 1}


def test_parsing_the_workflow_imports_no_matplotlib(tmp_path):
    """Snakemake parses the workflow (every rule file, the run table) without matplotlib: the
    figures are drawn in the jobs (rollsphere.plots.paper, rollsphere.plots.studies)."""
    work = copy_workflow(tmp_path / "wf")
    code = ("import sys\nfrom snakemake.cli import main\n"
            "try:\n    main(sys.argv[1:])\nexcept SystemExit as exc:\n    status = exc.code\n"
            "print('matplotlib imported:', 'matplotlib' in sys.modules)\nsys.exit(status)\n")
    res = subprocess.run([sys.executable, "-c", code, "-n"], cwd=work, capture_output=True,
                         text=True, timeout=120, env=runtime_only_env())
    text = res.stdout + res.stderr
    assert res.returncode == 0, text[-3000:]
    assert "This was a dry-run" in text and "matplotlib imported: False" in text, text[-3000:]


# a study whose runs have no particles: the paper scene emptied by paper.overrides, tiny and short
PARTICLE_FREE = {
    "paper": {"cells_per_diameter": 8, "overrides": [
        "particles=[]", "domain={size: [1.0, 1.0, 1.0]}", "grid={cells: [4, 8, 4]}",
        "gravity={vector: [0.0, 0.0, 0.0]}", "time={t_end: 0.05, dt: 0.01}",
        "output={checkpoint_every: 0}"]},
    "sweeps": {"space": None, "time": None, "density": None},
}


def test_runs_without_particles_have_only_the_fluid_budget_tables(tmp_path):
    """The budgets of a particle-free run declare only Eq. 10's tables (no Eq. 15 and 16 to miss),
    its figures no 3b and 4, and the residual table takes the run as it is; the sweeps set to null
    in a variant are dropped (the paper run alone)."""
    work = copy_workflow(tmp_path / "wf")
    (work / "fluid.yaml").write_text(yaml.safe_dump(PARTICLE_FREE))
    dry = snakemake(work, "-n", "--configfile", "fluid.yaml", timeout=120)
    assert dry.returncode == 0, dry.text[-3000:]
    counts = job_counts(dry.text)
    assert counts["budgets_fluid_only"] == counts["simulate"] == counts["figures_fluid_only"] == 1
    assert not {"budgets", "figures", "convergence", "density_sweep", "runtime_error"} & set(counts)
    assert "fig4.png" not in dry.text and "fig3d.png" in dry.text
    res = snakemake(work, "results/tables/budget_residuals.csv", "-c2", "--configfile", "fluid.yaml",
                    timeout=300)
    assert res.returncode == 0, res.text[-3000:]
    run = work / "results" / "runs" / "paper" / "cpd8_cfl0.5_rho2.1"
    assert sorted(p.name for p in run.glob("budget_*.csv")) == ["budget_eq10_instantaneous.csv",
                                                               "budget_eq10_step.csv"]
    table = pd.read_csv(work / "results" / "tables" / "budget_residuals.csv")
    assert len(table) == 1 and not any(c.startswith(("eq15", "eq16")) for c in table.columns)
    assert (table["eq10_step.residual"] < 1e-10).all()


def test_validation_target_dry_run(tmp_path):
    work = copy_workflow(tmp_path / "wf")
    dry = snakemake(work, "validation", "-n", timeout=120)
    assert dry.returncode == 0, dry.text[-3000:]
    n_scenes = len(list((work / "config" / "scenes" / "validation").glob("*.yaml")))
    counts = job_counts(dry.text)
    assert counts.get("validation_run", 0) == n_scenes and counts["validation_table"] == 1


TINY = {"domain": {"size": [1.0, 1.0, 1.0]}, "grid": {"cells": [4, 8, 4]}, "driving": {"re_ref": 10},
        "time": {"t_end": 0.05, "dt": 0.01}}


def test_validation_table_on_tiny_scenes(tmp_path):
    """Measured against published values, a blow-up recorded (not a failure), free-text quantities
    reported as not measured."""
    work = copy_workflow(tmp_path / "wf")
    vdir = work / "tiny_validation"
    vdir.mkdir()
    calm = dict(TINY, name="calm", validation=[
        {"quantity": "bulk_velocity", "value": 1.0, "tolerance": 0.05, "source": "laminar"},
        {"quantity": "u_bulk", "value": 2.0, "tolerance": 0.01, "source": "wrong on purpose"},
        {"quantity": "rebound height over D", "value": 0.3, "source": "not a summary value"},
        {"quantity": "blow_up = 1 if the run ends with status 3", "value": 0, "tolerance": 0,
         "relative": False, "source": "stable"}])
    # from rest, the start-up flow passes the bound (a laminar start beyond it is bad input, exit 2)
    wild = dict(TINY, name="wild", initial={"flow": "rest"}, time={"t_end": 2.0, "dt": 0.05},
                limits={"max_velocity": 0.5}, validation=[
        {"quantity": "blow_up", "value": 1, "tolerance": 0, "relative": False, "source": "bound"}])
    for scene in (calm, wild):
        (vdir / f"{scene['name']}.yaml").write_text(yaml.safe_dump(scene))
    (work / "tiny.yaml").write_text(yaml.safe_dump({"validation": {"scenes": "tiny_validation"}}))
    res = snakemake(work, "validation", "-c2", "--configfile", "tiny.yaml", timeout=300)
    assert res.returncode == 0, res.text[-3000:]
    df = pd.read_csv(work / "results" / "tables" / "validation.csv", keep_default_na=False)
    assert list(df["status"]) == ["pass", "fail", "not measured", "pass", "pass"]
    assert list(df["scene"]) == ["calm"] * 4 + ["wild"]
    outcome = json.loads((work / "results" / "validation" / "wild" / "outcome.json").read_text())
    assert outcome["exit_status"] == 3 and "blow-up" in outcome["message"]
    assert (work / "results" / "tables" / "validation.html").is_file()


def test_slurm_profile_loads(tmp_path):
    work = copy_workflow(tmp_path / "wf")
    dry = snakemake(work, "--workflow-profile", "workflow/profiles/slurm", "-n", timeout=120)
    assert dry.returncode == 0, dry.text[-3000:]
    prof = yaml.safe_load((ROOT / "workflow/profiles/slurm/config.yaml").read_text())
    assert {"budgets", "stability_cases"} <= set(prof["set-resources"])
    # the runs' time and memory are the simulate rule's own, per run (a bed run asks for more):
    # the profile must not override them, and the paper runs still ask for 120 min and 8000 MB
    assert "simulate" not in prof["set-resources"] and "simulate" not in prof["set-threads"]
    assert any("mem_mb=8000" in line and "runtime=120" in line for line in dry.text.splitlines())
    assert json.dumps(prof)  # plain data


# last of the quick tests: it makes the quick study's report fail
@pytest.mark.slow
def test_a_failed_report_fails_the_main_job(quick):
    """The report is part of the main job: when `snakemake --report` fails, so does the run
    (here the report's pygments is refused, as on a machine without it)."""
    work, _ = quick
    (work / QUICK / "report.html").unlink()
    env = runtime_only_env()
    env["PYTHONPATH"] = os.pathsep.join([str(work / "no_pygments"), env["PYTHONPATH"]])
    (work / "no_pygments").mkdir(exist_ok=True)
    (work / "no_pygments" / "pygments.py").write_text("raise ImportError('no pygments here')\n")
    res = subprocess.run([sys.executable, "-m", "snakemake", "-c2", "--configfile",
                          "config/quick.yaml", "--forcerun", "benchmarks"], cwd=work,
                         capture_output=True, text=True, env=env, timeout=600)
    text = res.stdout + res.stderr
    assert res.returncode != 0, text[-3000:]
    assert "report: `snakemake --report` failed" in text, text[-3000:]
    assert not (work / QUICK / "report.html").exists()

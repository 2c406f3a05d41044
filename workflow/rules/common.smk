# Configuration (validated against workflow/schemas/config.schema.yaml) and the table of runs.
#
# A run is one scene with one set of overrides. Its id names the scene file and the swept
# parameters, e.g. "paper/cpd24_cfl0.5_rho2.1" (results/runs/paper/cpd24_cfl0.5_rho2.1/), so a
# parameter set shared by two sweeps (the 24-cpd run of the resolution and of the CFL sweep, the
# 16-cpd run of the resolution and of the density sweep) is run once. The sweeps are the entries
# of config `sweeps` (each varies one parameter of the paper run over its levels); their runs,
# rules' jobs and targets all come from SWEEPS below. Validation scenes are run by the validation
# rules (results/validation/<file stem>/), which tolerate blow-ups.
import os
import re
import shlex
from functools import lru_cache
from pathlib import Path

import jsonschema
from snakemake.exceptions import WorkflowError
from snakemake.utils import validate


def _config_error(exc):
    """The jsonschema error inside a failed validate(), as 'config key.path: message'."""
    seen, stack = set(), [exc]
    while stack:
        e = stack.pop()
        if id(e) in seen or e is None:
            continue
        seen.add(id(e))
        if isinstance(e, jsonschema.ValidationError):
            best = jsonschema.exceptions.best_match([e]) or e
            path = ".".join(str(p) for p in best.absolute_path) or "(top level)"
            return f"invalid workflow config: key '{path}': {best.message}"
        stack.extend(a for a in getattr(e, "args", ()) if isinstance(a, BaseException))
        stack.extend([e.__cause__, e.__context__])
    return f"invalid workflow config: {exc}"


# the keys of the sweeps before config `sweeps` (one line naming the key, like every config error)
for _old, _new in (("space", "sweeps.space.levels"), ("time", "sweeps.time.levels, sweeps.time.at"),
                   ("density", "sweeps.density.levels, sweeps.density.at")):
    if _old in config:
        raise WorkflowError(f"invalid workflow config: key '{_old}': moved to {_new} (config/README.md)")

try:
    validate(config, "../schemas/config.schema.yaml", set_default=True)
except Exception as exc:  # noqa: BLE001 - re-raised with the key named
    raise WorkflowError(_config_error(exc)) from None

for _key, _path in (("paper.scene", config["paper"]["scene"]),):
    if not os.path.isfile(_path):
        raise WorkflowError(f"invalid workflow config: key '{_key}': no scene file {_path!r}")

R = config["results"].rstrip("/")
PAPER = config["paper"]
SCENE_STEM = Path(PAPER["scene"]).stem


def fmt(x):
    """Numbers in run ids and --set values: 24, 0.5, 2.65."""
    return f"{float(x):g}"


# the sweeps of the study (a variant config drops one with `sweeps: {name: null}`)
SWEEP_CONFIG = {name: sweep for name, sweep in config["sweeps"].items() if sweep is not None}
# run id -> {"scene": path, "set": [key=value, ...], and the swept parameters}
RUNS = {}
# the parameters of a paper run a sweep can vary, with their names in the text of the report
PARAMETERS = {"cells_per_diameter": "D_p/h", "cfl": "CFL", "density_ratio": "rho_p/rho_f"}


def paper_run(cpd, cfl, rho):
    """The paper's case at D_p/h = cpd, CFL = cfl and rho_p/rho_f = rho (|g| fixed)."""
    rid = f"{SCENE_STEM}/cpd{fmt(cpd)}_cfl{fmt(cfl)}_rho{fmt(rho)}"
    RUNS.setdefault(rid, {
        "scene": PAPER["scene"],
        "set": [f"grid.cells_per_diameter={fmt(cpd)}", f"time.cfl={fmt(cfl)}",
                f"particles.0.density_ratio={fmt(rho)}",
                f"gravity.reference_density_ratio={fmt(PAPER['reference_density_ratio'])}"]
               + list(PAPER["overrides"]),
        "cells_per_diameter": float(cpd), "cfl": float(cfl), "density_ratio": float(rho),
    })
    return rid


def sweep_point(name):
    """The parameters a sweep does not vary: paper.*, overridden by the sweep's `at`."""
    sweep = SWEEP_CONFIG[name]
    if sweep["vary"] in sweep["at"]:
        raise WorkflowError(f"invalid workflow config: key 'sweeps.{name}.at.{sweep['vary']}': "
                            f"the sweep varies {sweep['vary']}")
    return {p: sweep["at"].get(p, PAPER[p]) for p in PARAMETERS}


def sweep_runs_of(name):
    """The run ids of sweep `name`, one per level, in the order of its levels."""
    sweep, point = SWEEP_CONFIG[name], sweep_point(name)
    levels = [dict(point, **{sweep["vary"]: level}) for level in sweep["levels"]]
    return [paper_run(p["cells_per_diameter"], p["cfl"], p["density_ratio"]) for p in levels]


def sweep_text(name):
    """'D_p/h = 12, 16, 24, 32 at CFL 0.5, rho_p/rho_f 2.1': the sweep, for the report."""
    sweep, point = SWEEP_CONFIG[name], sweep_point(name)
    fixed = ", ".join(f"{PARAMETERS[p]} {fmt(v)}" for p, v in point.items() if p != sweep["vary"])
    return (f"{PARAMETERS[sweep['vary']]} = {', '.join(fmt(v) for v in sweep['levels'])} at {fixed}. "
            + sweep["caption"]).strip()


PAPER_RUN = paper_run(PAPER["cells_per_diameter"], PAPER["cfl"], PAPER["density_ratio"])
SWEEPS = {name: sweep_runs_of(name) for name in SWEEP_CONFIG}
# run id -> threads of its simulation job where a sweep's `threads_at` names its level (the most
# any sweep asks for a shared run); every other run uses config `threads`
RUN_THREADS = {}
for _name, _sweep in SWEEP_CONFIG.items():
    for _level, _threads in _sweep["threads_at"].items():
        for _lv, _run in zip(_sweep["levels"], SWEEPS[_name]):
            if float(_lv) == float(_level):
                RUN_THREADS[_run] = max(RUN_THREADS.get(_run, 0), int(_threads))


def run_runtime(wildcards):
    """Minutes a run's job may take on a cluster: bed.runtime_minutes for the bed's, else 120."""
    return int(BED["runtime_minutes"]) if wildcards.run in BED_RUNS else 120


def run_mem_mb(wildcards):
    """Memory of a run's job: 1.5 times the run's estimate (rollsphere.dynamics.memory) for the
    bed's, at least 2000 MB; 8000 MB for the others."""
    if wildcards.run not in BED_RUNS:
        return 8000
    from rollsphere.dynamics.memory import estimate
    from rollsphere.scene import load_scene

    spec = RUNS[wildcards.run]
    return max(2000, int(1.5 * estimate(load_scene(spec["scene"], spec["set"]))["total"] / 1e6))


def run_threads(wildcards):
    """Threads of a run's simulation job (config `threads`, or its sweep level's `threads_at`)."""
    return RUN_THREADS.get(wildcards.run, config["threads"])


# the bed study (config `bed`, issue 17): one run per Shields number of the clear channel
BED = config["bed"]
BED_STEM = Path(BED["scene"]).stem


BED_SIZE = [f"bed.count={BED['count']}", f"grid.cells_per_diameter={fmt(BED['cells_per_diameter'])}"]


@lru_cache(maxsize=None)
def bed_reference():
    """The bed scene as resolved with the study's overrides: its viscosity, re_ref, gravity, t_ref
    and clear-channel Shields number (bed.vary = driving keeps mu and g, hence Ga, at these)."""
    from rollsphere.scene import SceneError, load_scene

    try:
        sc = load_scene(BED["scene"], BED_SIZE + list(BED["overrides"]))
    except SceneError as exc:
        raise WorkflowError(f"invalid workflow config: key 'bed.scene': {exc}") from None
    ref, tm = sc["reference"], sc["time"]
    if "shields" not in ref:
        raise WorkflowError("invalid workflow config: key 'bed.scene': no clear-channel Shields "
                            "number (allowed: a bed scene with gravity and an x driving)")
    # the scene's times in solver units: bed.vary = driving gives them so (time.unit = solver),
    # since t_ref changes with the driving and the contacts' time step limit does not
    times = [f"time.dt_max={tm['dt_max']!r}"] if tm["dt_max"] is not None else []
    times += [f"time.startup={tm['startup']!r}", f"output.snapshots={sc['output']['snapshots']!r}"]
    return {"viscosity": sc["fluid"]["viscosity"], "re_ref": ref["re_ref"], "gravity": sc["gravity"],
            "t_ref": ref["t_ref"], "shields": ref["shields"], "times": times}


def bed_run(theta):
    """The bed scene at the clear channel's Shields number theta, with the study's size,
    resolution and length. bed.vary = driving: the driving (re_ref at the scene's viscosity)
    scaled by theta over the scene's Shields number, gravity kept (one Galileo number, as
    Aussillous et al. 2013), times in the scene's t_ref; bed.vary = gravity: gravity.shields =
    theta at the scene's driving (Ga changes with theta)."""
    rid = f"{BED_STEM}/shields{fmt(theta)}"
    if BED["vary"] == "driving":
        ref = bed_reference()
        g = ", ".join(repr(float(a)) for a in ref["gravity"])
        vary = [f"fluid.viscosity={ref['viscosity']!r}",
                f"driving.re_ref={ref['re_ref'] * theta / ref['shields']!r}",
                f"gravity={{vector: [{g}]}}", "time.unit=solver", *ref["times"],
                f"time.t_end={BED['t_end'] * ref['t_ref']!r}",
                f"budgets.average_from={BED['window_start'] * ref['t_ref']!r}"]
    else:
        vary = [f"gravity.shields={fmt(theta)}", f"time.t_end={fmt(BED['t_end'])}",
                f"budgets.average_from={fmt(BED['window_start'])}"]
    RUNS.setdefault(rid, {
        "scene": BED["scene"],
        "set": BED_SIZE + vary + list(BED["overrides"]),
        "shields": float(theta),
    })
    RUN_THREADS[rid] = int(BED["threads"])
    return rid


# the warm-up's bed: 16 grains on a 4 D x 4 D floor at 6 cells per diameter
BED_WARM_SETS = ["domain.size_in_diameters=[4,6,4]", "grid.cells_per_diameter=6", "bed.count=16",
                 "bed.diameter=0.16666666666666666", "bed.settle.loose_fraction=0.2"]
if BED["enabled"] and not os.path.isfile(BED["scene"]):
    raise WorkflowError(f"invalid workflow config: key 'bed.scene': no scene file {BED['scene']!r}")
if BED["enabled"] and not BED["window_start"] < BED["t_end"]:
    raise WorkflowError(f"invalid workflow config: key 'bed.window_start': {fmt(BED['window_start'])} "
                        f"is not before bed.t_end = {fmt(BED['t_end'])} (allowed: below it)")
BED_RUNS = [bed_run(theta) for theta in BED["shields"]] if BED["enabled"] else []

STUDY_RUNS = sorted({PAPER_RUN, *(r for runs in SWEEPS.values() for r in runs), *BED_RUNS})
# the sweeps of each study, in config order
CONVERGENCE_SWEEPS = [n for n, s in SWEEP_CONFIG.items() if s["study"] == "convergence"]
DENSITY_SWEEPS = [n for n, s in SWEEP_CONFIG.items() if s["study"] == "density"]


def convergence_axis(name):
    """'space' for a convergence sweep over D_p/h, 'time' for one over the CFL number."""
    return "space" if SWEEP_CONFIG[name]["vary"] == "cells_per_diameter" else "time"


# run time against error combines the first convergence sweep in space with the first in time
SPACE_SWEEP = next((n for n in CONVERGENCE_SWEEPS if convergence_axis(n) == "space"), None)
TIME_SWEEP = next((n for n in CONVERGENCE_SWEEPS if convergence_axis(n) == "time"), None)
# the run of the time sweep at the space sweep's CFL number (the run both share), if any
SHARED_RUN = None
if SPACE_SWEEP and TIME_SWEEP:
    _cfl = float(sweep_point(SPACE_SWEEP)["cfl"])
    SHARED_RUN = next((r for r in SWEEPS[TIME_SWEEP] if RUNS[r]["cfl"] == _cfl), None)


def one_of(names):
    """A wildcard constraint matching exactly these names (and nothing when there are none)."""
    return "|".join(re.escape(n) for n in names) or "(?!)"


@lru_cache(maxsize=None)
def _scene_has_particles(scene, sets):
    from rollsphere.scene import SceneError, load_scene

    try:
        resolved = load_scene(scene, list(sets))
        return bool(resolved["particles"]) or bool(resolved.get("bed"))
    except SceneError as exc:
        raise WorkflowError(f"invalid workflow config: {exc}") from None


def has_particles(run):
    """Whether the run's resolved scene has particles (only then are there Eqs. 15 and 16)."""
    return _scene_has_particles(RUNS[run]["scene"], tuple(RUNS[run]["set"]))


def runs_with_particles(particles):
    return [r for r in RUNS if has_particles(r) == particles]


def budget_tables(particles):
    return BUDGET_TABLES if particles else FLUID_BUDGET_TABLES


def run_budget_tables(run):
    return budget_tables(has_particles(run))


def budgets_rule(particles):
    return "budgets" if particles else "budgets_fluid_only"


def figures_rule(particles):
    return "figures" if particles else "figures_fluid_only"


VALIDATION_DIR = config["validation"]["scenes"].rstrip("/")
VALIDATION_SCENES = sorted(p.stem for p in Path(VALIDATION_DIR).glob("*.yaml"))
VALIDATION_OUTCOMES = [f"{R}/validation/{n}/outcome.json" for n in VALIDATION_SCENES]

STABILITY = config["stability"]


wildcard_constraints:
    run=r"[A-Za-z0-9_.+\-]+/[A-Za-z0-9_.+\-]+",
    sweep=one_of(SWEEP_CONFIG),
    inner="integrated|rigid",
    name=r"[A-Za-z0-9_.+\-]+",


def run_spec(wildcards):
    try:
        return RUNS[wildcards.run]
    except KeyError:
        known = ", ".join(sorted(RUNS))
        raise WorkflowError(f"unknown run {wildcards.run!r}; the runs of this config are: {known}") from None


def run_scene(wildcards):
    return run_spec(wildcards)["scene"]


def run_set_args(wildcards):
    return " ".join(f"--set {shlex.quote(s)}" for s in run_spec(wildcards)["set"])


def run_file(run, name):
    return f"{R}/runs/{run}/{name}"


def run_files(runs, name):
    return [run_file(r, name) for r in runs]


from rollsphere.analysis.tables import FLUID_TABLES as FLUID_BUDGET_TABLES  # noqa: E402 (one list of the tables)
from rollsphere.analysis.tables import TABLES as BUDGET_TABLES  # noqa: E402
from rollsphere.plots import figures_of as paper_figures  # noqa: E402 (one list of the figures; no matplotlib)


def study_targets():
    """The report's inputs: the default target's files."""
    out = [f"{R}/figures/{PAPER_RUN}/{f}.png" for f in paper_figures(run_budget_tables(PAPER_RUN))]
    for sweep in CONVERGENCE_SWEEPS:
        out += [f"{R}/tables/convergence_{sweep}.html", f"{R}/figures/convergence_{sweep}.png"]
    if SPACE_SWEEP and TIME_SWEEP:
        out += [f"{R}/tables/runtime_error.html", f"{R}/figures/runtime_error.png"]
    for sweep in DENSITY_SWEEPS:
        out += [f"{R}/tables/{sweep}_sweep.html", f"{R}/figures/{sweep}_sweep.png",
                f"{R}/figures/{sweep}_history.png"]
    out += [f"{R}/tables/stability.html", f"{R}/figures/stability_map.png",
            f"{R}/tables/budget_residuals.html", f"{R}/tables/benchmarks.html"]
    if config["validation"]["include_in_all"]:
        out.append(f"{R}/tables/validation.html")
    if BED_RUNS:
        out += [f"{R}/tables/bed_flow_rate.html", f"{R}/figures/bed_flow_rate.png",
                f"{R}/figures/bed_budgets.png"]
    return out


def benchmark_jobs():
    """(rule, job, benchmark file) of every job of the study, named where the files are made."""
    jobs = [("warm", "-", f"{R}/benchmarks/warm.tsv")]
    for r in STUDY_RUNS:
        jobs += [("simulate", r, f"{R}/benchmarks/simulate/{r}.tsv"),
                 (budgets_rule(has_particles(r)), r, f"{R}/benchmarks/budgets/{r}.tsv")]
    jobs.append((figures_rule(has_particles(PAPER_RUN)), PAPER_RUN, f"{R}/benchmarks/figures/{PAPER_RUN}.tsv"))
    jobs += [("convergence", s, f"{R}/benchmarks/convergence_{s}.tsv") for s in CONVERGENCE_SWEEPS]
    if SPACE_SWEEP and TIME_SWEEP:
        jobs.append(("runtime_error", "-", f"{R}/benchmarks/runtime_error.tsv"))
    jobs += [("density_sweep", s, f"{R}/benchmarks/{s}_sweep.tsv") for s in DENSITY_SWEEPS]
    jobs += [(n, "-", f"{R}/benchmarks/{n}.tsv") for n in ("budget_residuals", "stability_map")]
    jobs += [("stability_cases", i, f"{R}/benchmarks/stability/{i}.tsv") for i in STABILITY["inner_fluid"]]
    if BED_RUNS:
        jobs.append(("bed_study", "-", f"{R}/benchmarks/bed_study.tsv"))
    if config["validation"]["include_in_all"]:
        jobs += [("validation_run", n, f"{R}/benchmarks/validation/{n}.tsv") for n in VALIDATION_SCENES]
        jobs.append(("validation_table", "-", f"{R}/benchmarks/validation_table.tsv"))
    return jobs


def auto_report(workflow, config):
    """After a successful run that built the default target: print the per-rule run times (from
    the benchmark files) and write the report with `snakemake --report` (config report.auto)."""
    import subprocess
    import sys

    import yaml

    if not config["report"]["auto"]:
        return
    if not any(job.rule.name == "all" for job in workflow.dag.targetjobs):
        return
    per_rule = f"{R}/tables/benchmarks_per_rule.csv"
    if os.path.isfile(per_rule):
        import pandas as pd

        df = pd.read_csv(per_rule)
        print("\nper-rule run times from the benchmark files [s]", file=sys.stderr)
        print(df.to_string(index=False), file=sys.stderr)
    effective = f"{R}/config.effective.yaml"
    with open(effective, "w") as fh:
        yaml.safe_dump(dict(config), fh, sort_keys=False)
    log = f"{R}/logs/report.log"
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", os.path.abspath(workflow.main_snakefile),
           "--configfile", effective, "--nolock", "--report", config["report"]["file"]]
    with open(log, "w") as fh:
        res = subprocess.run(cmd, stdout=fh, stderr=subprocess.STDOUT)
    if res.returncode != 0:
        # the report is part of the main job: a failed report fails the run (exit status 1)
        tail = open(log).read().strip().splitlines()[-1:] or ["(empty log)"]
        print(f"report: `snakemake --report` failed (see {log}): {tail[0]}", file=sys.stderr)
        sys.exit(1)
    print(f"report: {config['report']['file']}", file=sys.stderr)

# The studies of docs/methods.md §9 on the runs: convergence in space and time, run time against error,
# the density sweep and the table of budget residuals. The science is in rollsphere.studies, the
# figures in rollsphere.plots.studies. One job per sweep of config `sweeps` (by its `study`).


rule convergence:
    localrule: True
    wildcard_constraints:
        sweep=one_of(CONVERGENCE_SWEEPS),
    input:
        summaries=lambda wildcards: run_files(SWEEPS[wildcards.sweep], "summary.json"),
    output:
        levels=f"{R}/tables/convergence_{{sweep}}.csv",
        orders=f"{R}/tables/convergence_{{sweep}}_orders.csv",
        # the sentence naming the non-monotone quantities (read by the table's caption)
        monotone=f"{R}/tables/convergence_{{sweep}}_monotone.txt",
        html=report(
            f"{R}/tables/convergence_{{sweep}}.html",
            caption="../report/convergence_table.rst",
            category="2 Convergence",
            labels={"sweep": "{sweep}", "kind": "table"},
        ),
        plot=report(
            f"{R}/figures/convergence_{{sweep}}.png",
            caption="../report/convergence_plot.rst",
            category="2 Convergence",
            labels={"sweep": "{sweep}", "kind": "figure"},
        ),
    params:
        runs=lambda wildcards: SWEEPS[wildcards.sweep],
        axis=lambda wildcards: convergence_axis(wildcards.sweep),
        description=lambda wildcards: sweep_text(wildcards.sweep),
        parameters=lambda wildcards: [
            {k: RUNS[r][k] for k in ("cells_per_diameter", "cfl", "density_ratio")}
            for r in SWEEPS[wildcards.sweep]
        ],
        quantities=config["convergence"]["quantities"],
    log:
        f"{R}/logs/convergence_{{sweep}}.log",
    benchmark:
        f"{R}/benchmarks/convergence_{{sweep}}.tsv"
    conda:
        "../envs/rollsphere.yaml"
    script:
        "../scripts/convergence.py"


rule runtime_error:
    localrule: True
    input:
        space=f"{R}/tables/convergence_{SPACE_SWEEP}.csv",
        space_orders=f"{R}/tables/convergence_{SPACE_SWEEP}_orders.csv",
        time=f"{R}/tables/convergence_{TIME_SWEEP}.csv",
        time_orders=f"{R}/tables/convergence_{TIME_SWEEP}_orders.csv",
    output:
        csv=f"{R}/tables/runtime_error.csv",
        html=report(
            f"{R}/tables/runtime_error.html",
            caption="../report/runtime_error_table.rst",
            category="3 Run time against error",
            labels={"kind": "table"},
        ),
        plot=report(
            f"{R}/figures/runtime_error.png",
            caption="../report/runtime_error_plot.rst",
            category="3 Run time against error",
            labels={"kind": "figure"},
        ),
    params:
        shared_run=SHARED_RUN or "",
        quantities=config["convergence"]["quantities"],
    log:
        f"{R}/logs/runtime_error.log",
    benchmark:
        f"{R}/benchmarks/runtime_error.tsv"
    conda:
        "../envs/rollsphere.yaml"
    script:
        "../scripts/runtime_error.py"


rule density_sweep:
    localrule: True
    wildcard_constraints:
        sweep=one_of(DENSITY_SWEEPS),
    input:
        summaries=lambda wildcards: run_files(SWEEPS[wildcards.sweep], "summary.json"),
        h5=lambda wildcards: run_files(SWEEPS[wildcards.sweep], "run.h5"),
    output:
        csv=f"{R}/tables/{{sweep}}_sweep.csv",
        html=report(
            f"{R}/tables/{{sweep}}_sweep.html",
            caption="../report/density_table.rst",
            category="4 Density sweep",
            labels={"sweep": "{sweep}", "kind": "table"},
        ),
        plot=report(
            f"{R}/figures/{{sweep}}_sweep.png",
            caption="../report/density_plot.rst",
            category="4 Density sweep",
            labels={"sweep": "{sweep}", "kind": "end state"},
        ),
        history=report(
            f"{R}/figures/{{sweep}}_history.png",
            caption="../report/density_history.rst",
            category="4 Density sweep",
            labels={"sweep": "{sweep}", "kind": "histories"},
        ),
    params:
        runs=lambda wildcards: SWEEPS[wildcards.sweep],
        density_ratios=lambda wildcards: [RUNS[r]["density_ratio"] for r in SWEEPS[wildcards.sweep]],
        description=lambda wildcards: sweep_text(wildcards.sweep),
    log:
        f"{R}/logs/{{sweep}}_sweep.log",
    benchmark:
        f"{R}/benchmarks/{{sweep}}_sweep.tsv"
    conda:
        "../envs/rollsphere.yaml"
    script:
        "../scripts/density_sweep.py"


rule budget_residuals:
    localrule: True
    input:
        summaries=run_files(STUDY_RUNS, "summary.json"),
        tables=[run_file(r, f"budget_{t}.csv") for r in STUDY_RUNS for t in run_budget_tables(r)],
    output:
        csv=f"{R}/tables/budget_residuals.csv",
        html=report(
            f"{R}/tables/budget_residuals.html",
            caption="../report/budget_residuals.rst",
            category="6 Budgets",
        ),
    params:
        runs=STUDY_RUNS,
        tables=[list(run_budget_tables(r)) for r in STUDY_RUNS],
        paper=PAPER_RUN,
    log:
        f"{R}/logs/budget_residuals.log",
    benchmark:
        f"{R}/benchmarks/budget_residuals.tsv"
    conda:
        "../envs/rollsphere.yaml"
    script:
        "../scripts/budget_residuals.py"


rule bed_study:
    localrule: True
    input:
        h5=run_files(BED_RUNS, "run.h5"),
        budgets=run_files(BED_RUNS, "budgets.h5"),
    output:
        csv=f"{R}/tables/bed_flow_rate.csv",
        html=report(
            f"{R}/tables/bed_flow_rate.html",
            caption="../report/bed_flow_rate.rst",
            category="6 Mobile bed",
            labels={"kind": "table"},
        ),
        plot=report(
            f"{R}/figures/bed_flow_rate.png",
            caption="../report/bed_flow_rate.rst",
            category="6 Mobile bed",
            labels={"kind": "flow rate"},
        ),
        budgets=report(
            f"{R}/figures/bed_budgets.png",
            caption="../report/bed_budgets.rst",
            category="6 Mobile bed",
            labels={"kind": "budgets"},
        ),
    params:
        runs=BED_RUNS,
        shields=[RUNS[r]["shields"] for r in BED_RUNS],
        window_time=BED["window_start"] * bed_reference()["t_ref"] if BED_RUNS else 0.0,
    log:
        f"{R}/logs/bed_study.log",
    benchmark:
        f"{R}/benchmarks/bed_study.tsv"
    conda:
        "../envs/rollsphere.yaml"
    script:
        "../scripts/bed_study.py"

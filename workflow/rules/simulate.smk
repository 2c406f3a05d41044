# One run per scene and parameter set: `rollsphere run` with the run's --set overrides.
# A blow-up (exit status 3) or bad input (status 2) fails the job; the one-line message is in the log.


rule simulate:
    input:
        scene=run_scene,
    output:
        h5=f"{R}/runs/{{run}}/run.h5",
        xmf=f"{R}/runs/{{run}}/run.xmf",
        summary=f"{R}/runs/{{run}}/summary.json",
    params:
        sets=run_set_args,
        out=lambda wildcards, output: os.path.dirname(output.summary),
    log:
        f"{R}/logs/simulate/{{run}}.log",
    benchmark:
        f"{R}/benchmarks/simulate/{{run}}.tsv"
    threads: run_threads
    conda:
        "../envs/rollsphere.yaml"
    shell:
        "rollsphere run {input.scene} --out {params.out} --force --threads {threads} --quiet"
        " {params.sets} > {log} 2>&1"

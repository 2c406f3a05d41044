# Stability stress test: every (CFL, density ratio) case of one inner-fluid treatment in one Python
# process (rollsphere.studies.stability_case), then the map of both treatments.


rule stability_cases:
    input:
        scene=PAPER["scene"],
        warm=ancient(rules.warm.output.json),
    output:
        csv=f"{R}/stability/{{inner}}.csv",
    params:
        cells_per_diameter=STABILITY["cells_per_diameter"],
        steps=STABILITY["steps"],
        cfl=STABILITY["cfl"],
        density_ratios=STABILITY["density_ratios"],
        position_in_diameters=STABILITY["position_in_diameters"],
        gravity=STABILITY["gravity"],
        overrides=STABILITY["overrides"],
    log:
        f"{R}/logs/stability/{{inner}}.log",
    benchmark:
        f"{R}/benchmarks/stability/{{inner}}.tsv"
    threads: config["threads"]
    conda:
        "../envs/rollsphere.yaml"
    script:
        "../scripts/stability.py"


rule stability_map:
    localrule: True
    input:
        cases=expand(f"{R}/stability/{{inner}}.csv", inner=STABILITY["inner_fluid"]),
    output:
        csv=f"{R}/tables/stability.csv",
        html=report(
            f"{R}/tables/stability.html",
            caption="../report/stability_table.rst",
            category="5 Stability",
            labels={"kind": "table"},
        ),
        plot=report(
            f"{R}/figures/stability_map.png",
            caption="../report/stability_map.rst",
            category="5 Stability",
            labels={"kind": "map"},
        ),
    log:
        f"{R}/logs/stability_map.log",
    benchmark:
        f"{R}/benchmarks/stability_map.tsv"
    conda:
        "../envs/rollsphere.yaml"
    script:
        "../scripts/stability_map.py"

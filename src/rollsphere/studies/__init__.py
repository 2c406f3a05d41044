"""The science of the studies the pipeline runs (docs/methods.md §9), on plain numbers, dicts and
data frames (summary.json contents, tables of runs); the workflow scripts only read and write
files. ``quantities`` (what a run measured), ``convergence`` (orders, Richardson, Pareto),
``stability`` (the stress test), ``validation`` (against published values); ``frozen_state`` (the
forces against dt from one flow state, ``rollsphere frozen-state-forces``) is imported on its own."""
from __future__ import annotations

from .convergence import (NON_MONOTONE, P_BRACKET, P_MIN_REFERENCE, Richardson, combined_reference, convergence,
                          non_monotone_text, observed_order, pareto_front, richardson)
from .quantities import (CONVERGENCE_QUANTITIES, QUANTITIES, measured_value, run_quantities,
                         summary_value)
from .stability import FAILED, STABLE, UNSTABLE, classify, stability_case, stability_overrides
from .validation import FAIL, NO_TOLERANCE, NOT_MEASURED, PASS, validation_rows

__all__ = ["NON_MONOTONE", "P_BRACKET", "P_MIN_REFERENCE", "Richardson", "combined_reference", "convergence",
           "non_monotone_text", "observed_order", "pareto_front", "richardson", "CONVERGENCE_QUANTITIES", "QUANTITIES", "measured_value",
           "run_quantities", "summary_value", "classify", "stability_case", "stability_overrides",
           "FAIL", "NO_TOLERANCE", "NOT_MEASURED", "PASS", "validation_rows", "FAILED", "STABLE",
           "UNSTABLE"]

"""Every figure: the paper's (``paper``: 1b, 3a-d, 4) and the studies' (``studies``). Importing
this package does not import matplotlib (the workflow reads ``FIGURES`` while it parses)."""
from __future__ import annotations

# the paper's figures and the budget table each one draws (fig1b: the velocity field, none)
FIGURE_TABLES = {"fig1b": None, "fig3a": "eq10_step", "fig3b": "eq15_step", "fig3c": "eq10_step",
                 "fig3d": "eq10_step", "fig4": "eq16",
                 # beyond the paper (issue 15): the mixture balance closed inside the layer, and
                 # what makes the gap of Fig. 4
                 "fig4_local": "mixture_local", "fig4_gap_parts": "paper_gap_parts"}
FIGURES = tuple(FIGURE_TABLES)


def figures_of(tables) -> tuple:
    """The paper's figures of a run with these budget tables (a run without particles has no
    Eqs. 15 and 16, so no Figs. 3b and 4)."""
    return tuple(f for f, t in FIGURE_TABLES.items() if t is None or t in tables)

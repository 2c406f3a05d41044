"""Stress budgets (issue 5): closure of Eqs. 10 and 15, analytic Poiseuille profiles, the kernel.

Reference: plane Poiseuille flow, whose total shear stress is exactly f_b (ly/2 - y) (the discrete
steady state carries it exactly too: the discrete fluxes telescope); coarse-graining after
Weinhart et al., Granular Matter 14:289 (2012), with the kernel of Roma, Peskin & Berger (1999).
"""
import math
from pathlib import Path

import numpy as np
import pytest

from rollsphere.analysis import budgets
from rollsphere.discrete.kernel import roma_cdf
from rollsphere.io import read_budgets, write_budgets
from rollsphere.discrete.kernel import roma
from rollsphere.scene import load_scene, resolve
from rollsphere.dynamics.simulation import Simulation

REPO = Path(__file__).resolve().parents[1]


def test_roma_cdf_is_the_kernel_integral():
    r = np.linspace(-2, 2, 4001)
    cdf = roma_cdf(r)
    assert cdf[0] == 0 and cdf[-1] == 1 and abs(roma_cdf(0.0) - 0.5) < 1e-15
    # derivative against the kernel
    mid = 0.5 * (r[1:] + r[:-1])
    deriv = np.diff(cdf) / np.diff(r)
    assert np.abs(deriv - np.vectorize(roma)(mid)).max() < 9e-7  # 3.3e-7: the difference quotient


@pytest.mark.parametrize("y_p", [0.25, 0.3, 0.5, 0.75])
def test_kernel_integrates_to_one_also_touching_a_wall(y_p):
    w, ly = 0.25, 1.0
    assert abs(budgets.kernel_integral_above(0.0, y_p, w, ly) - 1) < 1e-15
    assert abs(budgets.kernel_integral_above(ly, y_p, w, ly)) < 1e-15
    y = np.linspace(0, ly, 200001)
    col = budgets.kernel_column(y, y_p, w, ly)
    assert abs(np.trapezoid(col, y) - 1) < 1e-12  # 1e-16 measured
    # C(y) is the integral of the column above y
    c = budgets.kernel_integral_above(y[::1000], y_p, w, ly)
    num = np.array([np.trapezoid(col[i:], y[i:]) for i in range(0, len(y), 1000)])
    assert np.abs(c - num).max() < 1e-10  # 3.3e-11 measured: the trapezoid rule's error


def test_particle_free_poiseuille_budget(tmp_path):
    raw = {"domain": {"size": [1.0, 1.0, 1.0]}, "grid": {"cells": [4, 24, 4]},
           "driving": {"re_ref": 10}, "time": {"t_end": 40.0, "dt": 0.05},
           "budgets": {"enabled": True, "window_steps": 3}}
    scene = resolve(raw)
    Simulation(scene).run(tmp_path, progress=False)
    t = budgets.compute(tmp_path)
    for name in ("eq10_step", "eq10_instantaneous"):
        df = t[name]
        exact = (0.5 - df["y"]) / 0.5  # f_b (ly/2 - y) / sigma_ref, sigma_ref = f_b ly / 2
        assert np.abs(df["external"] - exact).max() < 1e-12
        assert np.abs(df["fluid"] - exact).max() < 1e-12
        assert np.abs(df["particle"]).max() == 0.0
        assert np.abs(df["unsteady"]).max() < 1e-12
        assert np.abs(df["residual"]).max() < 1e-12
    assert "eq15_step" not in t


def test_paper_scene_budgets_close(tmp_path):
    """Coarse, short version of the paper scene: the step-integrated Eq. 10 and Eq. 15 residuals
    are round-off at every y (1.3e-14 and 1.7e-16 measured; bounds 1e-12: round-off, which grows
    with the number of terms, not 3 x). These are bookkeeping identities: they hold for any phi
    and any split of a term between the phases (``test_checks.py`` has the checks that see those)."""
    scene = load_scene(REPO / "config/scenes/paper.yaml", ["grid.cells_per_diameter=12", "time.t_end=0.1",
                                                   "budgets.window_steps=4"])
    Simulation(scene).run(tmp_path, progress=False)
    t = budgets.compute(tmp_path)
    assert np.abs(t["eq10_step"]["residual"]).max() < 1e-12
    assert np.abs(t["eq15_step"]["residual"]).max() < 1e-12
    assert np.abs(t["eq10_step"]["particle"]).max() > 0.05  # the sphere carries real stress
    # Eq. 16 closes at the bottom wall (with the wall footprint: the stress on the fluid inside
    # the sphere where its Hertzian contact cuts the wall, which Eq. 10 books as Particle; 3.4e-5
    # sigma_ref here, markers retracted by 0.3 h) and above the particle layer (round-off,
    # 3.2e-15): both follow from Eq. 10's identity and the kernel's unit integral
    e16 = t["eq16"]
    e10 = t["eq10_step"]
    wall_row = e10["particle_viscous"].iloc[0] + e10["particle_convective"].iloc[0]
    assert e16["wall_footprint"].iloc[0] == pytest.approx(wall_row, abs=1e-15)
    assert (e16["wall_footprint"].iloc[1:] == 0.0).all()
    assert abs(e16["gap_unsteady"].iloc[0]) < 1e-12
    assert abs(e16["gap_unsteady"].iloc[0] + wall_row) > 1e-7  # without the footprint it is open
    assert np.abs(e16["gap_unsteady"][e16["y_over_ly"] > 0.6]).max() < 1e-12
    # the coarse-grained collision force integrates to the force itself (C(0) = 1)
    L = budgets.load_run(tmp_path)["ledger"]
    f_c = L["step_impulse_collision"][-4:].sum(axis=0)[0, 0] / L["step_duration"][-4:].sum()
    s = scene["reference"]["sigma_ref"]
    assert abs(t["eq15_step"]["force_collision"].iloc[0] * s - f_c) < 1e-12 * max(1, abs(f_c))
    write_budgets(tmp_path, t, scene)
    for name in t:
        assert (tmp_path / f"budget_{name}.csv").is_file()
    assert (tmp_path / "budgets.h5").is_file()
    back = read_budgets(tmp_path)  # what `rollsphere figures` reuses
    assert sorted(back) == sorted(t)
    for name, df in t.items():
        for col in df.columns:
            assert np.array_equal(back[name][col].to_numpy(), df[col].to_numpy(),
                                  equal_nan=True), (name, col)


def test_budgets_reject_run_without_ledger(tmp_path):
    raw = {"domain": {"size": [1.0, 1.0, 1.0]}, "grid": {"cells": [4, 8, 4]},
           "driving": {"re_ref": 10}, "time": {"t_end": 0.02, "dt": 0.01}}
    Simulation(resolve(raw)).run(tmp_path, progress=False)
    from rollsphere.io import RunFileError
    with pytest.raises(RunFileError, match="budgets.enabled"):
        budgets.load_run(tmp_path)


@pytest.mark.parametrize("y_over_r", [1.0, 0.5, -0.2])
def test_phi_on_the_wall_rows_is_the_covered_wall_area(y_over_r):
    """On the wall rows phi is the part of the wall face inside the sphere: sum phi h^2 is the area
    of the disc the wall cuts out of the sphere, pi (R^2 - y_p^2) (zero for a touching sphere)."""
    from rollsphere.discrete.geometry import edge_fraction

    h, r, ny = 1.0 / 48, 0.25, 48
    centre = np.array([0.5, y_over_r * r, 0.5])
    lo, phi = edge_fraction(centre, r, h, ny)
    row = -lo[1]
    area = phi[:, row, :].sum() * h * h
    exact = math.pi * max(r * r - centre[1] ** 2, 0.0)
    assert abs(area - exact) <= 2.7e-3 * math.pi * r * r, (area, exact)  # 9.0e-4 measured
    if y_over_r == 1.0:
        assert area < 1e-3 * math.pi * r * r

"""Near-wall validation, short versions (issue 13; the long cases are the scenes
config/scenes/validation/near_wall_*.yaml, docs/validation_near_wall.md).

Reference: the creeping-flow resistances of a sphere near a plane wall of Chaoui & Feuillebois
(2003), Q. J. Mech. Appl. Math. 56:381 (their Tables 9-13, which refine O'Neill 1964 and Dean &
O'Neill 1963), in ``analysis.exact.sphere_wall_resistance``.
"""
import math

import pytest

from rollsphere.scene import SceneError, resolve
from rollsphere.dynamics.simulation import Simulation
from rollsphere.io.outputs import summary
from rollsphere.studies import near_wall


def run(raw, steps):
    sim = Simulation(resolve(raw))
    for _ in range(steps):
        sim.step(sim.next_dt())
    return sim, summary(sim, 0.0)


def test_scene_rejects_bad_input():
    with pytest.raises(ValueError, match="motion"):
        near_wall.scene("sliding", 0.1, 12)
    with pytest.raises(ValueError, match="gap"):
        near_wall.scene("translation", 0.0, 12)
    raw = near_wall.scene("translation", 0.1, 12)
    raw["budgets"] = {"enabled": True}
    with pytest.raises(SceneError, match="hold_bulk_velocity"):
        resolve(raw)


def test_held_bulk_velocity_and_the_lubrication_model_below_the_resolved_gap():
    """The domain mean of u stays at the walls' -U to round-off, and the F_lt added to the
    resolved force of a fixed sphere at gap delta < zeta_res = tangential_range h is
    -6 pi mu a U (8/15) ln(zeta_res/delta), its torque -8 pi mu a^2 U (1/10) ln(zeta_res/delta)."""
    raw = near_wall.scene("translation", 0.1, 8, box=(2.5, 2.5, 2.5), t_end=0.2, dt=0.02)
    raw["collisions"] = {"tangential_range": 2.0}
    sim, s = run(raw, 4)
    assert sim.fluid.state.u.mean() == pytest.approx(-near_wall.SPEED, abs=1e-15)
    p = s["particles"][0]
    a, h, U = near_wall.RADIUS, sim.grid.dx, near_wall.SPEED
    log_ratio = math.log(2 * h / (0.1 * a))
    assert p["force_lubrication_model"][0] == pytest.approx(
        -6 * math.pi * a * U * 8 / 15 * log_ratio, rel=1e-12)
    assert p["torque_lubrication_model"][2] == pytest.approx(
        -8 * math.pi * a * a * U * 0.1 * log_ratio, rel=1e-12)
    assert p["force_hydro_lubricated"][0] == pytest.approx(
        p["force_hydro"][0] + p["force_lubrication_model"][0], rel=1e-14)
    # above the resolved gap the model adds nothing
    far = near_wall.scene("translation", 1.0, 8, box=(2.5, 2.5, 2.5), t_end=0.2, dt=0.02)
    _, s = run(far, 1)
    assert s["particles"][0]["force_lubrication_model"] == [0.0, 0.0, 0.0]


def test_rotating_sphere_torque_at_one_radius_from_the_wall():
    """c_r at delta/a = 1, 12 cells per diameter, box 4 x 4 x 4 D, steady by t = 2, against 1.0418
    of [CF03]: with the markers retracted by 0.3 h (the paper scene's IBM) 1.0598 (+1.7 %), on the
    surface 1.2330 (+18 %: the forcing band makes the sphere look larger by about h/2 and the torque
    goes as a^3). The test allows 4 % with the retraction and asks the surface markers to be worse
    than 10 %: it catches a wrong sign, a missing torque, a lost retraction."""
    raw = near_wall.scene("rotation", 1.0, 12, t_end=2.0, dt=0.02)
    _, s = run(raw, 100)
    c = near_wall.coefficients(s)
    assert c["c_r_exact"] == pytest.approx(1.041784, rel=1e-5)
    assert abs(c["c_r_resolved_error"]) < 0.04
    raw = near_wall.scene("rotation", 1.0, 12, t_end=2.0, dt=0.02, marker_retraction=0.0)
    _, s = run(raw, 100)
    assert near_wall.coefficients(s)["c_r_resolved_error"] > 0.10


def test_table_of_run_folders_and_the_command(tmp_path):
    """`rollsphere near-wall DIR` reads a finished run (summary.json, run.h5) and prints the
    coefficients of its steady limit; the table row carries the set-up."""
    from rollsphere.cli import main

    raw = near_wall.scene("translation", 0.1, 8, box=(2.5, 2.5, 2.5), t_end=0.16, dt=0.02)
    raw["output"] = {"history_every": 1}
    Simulation(resolve(raw)).run(tmp_path / "run", progress=False)
    (row,) = near_wall.table([tmp_path / "run"])
    assert row["motion"] == "translation" and row["cells_per_diameter"] == pytest.approx(8)
    assert row["box"] == [2.5, 2.5, 2.5] and row["marker_retraction"] == 0.3
    assert row["f_t_resolved"] > 0 and math.isfinite(row["f_t_lubricated_error"])
    assert main(["near-wall", str(tmp_path / "run"), "--csv", str(tmp_path / "t.csv")]) == 0
    assert (tmp_path / "t.csv").read_text().startswith("run,")

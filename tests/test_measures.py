"""rollsphere.measures: the wall-impact measures on a trajectory whose values are known in closed
form (a ballistic bounce), and the run.h5 measures of a short run."""
from __future__ import annotations

import math

import numpy as np
import pytest

from rollsphere.analysis import measures
from rollsphere.scene import resolve
from rollsphere.dynamics.simulation import Simulation


DELTA = 1e-3  # the overlap the contact leaves: the gap is -DELTA d when the sphere lifts off


def bounce(e, g=1.0, d=1.0, v0=1.0, n=20001):
    """A point falling at v0 from gap 0.6 d onto the wall under gravity g, leaving it with e times
    its impact speed from the overlap -DELTA d (an instantaneous contact), sampled at n times: the
    exact reference."""
    # fall: gap(t) = 0.6 d - v0 t - g t^2 / 2 until it closes
    t_hit = (-v0 + math.sqrt(v0 * v0 + 1.2 * g * d)) / g
    u_hit = v0 + g * t_hit
    u_out = e * u_hit
    t_top = u_out / g
    t = np.linspace(0.0, t_hit + 3 * t_top, n)
    fall = t <= t_hit
    s = t - t_hit
    gap = np.where(fall, 0.6 * d - v0 * t - 0.5 * g * t * t, -DELTA * d + u_out * s - 0.5 * g * s * s)
    v = np.where(fall, -v0 - g * t, u_out - g * s)
    return t, gap, v, t_hit, u_out, t_top


def test_wall_impact_of_a_ballistic_bounce():
    e, g, d = 0.6, 1.0, 1.0
    t, gap, v, t_hit, u_out, t_top = bounce(e, g, d)
    t_ref = math.sqrt(d / g)
    m = measures.wall_impact(t, gap, v, d, t_ref)
    # e_0.1D: the rising speed at 0.1 d, sqrt(u_out^2 - 2 g (0.1 + DELTA) d), over the falling speed
    # at 0.5 d, sqrt(v0^2 + 2 g 0.1 d); e_0.1D_local: over the falling speed at 0.1 d, sqrt(v0^2 + 2 g 0.5 d)
    u01_out = math.sqrt(u_out ** 2 - 2 * g * (0.1 + DELTA) * d)
    assert m["e_0.1D"] == pytest.approx(u01_out / math.sqrt(1.0 + 0.2 * g * d), rel=1e-6)
    assert m["e_0.1D_local"] == pytest.approx(u01_out / math.sqrt(1.0 + 1.0 * g * d), rel=1e-6)
    height = u_out ** 2 / (2 * g) - DELTA * d
    assert m["rebound_height_over_D"] == pytest.approx(height / d, rel=1e-6)
    assert m["peak_time_over_tref"] == pytest.approx(t_top / t_ref, abs=2 * (t[1] - t[0]))
    s = 0.5 * t_ref  # t_c is t_hit to within a sample (where the sampled gap changes sign)
    gap_half = -DELTA * d + u_out * s - 0.5 * g * s * s
    assert m["gap_over_D_at_0.5tref"] == pytest.approx(gap_half / d, rel=1e-4)
    # no rebound above 0.1 d, and a trajectory that never reaches the wall
    t, gap, v, *_ = bounce(0.2, g, d)
    assert measures.wall_impact(t, gap, v, d, t_ref)["e_0.1D"] == 0.0
    # started below 0.5 d: no nominal approach speed, e_0.1D not measured (NaN)
    assert math.isnan(measures.wall_impact(t, gap - 0.2 * d, v, d, t_ref)["e_0.1D"])
    assert measures.wall_impact(t, gap + 1.0, v, d, t_ref) == {}


def test_run_measures_of_a_short_run(tmp_path):
    """A sphere started at rest in a closed box: the slip velocity of run.h5 equals the one the
    immersed boundary computes in the process, and a run that never touches the wall has no
    impact measures."""
    raw = {"domain": {"size_in_diameters": [3, 4, 3]}, "grid": {"cells_per_diameter": 8},
           "fluid": {"viscosity": 0.1}, "gravity": {"vector": [-1.0, 0.0, 0.0], "compensate": True},
           "initial": {"flow": "rest"},
           "particles": [{"diameter": 1.0, "density_ratio": 2.0, "position_in_diameters": [1.5, 2, 1.5],
                          "velocity": [0, 0, 0], "angular_velocity": [0, 0, 0]}],
           "time": {"t_end": 0.5, "cfl": 0.5}}
    sim = Simulation(resolve(raw))
    sim.run(tmp_path / "run", progress=False)
    m = measures.run_measures(tmp_path / "run")
    p = sim.particles
    slip = sim.ibm.outer_mean_u(sim.fluid.state, p.x) - p.u[0, 0]
    assert m["slip_velocity"] == pytest.approx(slip, rel=1e-12, abs=1e-15)
    assert m["slip_velocity"] > 0.01  # it settles (-x) relative to the fluid
    assert "e_0.1D" not in m

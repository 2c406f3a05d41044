"""Kernel variants by thread count, the jit accounting and the cache warm-up (issue 16)."""
import json
import os
import subprocess
import sys

import numba
import numpy as np
import pytest
import yaml

from rollsphere.discrete import operators as op
from rollsphere.discrete.threads import ThreadedKernel, set_threads
from rollsphere.dynamics.simulation import Simulation
from rollsphere.scene import resolve

TWO = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two numba threads")


def _paper_like(cpd=6):
    """A sphere resting on the wall of a sheared channel, under gravity (every kind of kernel)."""
    return resolve({
        "name": "threads", "domain": {"size_in_diameters": [2, 2, 2]},
        "grid": {"cells_per_diameter": cpd}, "driving": {"re_ref": 10},
        "gravity": {"shields": 0.05}, "initial": {"flow": "laminar"},
        "particles": [{"diameter": 0.5, "density_ratio": 2.1,
                       "position_in_diameters": [1.0, 0.5, 1.0]}],
        "time": {"t_end": 1.0, "cfl": 0.5}, "budgets": {"enabled": True},
    })


def _state(threads, steps=4):
    sim = Simulation(_paper_like(), threads=threads)
    for _ in range(steps):
        sim.step(sim.next_dt())
    p = sim.particles
    return [a.copy() for a in sim.fluid.state.arrays().values()] + [p.x.copy(), p.u.copy(),
                                                                     p.omega.copy()]


@TWO
def test_two_threads_give_bitwise_the_one_thread_result():
    """The serial and the parallel variant of every prange kernel do the same arithmetic: a
    particle scene stepped with one and with two threads agrees to the last bit."""
    try:
        one, two = _state(1), _state(2)
    finally:
        set_threads(1)
    for a, b in zip(one, two):
        assert np.array_equal(a, b)
    assert np.abs(one[0]).max() > 0  # a flow, not zeros


def test_variant_follows_the_thread_count():
    calls = []
    k = ThreadedKernel(lambda x: x, {})
    k.serial = lambda x: calls.append("serial")
    k.parallel = lambda x: calls.append("parallel")
    k(1)
    if numba.config.NUMBA_NUM_THREADS >= 2:
        set_threads(2)
        try:
            k(1)
        finally:
            set_threads(1)
        assert calls == ["serial", "parallel"]
    else:
        assert calls == ["serial"]
    assert op.convection.__name__ == "convection" and "div(u u)" in op.convection.__doc__


def test_warm_leaves_nothing_to_compile(tmp_path):
    """`rollsphere warm` compiles into the cache what `rollsphere run` of the scene then only
    loads (summary.json timing: compile_s 0), against a cold run of the same scene that compiles.
    A fluid-only scene in a fresh numba cache, to keep it short."""
    scene = {"name": "warm", "domain": {"size": [1.0, 1.0, 1.0]}, "grid": {"cells": [4, 8, 4]},
             "driving": {"re_ref": 10}, "time": {"t_end": 0.05, "dt": 0.01}}
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(scene))
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))

    def rollsphere(*args):
        res = subprocess.run([sys.executable, "-m", "rollsphere", *args], env=env,
                             capture_output=True, text=True, timeout=600)
        assert res.returncode == 0, res.stderr[-2000:]
        return res.stdout

    def timing(out):
        return json.loads((out / "summary.json").read_text())["timing"]

    rollsphere("run", str(path), "--out", str(tmp_path / "cold"), "--quiet")
    cold = timing(tmp_path / "cold")
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "cache2")
    text = rollsphere("warm", str(path), "--json", str(tmp_path / "warm.json"))
    assert "threads 1: jit" in text
    warmed = json.loads((tmp_path / "warm.json").read_text())["threads"]["1"]
    rollsphere("run", str(path), "--out", str(tmp_path / "warm"), "--quiet")
    warm = timing(tmp_path / "warm")
    assert cold["compile_s"] > 1.0 and warmed["compile_s"] > 1.0
    assert warm["compile_s"] == 0.0
    assert warm["jit_s"] < cold["jit_s"]

"""The command line: runs, summaries and one-line errors for bad input (issues 2 and 7)."""
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from rollsphere.cli import main

GOOD = {
    "name": "tiny",
    "domain": {"size": [1.0, 1.0, 1.0]},
    "grid": {"cells": [4, 8, 4]},
    "driving": {"re_ref": 10},
    "time": {"t_end": 0.05, "dt": 0.01},
}


def write(tmp_path, scene, name="scene.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(scene))
    return p


def test_run_writes_outputs_and_summary(tmp_path, capsys):
    scene = write(tmp_path, GOOD)
    out = tmp_path / "run"
    assert main(["run", str(scene), "--out", str(out), "--quiet"]) == 0
    for name in ("run.h5", "run.xmf", "summary.json"):
        assert (out / name).is_file()
    summ = json.loads((out / "summary.json").read_text())
    for key in ("time", "steps", "wall_time_s", "cells", "bulk_velocity", "wall_shear_stress_bottom",
                "wall_shear_stress_top", "max_divergence", "particles"):
        assert key in summ
    assert summ["time"] == pytest.approx(0.05, rel=1e-14)
    assert summ["steps"] == 5 and summ["cells"] == [4, 8, 4]
    # the wall time split (rollsphere.timing): phases and jit add up, and the loop's wall time
    # is the stepping plus the checkpoints plus its share of the jit
    tm = summ["timing"]
    assert set(tm) == {"setup_s", "stepping_s", "checkpoint_s", "output_s", "jit_s", "compile_s",
                       "cache_load_s", "total_s"}
    assert all(v >= 0 for v in tm.values())
    assert tm["total_s"] == pytest.approx(tm["setup_s"] + tm["stepping_s"] + tm["checkpoint_s"]
                                          + tm["output_s"] + tm["jit_s"], rel=1e-12)
    assert tm["compile_s"] <= tm["jit_s"] + 1e-9
    assert tm["stepping_s"] + tm["checkpoint_s"] <= summ["wall_time_s"] + 1e-9
    assert main(["summary", str(out)]) == 0
    assert json.loads(capsys.readouterr().out)["steps"] == 5


def bad(**changes):
    scene = json.loads(json.dumps(GOOD))
    for path, value in changes.items():
        node = scene
        keys = path.split("__")
        for k in keys[:-1]:
            node = node.setdefault(k, {})
        if value is None:
            node.pop(keys[-1], None)
        else:
            node[keys[-1]] = value
    return scene


PARTICLE = {"diameter": 0.25, "density_ratio": 2.0, "position": [0.5, 0.5, 0.5]}

BAD_SCENES = {
    "unknown key": (bad(colour="red"), "colour"),
    "unknown nested key": (bad(grid__spacing=0.1), "spacing"),
    "wrong type": (bad(grid__cells=[4, "many", 4]), "grid.cells[1]"),
    "negative viscosity": (dict(bad(driving=None), fluid={"viscosity": -1.0}), "fluid.viscosity"),
    "zero cells": (bad(grid__cells=[0, 8, 4]), "grid.cells[0]"),
    "missing t_end": (bad(time__t_end=None), "t_end"),
    "cfl above limit": (bad(time__dt=None, time__cfl=2.5), "time.cfl"),
    "cfl and dt": (bad(time__cfl=0.5), "cfl, dt"),
    "negative density": (bad(fluid={"density": -2.0}), "fluid.density"),
    "bad enum": (bad(initial={"flow": "turbulent"}), "initial.flow"),
    "too many wall velocity items": (bad(walls={"top_velocity": [1, 2, 3]}), "walls.top_velocity"),
    "re_ref and body force": (bad(driving={"re_ref": 10, "body_force": [1, 0, 0]}), "driving"),
    "particle outside the domain": (
        bad(grid__cells=[32, 32, 32], particles=[dict(PARTICLE, position=[1.5, 0.5, 0.5])]),
        "particles[0].position"),
    "particle in the wall": (
        bad(grid__cells=[32, 32, 32], particles=[dict(PARTICLE, position=[0.5, 0.1, 0.5])]),
        "particles[0].position"),
    "particles overlapping": (
        bad(grid__cells=[32, 32, 32], particles=[PARTICLE, dict(PARTICLE, position=[0.6, 0.5, 0.5])]),
        "particles[1].position"),
    "too coarse for the particle": (
        bad(grid__cells=[16, 16, 16], particles=[PARTICLE]), "particles[0].diameter"),
    "particle density missing": (
        bad(grid__cells=[32, 32, 32], particles=[{"diameter": 0.25, "position": [0.5, 0.5, 0.5]}]),
        "density"),
    "snapshot after t_end": (bad(output={"snapshots": [1.0]}), "output.snapshots"),
    "negative checkpoint interval": (bad(output={"checkpoint_every": -1}), "output.checkpoint_every"),
    "non-cubic cells with a particle": (
        bad(grid__cells=[32, 16, 32], particles=[dict(PARTICLE, diameter=0.4)]), "grid"),
    "t_ref without a reference": (
        dict(bad(driving=None, time__unit="t_ref"), fluid={"viscosity": 0.1}), "time.unit"),
    "forcing loops out of range": (bad(ibm={"forcing_loops": 51}), "ibm.forcing_loops"),
    "restitution above one": (bad(collisions={"e_dry": 1.5}), "collisions.e_dry"),
}


@pytest.mark.parametrize("case", sorted(BAD_SCENES))
def test_bad_scene_one_line_exit_2_no_output(tmp_path, capsys, case):
    scene, key = BAD_SCENES[case]
    path = write(tmp_path, scene)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert key in err, err
    assert not out.exists()


@pytest.mark.parametrize("text", ["domain: [1, 2\n", "- just\n- a list\n"])
def test_unparsable_scene(tmp_path, capsys, text):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "scene" in capsys.readouterr().err


def test_bad_override(tmp_path, capsys):
    path = write(tmp_path, GOOD)
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "--set", "time.dt=-1"]) == 2
    assert "time.dt" in capsys.readouterr().err


def test_existing_run_is_not_overwritten(tmp_path, capsys):
    path = write(tmp_path, GOOD)
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    before = (out / "run.h5").read_bytes()
    assert main(["run", str(path), "--out", str(out), "--quiet", "--set", "time.dt=-1"]) == 2
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 2
    assert (out / "run.h5").read_bytes() == before


def test_console_script_exit_status(tmp_path):
    path = write(tmp_path, bad(colour="red"))
    res = subprocess.run([sys.executable, "-m", "rollsphere", "run", str(path), "--out",
                          str(tmp_path / "o")], capture_output=True, text=True)
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1 and "colour" in res.stderr


def _run_dir_with_budgets(tmp_path):
    scene = write(tmp_path, dict(GOOD, budgets={"enabled": True}))
    out = tmp_path / "run"
    assert main(["run", str(scene), "--out", str(out), "--quiet"]) == 0
    return out


@pytest.mark.parametrize("damage", ["truncated", "text", "missing", "no ledger"])
def test_budgets_on_bad_run_file(tmp_path, capsys, damage):
    out = _run_dir_with_budgets(tmp_path)
    h5 = out / "run.h5"
    if damage == "truncated":
        data = h5.read_bytes()
        h5.write_bytes(data[: len(data) // 2])
    elif damage == "text":
        h5.write_text("not an HDF5 file\n")
    elif damage == "missing":
        h5.unlink()
    else:
        scene = write(tmp_path, GOOD, "plain.yaml")
        assert main(["run", str(scene), "--out", str(out), "--quiet", "--force"]) == 0
    capsys.readouterr()
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert main(["budgets", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "run.h5" in err and "Traceback" not in err
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before


def test_threads_out_of_range(tmp_path, capsys):
    path = write(tmp_path, GOOD)
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "--threads", "0"]) == 2
    assert "--threads" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_resume_from_corrupt_checkpoint(tmp_path, capsys):
    path = write(tmp_path, GOOD)
    out = tmp_path / "o"
    out.mkdir()
    (out / "checkpoint.h5").write_text("garbage")
    assert main(["run", str(path), "--out", str(out), "--resume", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "checkpoint.h5" in err and err.count("\n") == 1
    assert (out / "checkpoint.h5").read_text() == "garbage"


SETTLING = {"domain": {"size_in_diameters": [3, 4, 3]}, "grid": {"cells_per_diameter": 6},
            "fluid": {"viscosity": 0.1}, "gravity": {"vector": [-1.0, 0.0, 0.0], "compensate": True},
            "initial": {"flow": "rest"},
            "particles": [{"diameter": 1.0, "density_ratio": 2.0,
                           "position_in_diameters": [1.5, 2, 1.5], "velocity": [0, 0, 0],
                           "angular_velocity": [0, 0, 0]}],
            "time": {"t_end": 0.2, "cfl": 0.5}}


def test_settling_slip_prints_the_ratios_to_schiller_naumann(tmp_path, capsys):
    from rollsphere.analysis.measures import settling_slip, slip_velocity
    from rollsphere.io import read_run

    out = tmp_path / "run"
    assert main(["run", str(write(tmp_path, SETTLING)), "--out", str(out), "--quiet"]) == 0
    capsys.readouterr()
    assert main(["settling-slip", str(out)]) == 0
    line = capsys.readouterr().out.strip()
    m = re.fullmatch(r"t = 0\.2: U_slip / U_SN = (\S+), -u_p / U_SN = (\S+) "
                     r"\(U_SN = (\S+), forcing cg\)", line)
    assert m, line
    run = read_run(out / "run.h5")
    ratios = settling_slip(run)
    assert ratios["slip_over_sn"] == slip_velocity(run) / ratios["u_sn"]
    assert float(m.group(1)) == pytest.approx(ratios["slip_over_sn"], abs=5e-5)
    assert float(m.group(1)) > 0 and float(m.group(2)) > 0  # it settles along -x
    assert main(["settling-slip", str(tmp_path / "nowhere")]) == 2


def test_frozen_state_forces_prints_a_line_per_cfl(tmp_path, capsys):
    scene = str(Path(__file__).resolve().parents[1] / "config" / "scenes" / "paper.yaml")
    assert main(["frozen-state-forces", scene, "--set", "grid.cells_per_diameter=6",
                 "--t0", "0.05", "--cfl", "0.5", "0.25", "--settle", "0.01", "--window", "0.03"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 3 and re.match(r"state at t = 0\.0[5-9]\d{4}: u_p = ", lines[0]), lines
    for line, cfl in zip(lines[1:], ("0.5", "0.25")):
        assert re.match(rf"cfl {cfl}\s+F_h = \(-?\d+\.\d{{6}}, -?\d+\.\d{{6}}\)  T_h,z = ", line), line
        assert "F_c,x = " in line and "omega_p = " in line
    assert main(["frozen-state-forces", scene, "--set", "grid.cells_per_diameter=zero"]) == 2

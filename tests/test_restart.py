"""Reliability (issues 7, 18): checkpoint and resume after SIGKILL at a random step, determinism,
blow-up handling, a full disk while writing."""
import os
import random
import resource
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest


REPO = Path(__file__).resolve().parents[1]
SCENE = str(REPO / "config/scenes/paper.yaml")
SETS = ["grid.cells_per_diameter=8", "time.t_end=0.25", "output.checkpoint_every=3",
        "output.snapshots=[0.1]"]
EVERY = 3
# the kill points are drawn at random in each session; ROLLSPHERE_KILL_SEED=N repeats a session's
# (the seed is in every failure message)
KILL_SEED = int(os.environ.get("ROLLSPHERE_KILL_SEED", random.randrange(2 ** 32)))


def run_cli(out, extra=(), env=None, resume=False, preexec_fn=None):
    cmd = [sys.executable, "-m", "rollsphere", "run", SCENE, "--out", str(out), "--quiet"]
    for s in SETS:
        cmd += ["--set", s]
    cmd += list(extra)
    if resume:
        cmd.append("--resume")
    e = dict(os.environ, **(env or {}))
    return subprocess.run(cmd, capture_output=True, text=True, env=e, preexec_fn=preexec_fn)


def datasets(path):
    out = {}
    with h5py.File(path) as f:
        f.visititems(lambda n, o: out.__setitem__(n, o[...]) if isinstance(o, h5py.Dataset) else None)
    return out


def assert_bitwise_equal(a, b):
    da, db = datasets(a), datasets(b)
    assert sorted(da) == sorted(db)
    for name in da:
        assert da[name].shape == db[name].shape, name
        assert np.array_equal(da[name], db[name]), name


@pytest.fixture(scope="module")
def reference_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref")
    res = run_cli(out)
    assert res.returncode == 0, res.stderr
    return out


def test_same_scene_twice_is_bitwise_identical(reference_run, tmp_path):
    res = run_cli(tmp_path)
    assert res.returncode == 0, res.stderr
    assert_bitwise_equal(reference_run / "run.h5", tmp_path / "run.h5")


def reference_steps(reference_run) -> int:
    with h5py.File(reference_run / "checkpoint.h5") as f:  # the last one: at the last step here
        return int(f.attrs["step"])


@pytest.mark.parametrize("where", ["step", "checkpoint"])
def test_sigkill_and_resume_is_bitwise_identical(reference_run, tmp_path, where):
    """SIGKILL at a random step (between two steps, or in the middle of a checkpoint's write),
    then --resume: bitwise the uninterrupted run; the killed run's lock is stale and taken over."""
    steps = reference_steps(reference_run)
    rng = random.Random(f"{KILL_SEED}-{where}")
    k = rng.randint(1, steps - 1) if where == "step" else EVERY * rng.randint(1, steps // EVERY)
    why = f"killed at {where}:{k} (ROLLSPHERE_KILL_SEED={KILL_SEED})"
    res = run_cli(tmp_path, env={"ROLLSPHERE_KILL_AT": f"{where}:{k}"})
    assert res.returncode == -signal.SIGKILL, why
    assert not (tmp_path / "run.h5").exists(), why   # nothing that looks finished
    assert (tmp_path / ".rollsphere.lock").exists(), why  # stale: its holder is dead
    last = EVERY * (k // EVERY) if where == "step" else k - EVERY
    if last:
        with h5py.File(tmp_path / "checkpoint.h5") as f:  # the last complete checkpoint survived
            assert f.attrs["step"] == last, why
    else:
        assert not (tmp_path / "checkpoint.h5").exists(), why
    res = run_cli(tmp_path, resume=True)
    assert res.returncode == 0, (why, res.stderr)
    assert_bitwise_equal(reference_run / "run.h5", tmp_path / "run.h5")
    assert not list(tmp_path.glob("*.tmp")), why
    assert not (tmp_path / ".rollsphere.lock").exists(), why


def _sizes(reference_run):
    return ((reference_run / "checkpoint.h5").stat().st_size, (reference_run / "run.h5").stat().st_size)


def _assert_disk_full_outcome(res, out, reason):
    """Exit 4 and one line naming run.h5; the last checkpoint intact, no output half-written."""
    assert res.returncode == 4, res.stderr
    line = res.stderr.strip()
    assert len(line.splitlines()) == 1 and "Traceback" not in line, line
    assert "run.h5: cannot write" in line and reason in line and "--resume" in line, line
    for name in ("run.h5", "run.xmf", "summary.json", ".rollsphere.lock"):
        assert not (out / name).exists(), name
    assert not list(out.glob("*.tmp"))
    with h5py.File(out / "checkpoint.h5") as f:
        assert f.attrs["format"] == "rollsphere-checkpoint-1"


def test_file_size_limit_while_writing_keeps_the_checkpoint(reference_run, tmp_path):
    """RLIMIT_FSIZE between the checkpoint's size and the run file's: every checkpoint is written,
    run.h5 is not (EFBIG): exit 4 with one line, the checkpoint intact; --resume then finishes
    bitwise."""
    ckpt, run = _sizes(reference_run)
    limit = (ckpt + run) // 2

    def small_files():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    res = run_cli(tmp_path, preexec_fn=small_files)
    _assert_disk_full_outcome(res, tmp_path, "File too large")
    res = run_cli(tmp_path, resume=True)
    assert res.returncode == 0, res.stderr
    assert_bitwise_equal(reference_run / "run.h5", tmp_path / "run.h5")


def _mount_tmpfs(path, size):
    if os.geteuid() != 0 or not shutil.which("mount"):
        pytest.skip("a tmpfs mount needs root")
    path.mkdir()
    res = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
                         capture_output=True, text=True)
    if res.returncode != 0:
        pytest.skip(f"mount -t tmpfs does not work here ({res.stderr.strip()})")


def test_disk_full_while_writing_keeps_the_checkpoint(reference_run, tmp_path):
    """A tmpfs with room for the checkpoint and its atomic replacement but not for the run file:
    ENOSPC, exit 4 with one line, the checkpoint intact (the resume is tested above)."""
    ckpt, run = _sizes(reference_run)
    disk = tmp_path / "disk"
    _mount_tmpfs(disk, (2 * ckpt + (ckpt + run)) // 2 + 64 * 1024)
    try:
        out = disk / "run"
        res = run_cli(out)
        _assert_disk_full_outcome(res, out, "No space left on device")
    finally:
        subprocess.run(["umount", str(disk)], check=False)


def test_resume_with_another_scene_is_refused(reference_run, tmp_path, capsys):
    res = run_cli(tmp_path, env={"ROLLSPHERE_KILL_AT": "step:4"})
    assert res.returncode == -signal.SIGKILL
    res = run_cli(tmp_path, extra=["--set", "time.cfl=0.25"], resume=True)
    assert res.returncode == 2
    assert "time" in res.stderr and res.stderr.count("\n") == 1


def test_blow_up_exit_3_keeps_checkpoint(tmp_path):
    """A sphere lighter than the fluid with two extra forcing loops (the explicit inner-fluid force
    feeds back) and its markers on the surface blows up after a few steps (retracted by 0.3 h, as
    in the paper scene, it stays stable: docs/validation_near_wall.md); the run stops with exit 3
    and one line, and the last good checkpoint stays."""
    res = run_cli(tmp_path, extra=["--set", "particles.0.density_ratio=0.5", "--set", "gravity={}",
                                   "--set", "ibm.marker_retraction=0",
                                   "--set", "particles.0.position_in_diameters=[1,1,1]",
                                   "--set", "time.t_end=5", "--set", "limits.max_velocity=10",
                                   "--set", "output.checkpoint_every=1"])
    assert res.returncode == 3, res.stderr
    line = res.stderr.strip()
    assert len(line.splitlines()) == 1 and "blow-up at t =" in line and "step" in line
    assert "density ratio" in line
    assert (tmp_path / "checkpoint.h5").exists() and not (tmp_path / "run.h5").exists()
    with h5py.File(tmp_path / "checkpoint.h5") as f:
        assert f.attrs["step"] >= 1


def test_rigid_without_inertia_stops_at_once(tmp_path):
    res = run_cli(tmp_path, extra=["--set", "particles.0.density_ratio=1.0", "--set", "gravity={}",
                                   "--set", "ibm.inner_fluid=rigid",
                                   "--set", "particles.0.position_in_diameters=[1,1,1]"])
    assert res.returncode == 3
    assert res.stderr.count("\n") == 1 and "no inertia left" in res.stderr

"""Checkpoints (README "The command line", --resume): the whole state of a simulation (``Simulation.state_dict``)
in one HDF5 file, written atomically, and read back for a bitwise continuation."""
from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import h5py

from .atomic import _to_json, atomic_output, hdf5_output
from .provenance import provenance, write_provenance_attrs
from .runfile import write_history

CHECKPOINT_FORMAT = "rollsphere-checkpoint-1"
# scene keys that may change between a checkpoint and a resumed run (output.history_particles
# only to some of the checkpoint's particles: Simulation._check_history_particles)
RESUMABLE_CHANGES = ("input", "name", "description", "output")


class CheckpointError(RuntimeError):
    """A checkpoint could not be used for resuming."""


def fault_injection(where: str, step: int):
    """Test hook: ROLLSPHERE_KILL_AT=<where>:<step> kills the process with SIGKILL there (used by
    the tests to kill a run in the middle of a step loop or of a checkpoint write)."""
    spec = os.environ.get("ROLLSPHERE_KILL_AT")
    if spec and spec == f"{where}:{step}":
        os.kill(os.getpid(), signal.SIGKILL)


def _scene_for_resume(scene):
    out = {k: v for k, v in scene.items() if k not in RESUMABLE_CHANGES}
    out["time"] = {k: v for k, v in scene["time"].items() if k != "t_end"}
    return json.loads(_to_json(out))


def save_checkpoint(sim, path: Path, wall_time: float):
    """Atomic: a run killed while writing keeps the previous checkpoint intact."""
    with atomic_output(path) as tmp:
        with hdf5_output(tmp) as f:
            f.attrs["format"] = CHECKPOINT_FORMAT
            f.attrs["time"] = sim.time
            f.attrs["step"] = sim.step_count
            f.attrs["max_divergence"] = sim.max_divergence
            write_provenance_attrs(f, provenance(sim.scene, sim.threads, wall_time))
            for n, (name, arr) in enumerate(sim.state_dict().items()):
                if name.startswith("history/"):
                    write_history(f, name, arr)
                else:
                    f.create_dataset(name, data=arr)
                if n == 1:
                    fault_injection("checkpoint", sim.step_count)


def load_checkpoint(sim, path: Path) -> float:
    """Restore the state of ``sim``; returns the wall time spent before the checkpoint."""
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("format") != CHECKPOINT_FORMAT:
                raise CheckpointError(f"{path}: not a rollsphere checkpoint")
            saved = _scene_for_resume(json.loads(f.attrs["scene"]))
            now = _scene_for_resume(sim.scene)
            if saved != now:
                diff = sorted(k for k in saved if saved.get(k) != now.get(k))
                raise CheckpointError(f"{path}: made with a different scene (differs in: "
                                      f"{', '.join(diff)}; only time.t_end and output may change)")
            d = {}
            f.visititems(lambda name, obj: d.__setitem__(name, obj[...])
                         if isinstance(obj, h5py.Dataset) else None)
            sim.load_state_dict(d)
            sim.restore_clock(float(f.attrs["time"]), int(f.attrs["step"]),
                              float(f.attrs["max_divergence"]))
            return float(f.attrs["wall_time_s"])
    except (OSError, KeyError, ValueError) as exc:
        raise CheckpointError(f"{path}: cannot resume from it ({type(exc).__name__}: "
                              f"{' '.join(str(exc).split())})") from None

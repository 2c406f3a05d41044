"""The ``rollsphere`` command.

Exit status: 0 success, 2 bad input (scene, override, run file, a scene too large for the memory,
a folder another process writes into), 3 numerical blow-up, 4 an output could not be written (disk
full, file size limit, no permission; the last checkpoint and earlier results stay intact).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

EXIT_BAD_INPUT = 2
EXIT_BLOW_UP = 3
EXIT_WRITE_FAILED = 4


def _set_threads(threads: int):
    import numba

    from .discrete.threads import set_threads

    limit = numba.config.NUMBA_NUM_THREADS
    if not 1 <= threads <= limit:
        raise ValueError(f"--threads: {threads} (allowed: 1 to {limit})")
    set_threads(threads)


def cmd_run(args) -> int:
    from .dynamics import memory
    from .io import FolderLock
    from .scene import SceneError, load_scene

    if not args.out and not args.dry_run:
        raise ValueError("--out: missing (allowed: an output folder; or --dry-run)")
    scene = load_scene(args.scene, args.set or [])
    est = memory.estimate(scene)
    if est["steps"] is None:
        raise SceneError(f"scene {args.scene}: time.cfl: nothing moves (no driving, no moving wall, "
                         f"no particle speed or gravity), so the CFL step is unbounded (allowed: "
                         f"give time.dt or time.dt_max)")
    if args.dry_run:
        for line in memory.describe(est):
            print(line)
    if not args.force:
        memory.check_fits(est, f"scene {args.scene}")
    _set_threads(args.threads)
    if args.dry_run:
        return 0
    from .dynamics.simulation import Simulation

    out = Path(args.out)
    with FolderLock(out, "run"):
        if (out / "run.h5").exists() and not (args.resume or args.force):
            raise ValueError(f"--out: {out}/run.h5 exists (allowed: a new folder, --resume or --force)")
        sim = Simulation(scene, threads=args.threads)
        summary = sim.run(out, resume=args.resume, progress=not args.quiet, argv=sys.argv)
    if not args.quiet:
        print(f"wrote {out / 'run.h5'}, {out / 'run.xmf'}, {out / 'summary.json'} "
              f"({summary['steps']} steps, {summary['wall_time_s']:.2f} s)")
    return 0


def cmd_summary(args) -> int:
    path = Path(args.dir) / "summary.json"
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: cannot read summary ({exc})") from None
    print(json.dumps(data, indent=2, sort_keys=True))
    return 0


def cmd_budgets(args) -> int:
    from .analysis import budgets
    from .io import FolderLock, write_budgets

    import contextlib
    import time

    t0 = time.perf_counter()
    with FolderLock(args.dir, "budgets") if Path(args.dir).is_dir() else contextlib.nullcontext():
        run = budgets.load_run(args.dir)
        tables = budgets.compute(args.dir, args.window, run)
        write_budgets(args.dir, tables, run["scene"], time.perf_counter() - t0)
    for key, val in budgets.residual_summary(tables).items():
        if key.endswith("_y_over_ly") or key.endswith("_order"):
            print(f"{key}: {val:.4f}")
        else:
            print(f"{key}: {val:.3e}" if key.startswith("checks.") else f"max_abs_{key}: {val:.3e}")
    return 0


def cmd_warm(args) -> int:
    from .io.atomic import write_json
    from .scene import load_scene
    from .warm import warm

    for n in args.threads:
        _set_threads(n)  # the range check, before any work
    load_scene(args.scene, args.set or [])  # a bad scene fails here, in one line
    res = warm(args.scene, args.set or [], args.threads)
    for n, t in res["threads"].items():
        print(f"threads {n}: jit {t['jit_s']:.1f} s (compile {t['compile_s']:.1f} s), "
              f"warm-up {t['wall_s']:.1f} s")
    if args.json:
        write_json(args.json, res)
    return 0


def cmd_figures(args) -> int:
    from .io import FolderLock
    from .plots import paper as plots

    with FolderLock(args.out, "figures"):
        paths = plots.make_all(args.dir, args.out)
    for path in paths:
        print(path)
    return 0


def cmd_frozen_state_forces(args) -> int:
    from .studies.frozen_state import frozen_state_forces

    frozen_state_forces(args.scene, args.set or [], t0=args.t0, cfl0=args.cfl0, cfls=args.cfl,
                        settle=args.settle, window=args.window)
    return 0


def cmd_settling_slip(args) -> int:
    from .analysis.measures import settling_slip
    from .io import read_run

    run = read_run(Path(args.dir) / "run.h5")
    m = settling_slip(run)
    print(f"t = {run['time']:.6g}: U_slip / U_SN = {m['slip_over_sn']:.4f}, "
          f"-u_p / U_SN = {m['settling_over_sn']:.4f} (U_SN = {m['u_sn']:.6f}, "
          f"forcing {run['scene']['ibm']['forcing']})")
    return 0


def cmd_near_wall(args) -> int:
    import pandas as pd

    from .studies.near_wall import table

    rows = table(args.dirs)
    df = pd.DataFrame(rows).drop(columns=["box"]).assign(
        box=["x".join(f"{b:g}" for b in r["box"]) for r in rows])
    if args.csv:
        df.to_csv(args.csv, index=False)
    cols = [c for c in df.columns if c.endswith(("_resolved", "_lubricated", "_exact"))
            or c.endswith("_error")]
    with pd.option_context("display.width", 200, "display.max_columns", 40):
        print(df[["run", "motion", "gap", "cells_per_diameter", "box", "wall_clearance",
                  "marker_retraction", *cols]]
              .to_string(index=False, float_format=lambda v: f"{v:.4f}"))
    return 0


def cmd_bench(args) -> int:
    from . import bench

    _set_threads(args.threads)
    if args.what == "fluid-step":
        bench.fluid_step(args.cells, args.threads, args.steps, args.batches)
    elif args.what == "collisions":
        bench.collisions_cost(args.particles, args.threads, args.steps, args.batches)
    elif args.what == "startup":
        bench.startup(args.cells, args.threads, args.fixed_steps, args.cfl)
    elif args.what == "paper-step":
        bench.scene_step(args.scene, args.threads, args.steps, args.batches, args.set or [])
    elif args.what == "stream":
        bench.stream(args.cells, args.threads)
    elif args.what == "cold-start":
        bench.cold_start(args.scene, args.set or [])
    elif args.what == "bed-scaling":
        import numba

        limit = numba.config.NUMBA_NUM_THREADS
        if args.compare_threads is not None and not 1 <= args.compare_threads <= limit:
            raise ValueError(f"--compare-threads: {args.compare_threads} (allowed: 1 to {limit})")
        bench.bed_scaling(args.counts, args.threads, args.steps, args.batches,
                          compare_threads=args.compare_threads)
    return 0


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line (exit status 2), like every other bad input."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {' '.join(message.split())} "
                                  f"(see {self.prog} --help)\n")


def parser() -> argparse.ArgumentParser:
    p = _Parser(prog="rollsphere", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run one scene")
    r.add_argument("scene", help="scene file (YAML)")
    r.add_argument("--out", help="output folder (run.h5, run.xmf, summary.json); one run at a "
                   "time writes into a folder (a lock file, DIR/.rollsphere.lock)")
    r.add_argument("--set", action="append", metavar="KEY.PATH=VALUE",
                   help="override a scene value (repeatable), e.g. --set time.cfl=0.25")
    r.add_argument("--threads", type=int, default=1, help="numba and FFT threads (default 1)")
    r.add_argument("--resume", action="store_true", help="continue from OUT/checkpoint.h5")
    r.add_argument("--force", action="store_true",
                   help="overwrite an existing run in OUT; try a scene larger than the free memory")
    r.add_argument("--dry-run", action="store_true",
                   help="check the scene, print cells, steps and the memory estimate; run nothing")
    r.add_argument("--quiet", action="store_true", help="no progress bar, no final line")
    r.set_defaults(func=cmd_run)

    s = sub.add_parser("summary", help="print DIR/summary.json")
    s.add_argument("dir")
    s.set_defaults(func=cmd_summary)

    bu = sub.add_parser("budgets", help="stress budgets of a run: DIR/budgets.h5 and CSV tables")
    bu.add_argument("dir")
    bu.add_argument("--window", type=int, default=None,
                    help="last steps to integrate over (default: all recorded)")
    bu.set_defaults(func=cmd_budgets)

    fg = sub.add_parser("figures", help="the paper's figures (PNG and PDF) of a run with budgets")
    fg.add_argument("dir")
    fg.add_argument("--out", required=True)
    fg.set_defaults(func=cmd_figures)

    fs = sub.add_parser("frozen-state-forces",
                        help="particle forces at several CFL numbers from one flow state "
                             "(docs/ibm_time_accuracy.md)")
    fs.add_argument("scene", help="scene file (YAML)")
    fs.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="scene override")
    fs.add_argument("--t0", type=float, default=1.0, help="time of the shared state (solver units)")
    fs.add_argument("--cfl0", type=float, default=0.25, help="CFL number up to t0 (default 0.25)")
    fs.add_argument("--cfl", type=float, nargs="+", default=[0.5, 0.25, 0.125, 0.0625],
                    help="CFL numbers to continue at")
    fs.add_argument("--settle", type=float, default=0.02, help="time before the window")
    fs.add_argument("--window", type=float, default=0.1, help="averaging window")
    fs.set_defaults(func=cmd_frozen_state_forces)

    ss = sub.add_parser("settling-slip",
                        help="slip of a settling sphere over the Schiller-Naumann velocity "
                             "(docs/validation_ibm.md)")
    ss.add_argument("dir", help="run folder (DIR/run.h5)")
    ss.set_defaults(func=cmd_settling_slip)

    nw = sub.add_parser("near-wall",
                        help="force and torque coefficients of near-wall runs against the exact "
                             "Stokes values (docs/validation_near_wall.md)")
    nw.add_argument("dirs", nargs="+", help="run folders of studies.near_wall scenes")
    nw.add_argument("--csv", help="also write the table here")
    nw.set_defaults(func=cmd_near_wall)

    w = sub.add_parser("warm", help="compile a scene's kernels into numba's cache (before a study "
                                    "fans out; a warm run spends no time compiling)")
    w.add_argument("scene", help="scene file (YAML)")
    w.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="scene override")
    w.add_argument("--threads", type=int, nargs="+", default=[1],
                   help="thread counts to compile for (1: serial kernels, more: parallel)")
    w.add_argument("--json", help="also write the jit times here")
    w.set_defaults(func=cmd_warm)

    b = sub.add_parser("bench", help="benchmarks (print timings, never fail on speed)")
    b.add_argument("what", choices=["fluid-step", "paper-step", "startup", "collisions", "stream",
                                          "cold-start", "bed-scaling"])
    b.add_argument("--counts", type=int, nargs="+", default=[1, 10, 100, 1000],
                   help="bed-scaling: numbers of grains (default 1 10 100 1000)")
    b.add_argument("--particles", type=int, default=100, help="collisions: number of particles")
    b.add_argument("--fixed-steps", type=int, default=None,
                   help="startup: number of equal steps (default 110)")
    b.add_argument("--cfl", type=float, default=None, help="startup: CFL-based steps instead")
    b.add_argument("--scene", default="config/scenes/paper.yaml",
                   help="scene for paper-step and cold-start (default config/scenes/paper.yaml)")
    b.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="scene override")
    b.add_argument("--cells", type=int, default=48, help="N for an N^3 grid (default 48)")
    b.add_argument("--threads", type=int, default=1)
    b.add_argument("--compare-threads", type=int, default=None, metavar="T",
                   help="bed-scaling: also step each bed on T threads, A/B in one process")
    b.add_argument("--steps", type=int, default=10, help="steps per timed batch")
    b.add_argument("--batches", type=int, default=5, help="timed batches (the median is reported)")
    b.set_defaults(func=cmd_bench)
    return p


def main(argv=None) -> int:
    from .io import OutputWriteError, RunFileError
    from .io.checkpoint import CheckpointError
    from .scene import SceneError
    from .dynamics.timestep import BlowUpError

    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except (SceneError, RunFileError, CheckpointError, ValueError) as exc:
        print(f"rollsphere: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BlowUpError as exc:
        print(f"rollsphere: {exc}", file=sys.stderr)
        return EXIT_BLOW_UP
    except OutputWriteError as exc:
        print(f"rollsphere: error: {exc}", file=sys.stderr)
        return EXIT_WRITE_FAILED
    except OSError as exc:  # a write outside the atomic writers (a folder, the lock file)
        name = f"{exc.filename}: " if exc.filename else ""
        print(f"rollsphere: error: {name}cannot write ({exc.strerror or exc})", file=sys.stderr)
        return EXIT_WRITE_FAILED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""The SLURM profile on a real SLURM (issue 12).

A private single-node cluster (munged, slurmctld and slurmd from the Debian packages, on localhost,
state, spool, logs and the munge socket in a temporary folder) is started for this module and
stopped after it. Part of the quick config (a job of every submitted rule, ``SLURM_TARGETS``) runs
through `snakemake --executor slurm --workflow-profile workflow/profiles/slurm` in one copy of the
workflow and the whole of it locally (`-c2`) in another; the tables, the summaries and the run.h5
files of the part must be the same in both, and every non-local job must have
gone through SLURM (the job ids snakemake was given, the controller's job-completion records, one
plugin log per job).

What the test cluster changes on the command line, and why (the committed profile is used as is):
- `--slurm-status-command squeue`: the test cluster has no slurmdbd, so `sacct` (the plugin's
  default status command) answers "accounting storage is disabled"; MinJobAge=600 keeps finished
  jobs visible to squeue.
- `--slurm-init-seconds-before-status-checks 1` (default 40) and `--slurm-keep-successful-logs`:
  less waiting, and the per-job logs kept for the check below.

The plugin's job step strips every SLURM_* variable (SLURM_CONF too) before it calls `srun`
inside the job, so srun reads the default /etc/slurm/slurm.conf: the fixture writes its config
there as well (marked, removed at teardown) and refuses to run where a slurm.conf of a real
cluster is in the way.
"""
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import types
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest
from workflow_support import copy_workflow, job_counts

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
QUICK = "results/quick"
APT_PACKAGES = ("slurm-wlm", "munge")  # slurm-wlm: slurmctld + slurmd + the client commands
DAEMONS = ("munged", "slurmctld", "slurmd")
CLIENTS = ("sinfo", "squeue", "sbatch", "srun", "scancel", "scontrol")
SYSTEM_CONF = Path("/etc/slurm/slurm.conf")
MARKER = "# rollsphere tests/test_slurm.py: a private test cluster; removed after the test"
PARTITION = "rstest"
# rules the profile's comment says are submitted (the others are local rules)
REMOTE_RULES = {"warm", "simulate", "budgets", "figures", "stability_cases"}
SLURM_FLAGS = ["--slurm-status-command", "squeue",
               "--slurm-init-seconds-before-status-checks", "1",
               "--slurm-keep-successful-logs"]
# differ by nature between two runs: wall times, and what is derived from them
TIME_TABLES = {"benchmarks.csv", "benchmarks_per_rule.csv"}   # per-job run times and memory
TIME_COLUMNS = re.compile(r"^(wall_time_s|cost_s|jit_s|setup_s)$|_pareto$")  # times; the Pareto front of cost
SUMMARY_TIME_KEYS = {"wall_time_s", "timing"}
SEARCH_PATH = os.pathsep.join([os.environ.get("PATH", ""), "/usr/sbin", "/usr/bin", "/sbin"])


def _which(name):
    return shutil.which(name, path=SEARCH_PATH)


def _tail(path, n=40):
    try:
        lines = Path(path).read_text(errors="replace").splitlines()
    except OSError as exc:
        return f"({path}: {exc})"
    return "\n".join(lines[-n:])


# ----------------------------------------------------------------------------------------------
# prerequisites


def _install_slurm():
    """None when munged, slurmctld, slurmd and the clients are there (installing them with apt-get
    when root), else the reason they are not."""
    missing = [b for b in DAEMONS + CLIENTS if not _which(b)]
    if not missing:
        return None
    if os.geteuid() != 0 or not _which("apt-get"):
        return (f"SLURM is not installed ({', '.join(missing)} missing) and cannot be installed "
                f"here (needs root and apt-get: apt-get install {' '.join(APT_PACKAGES)})")
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    for cmd in (["apt-get", "update", "-q"],
                ["apt-get", "install", "-y", "-q", "--no-install-recommends", *APT_PACKAGES]):
        try:
            res = subprocess.run(cmd, check=False, capture_output=True, text=True, env=env,
                                 timeout=600)
        except subprocess.TimeoutExpired:
            return f"SLURM cannot be installed: `{' '.join(cmd)}` took more than 600 s"
        if res.returncode != 0:
            last = (res.stderr.strip() or res.stdout.strip()).splitlines()[-1:] or [""]
            return f"SLURM cannot be installed: `{' '.join(cmd)}` failed: {last[0]}"
    missing = [b for b in DAEMONS + CLIENTS if not _which(b)]
    if missing:
        return f"installed {' '.join(APT_PACKAGES)} but {', '.join(missing)} still missing"
    return None


def _skip_reason():
    try:
        import snakemake_executor_plugin_slurm  # noqa: F401
    except ImportError:
        return ("snakemake-executor-plugin-slurm is not installed "
                "(pip install 'snakemake-executor-plugin-slurm>=2.8,<3')")
    if os.geteuid() != 0:
        return "a private SLURM cluster needs root (slurmd starts the jobs)"
    if SYSTEM_CONF.exists() and not SYSTEM_CONF.read_text(errors="replace").startswith(MARKER):
        return (f"{SYSTEM_CONF} of another SLURM cluster exists; srun inside the plugin's jobs "
                "would read it, so the private test cluster is not started here")
    return _install_slurm()


# ----------------------------------------------------------------------------------------------
# the cluster


def _free_ports(n):
    socks = []
    try:
        for _ in range(n):
            s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            s.bind(("127.0.0.1", 0))
            socks.append(s)
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


class Cluster:
    """munged + slurmctld + slurmd of one node on localhost, everything under `self.dir`."""

    def __init__(self):
        # not under pytest's tmp_path: munged wants every folder above its socket searchable by all
        self.dir = Path(tempfile.mkdtemp(prefix="rollsphere-slurm-", dir="/tmp"))
        self.dir.chmod(0o755)
        self.node = socket.gethostname().split(".")[0]
        self.conf = self.dir / "slurm.conf"
        self.jobcomp = self.dir / "jobcomp.txt"
        self.procs = {}  # name -> Popen, in start order
        self.wrote_system_conf = False
        self.env = {k: v for k, v in os.environ.items()
                    if not k.startswith(("SLURM_", "SBATCH_", "SRUN_", "SQUEUE_", "SINFO_"))}
        self.env["SLURM_CONF"] = str(self.conf)

    def log(self, name):
        return self.dir / f"{name}.log"

    def write_config(self):
        out = subprocess.run([_which("slurmd"), "-C"], check=False, capture_output=True,
                             text=True, timeout=30).stdout
        hw = dict(re.findall(r"(\w+)=(\S+)", out))
        self.cpus = int(hw.get("CPUs", os.cpu_count() or 1))
        self.memory = int(int(hw.get("RealMemory", 2000)) * 0.95)  # a bit below the reported
        ctld_port, slurmd_port = _free_ports(2)
        d = self.dir
        for sub in ("state", "spool"):
            (d / sub).mkdir()
        text = f"""{MARKER}
ClusterName=rollsphere
SlurmctldHost={self.node}(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={slurmd_port}
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={d}/munge.socket
SlurmUser=root
SlurmdUser=root
StateSaveLocation={d}/state
SlurmdSpoolDir={d}/spool
SlurmctldPidFile={d}/slurmctld.pid
SlurmdPidFile={d}/slurmd.pid
SlurmctldLogFile={self.log('slurmctld')}
SlurmdLogFile={self.log('slurmd')}
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc={self.jobcomp}
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
MpiDefault=none
ReturnToService=2
MinJobAge=600
NodeName={self.node} NodeAddr=127.0.0.1 CPUs={self.cpus} RealMemory={self.memory} State=UNKNOWN
PartitionName={PARTITION} Nodes={self.node} Default=YES MaxTime=INFINITE State=UP
"""
        self.conf.write_text(text)
        # srun inside a job has no SLURM_CONF (the plugin's job step drops it): the default path
        SYSTEM_CONF.parent.mkdir(parents=True, exist_ok=True)
        SYSTEM_CONF.write_text(text)
        self.wrote_system_conf = True
        key = d / "munge.key"
        key.write_bytes(os.urandom(1024))
        key.chmod(0o600)

    def _start(self, name, cmd):
        with open(self.dir / f"{name}.out", "w") as out:
            self.procs[name] = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT,
                                                stdin=subprocess.DEVNULL, env=self.env,
                                                start_new_session=True)

    def _wait(self, what, ready, timeout):
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            for name, p in self.procs.items():
                if p.poll() is not None:
                    self.fail(f"{name} exited with status {p.returncode} while waiting for {what}")
            if ready():
                return
            time.sleep(0.2)
        self.fail(f"{what}: not within {timeout} s")

    def fail(self, msg):
        logs = "\n".join(f"--- {p.name}\n{_tail(p)}" for p in sorted(self.dir.glob("*.log"))
                         + sorted(self.dir.glob("*.out")))
        pytest.fail(f"private SLURM cluster: {msg}\n{logs}", pytrace=False)

    def stuck_job(self):
        """A pending job that this node can never start (more CPUs or memory than it has)."""
        res = subprocess.run([_which("squeue"), "-h", "-t", "PD", "-o", "%i %r"], check=False,
                             capture_output=True, text=True, env=self.env, timeout=20)
        for line in res.stdout.splitlines():
            jobid, _, reason = line.partition(" ")
            if reason in ("PartitionConfig", "BadConstraints", "PartitionNodeLimit"):
                return f"SLURM job {jobid} can never start on this node (reason {reason})"
        return None

    def sinfo_state(self):
        res = subprocess.run([_which("sinfo"), "-h", "-n", self.node, "-o", "%T"], check=False,
                             capture_output=True, text=True, env=self.env, timeout=20)
        return res.stdout.strip()

    def start(self):
        self.write_config()
        d = self.dir
        self._start("munged", [_which("munged"), "-F", f"--key-file={d}/munge.key",
                               f"--socket={d}/munge.socket", f"--pid-file={d}/munged.pid",
                               f"--log-file={self.log('munged')}", f"--seed-file={d}/munged.seed"])
        self._wait("the munge socket", (d / "munge.socket").exists, 20)
        self._start("slurmctld", [_which("slurmctld"), "-D", "-f", str(self.conf)])
        self._start("slurmd", [_which("slurmd"), "-D", "-f", str(self.conf), "-N", self.node])
        self._wait(f"node {self.node} idle in sinfo", lambda: self.sinfo_state() == "idle", 90)

    def stop(self):
        if "slurmctld" in self.procs and self.procs["slurmctld"].poll() is None:
            # jobs left by a failed run: cancel them (and their processes) on this cluster only
            subprocess.run([_which("scancel"), "--full", "--partition", PARTITION], check=False,
                           capture_output=True, env=self.env, timeout=30)
            time.sleep(1)
        for name in reversed(list(self.procs)):
            p = self.procs[name]
            if p.poll() is None:
                p.terminate()
                try:
                    p.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait(timeout=10)
        if self.wrote_system_conf and SYSTEM_CONF.exists() and \
                SYSTEM_CONF.read_text(errors="replace").startswith(MARKER):
            SYSTEM_CONF.unlink()
        shutil.rmtree(self.dir, ignore_errors=True)


@pytest.fixture(scope="module")
def slurm():
    reason = _skip_reason()
    if reason:
        pytest.skip(reason)
    cluster = Cluster()
    try:
        cluster.start()
        yield cluster
    finally:
        cluster.stop()


# ----------------------------------------------------------------------------------------------
# the two runs


class Run:
    """`python -m snakemake ARGS` in CWD, started now, output in a file."""

    def __init__(self, cwd, args, env=None):
        self.cwd, self.args = Path(cwd), list(args)
        self.out = self.cwd / "snakemake.out"
        self.t0 = time.perf_counter()
        with open(self.out, "w") as fh:
            self.proc = subprocess.Popen([sys.executable, "-m", "snakemake", *self.args],
                                         cwd=self.cwd, stdout=fh, stderr=subprocess.STDOUT,
                                         stdin=subprocess.DEVNULL, env=env)

    def wait(self, timeout, watch=None):
        """Until the run ends (killed after `timeout` s, or when `watch()` returns a reason)."""
        t_end = time.monotonic() + timeout
        self.stopped = None
        while self.proc.poll() is None:
            if time.monotonic() > t_end:
                self.stopped = f"still running after {timeout:.0f} s"
            elif watch is not None:
                self.stopped = watch()
            if self.stopped:
                self.proc.kill()
                break
            time.sleep(2)
        self.returncode = self.proc.wait()
        self.elapsed = time.perf_counter() - self.t0
        self.text = self.out.read_text(errors="replace")
        return self


def _shared_local_run(request):
    """The local quick run: the session fixture `quick` of tests/conftest.py (shared with
    tests/test_workflow.py, so the quick study runs once), or None without it."""
    try:
        work, res = request.getfixturevalue("quick")
    except pytest.FixtureLookupError:
        return None
    return types.SimpleNamespace(cwd=Path(work), returncode=res.returncode, elapsed=res.elapsed,
                                 text=res.stdout + res.stderr)


# the part of the quick study run through SLURM: a job of every submitted rule (warm, simulate,
# budgets, figures, stability_cases) and two tables of local rules on top of them, half the quick
# study's jobs; its files are compared with the same files of the whole local quick run
SLURM_TARGETS = [f"{QUICK}/tables/convergence_time.csv", f"{QUICK}/tables/stability.csv",
                 f"{QUICK}/figures/paper/cpd8_cfl0.5_rho2.1/fig1b.png",
                 *(f"{QUICK}/runs/paper/cpd8_cfl{c}_rho2.1/budget_residuals.txt" for c in ("0.25", "0.125"))]


@pytest.fixture(scope="module")
def runs(slurm, tmp_path_factory, request):
    """Part of the quick config through SLURM (``SLURM_TARGETS``) and the whole of it locally, side
    by side (the local run fills the time the SLURM run waits for its status checks)."""
    slurm_dir = copy_workflow(tmp_path_factory.mktemp("slurm"))
    t0 = time.monotonic()
    remote = Run(slurm_dir, ["--executor", "slurm", "--workflow-profile", "workflow/profiles/slurm",
                             "--configfile", "config/quick.yaml", *SLURM_FLAGS, *SLURM_TARGETS],
                 env=slurm.env)
    try:
        local = _shared_local_run(request)
        if local is None:
            local = Run(copy_workflow(tmp_path_factory.mktemp("local")),
                        ["-c2", "--configfile", "config/quick.yaml"])
            local.wait(900 - (time.monotonic() - t0))
    finally:
        remote.wait(900 - (time.monotonic() - t0), watch=slurm.stuck_job)
    assert local.returncode == 0, f"local run failed:\n{local.text[-5000:]}"
    why = remote.stopped or f"exit status {remote.returncode}"
    assert remote.returncode == 0 and not remote.stopped, (
        f"SLURM run failed ({why}):\n"
        f"{remote.text[-6000:]}\n--- slurmctld.log\n"
        f"{_tail(slurm.log('slurmctld'))}\n--- slurmd.log\n{_tail(slurm.log('slurmd'))}")
    print(f"\nlocal run {local.elapsed:.0f} s, SLURM run {remote.elapsed:.0f} s (side by side)")
    return local, remote


def _jobcomp(path):
    """The controller's job-completion records: SLURM job id -> {field: value}."""
    jobs = {}
    for line in Path(path).read_text().splitlines():
        rec = dict(re.findall(r"(\w+)=(\S*)", line))
        if "JobId" in rec:
            jobs[rec["JobId"]] = rec
    return jobs


def _flatten(d, prefix=""):
    if isinstance(d, dict):
        out = {}
        for k, v in d.items():
            out.update(_flatten(v, f"{prefix}{k}."))
        return out
    if isinstance(d, list):
        out = {}
        for i, v in enumerate(d):
            out.update(_flatten(v, f"{prefix}{i}."))
        return out
    return {prefix[:-1]: d}


def _bits(ds):
    """A dataset as (dtype, shape, bytes): equal only when bitwise equal."""
    data = np.asarray(ds[()])
    raw = repr(data.tolist()).encode() if data.dtype.kind == "O" else data.tobytes()
    return str(data.dtype), data.shape, raw


def _datasets(h5):
    names = []
    h5.visititems(lambda name, obj: names.append(name) if isinstance(obj, h5py.Dataset) else None)
    return sorted(names)


# ----------------------------------------------------------------------------------------------
# the checks


def test_every_submitted_job_went_through_slurm(slurm, runs):
    _, remote = runs
    text = remote.text
    stats = job_counts(first=True, text=text)
    submitted = re.findall(r"Job (\d+) has been submitted with SLURM jobid (\d+) "
                           r"\(log: (\S+)\)", text)
    assert submitted, text[-3000:]
    per_rule = {}
    for _, _, log in submitted:
        rule = re.search(r"/rule_(\w+)/", log).group(1)
        per_rule[rule] = per_rule.get(rule, 0) + 1
    # every job of a non-local rule submitted once (no retries), no local rule submitted
    assert set(per_rule) == REMOTE_RULES, per_rule
    assert per_rule == {r: stats[r] for r in REMOTE_RULES}, (per_rule, stats)
    for rule in set(stats) - REMOTE_RULES:
        assert re.search(rf"^localrule {rule}:", text, re.MULTILINE), rule
    # the controller ran each of them to COMPLETED on our node, one CPU each
    records = _jobcomp(slurm.jobcomp)
    run_uuid = re.search(r"SLURM run ID: (\S+)", text).group(1)
    for _, slurm_id, log in submitted:
        rec = records.get(slurm_id)
        assert rec is not None, f"SLURM job {slurm_id} not in {slurm.jobcomp}"
        assert rec["JobState"] == "COMPLETED", rec
        assert rec["Name"] == run_uuid and rec["NodeList"] == slurm.node, rec
        assert rec["Partition"] == PARTITION and rec["ProcCnt"] == "1", rec
        # one plugin log per job (kept by --slurm-keep-successful-logs), written inside the job
        job_log = Path(log)
        assert job_log.is_file(), job_log
        assert f"Host: {slurm.node}" in job_log.read_text(errors="replace")
    logs = list((remote.cwd / ".snakemake" / "slurm_logs").rglob("*.log"))
    assert len(logs) == len(submitted)
    assert len(records) == len(submitted)  # nothing else ran on the cluster


def test_tables_are_the_same_as_a_local_run(runs):
    local, remote = runs
    ta, tb = local.cwd / QUICK / "tables", remote.cwd / QUICK / "tables"
    names = sorted(p.name for p in tb.glob("*.csv"))
    assert set(names) <= {p.name for p in ta.glob("*.csv")}, names
    compared = [n for n in names if n not in TIME_TABLES]
    assert {"convergence_time.csv", "convergence_time_orders.csv", "stability.csv"} <= set(compared)
    for name in compared:
        a = pd.read_csv(ta / name, keep_default_na=False)
        b = pd.read_csv(tb / name, keep_default_na=False)
        assert list(a.columns) == list(b.columns), name
        drop = [c for c in a.columns if TIME_COLUMNS.search(c)]
        a, b = a.drop(columns=drop), b.drop(columns=drop)
        # runtime_error.csv is sorted by cost (a time): compare rows in the order of their keys
        keys = [c for c in ("run", "sweep", "inner_fluid", "cfl", "density_ratio", "quantity")
                if c in a.columns]
        if keys:
            a = a.sort_values(keys, kind="stable").reset_index(drop=True)
            b = b.sort_values(keys, kind="stable").reset_index(drop=True)
        if not a.equals(b):
            diff = [c for c in a.columns if not a[c].equals(b[c])]
            pytest.fail(f"{name}: columns {diff} differ between the local and the SLURM run\n"
                        f"{a[diff].compare(b[diff])}")


def test_summaries_and_run_files_are_bitwise_the_same(runs):
    local, remote = runs
    summaries = sorted((remote.cwd / QUICK / "runs").glob("*/*/summary.json"))
    assert len(summaries) == 3  # the time sweep
    for sb in summaries:
        rel = sb.relative_to(remote.cwd)
        sa = local.cwd / rel
        a, b = _flatten(json.loads(sa.read_text())), _flatten(json.loads(sb.read_text()))
        for k in SUMMARY_TIME_KEYS:  # flattened: "timing" is "timing.setup_s", ...
            for d in (a, b):
                for key in [key for key in d if key == k or key.startswith(k + ".")]:
                    d.pop(key)
        assert a == b, (rel, {k: (a.get(k), b.get(k)) for k in set(a) | set(b)
                              if a.get(k) != b.get(k)})
        assert a["threads"] == 1
        ha, hb = sa.with_name("run.h5"), sb.with_name("run.h5")
        with h5py.File(ha, "r") as fa, h5py.File(hb, "r") as fb:
            names = _datasets(fa)
            assert names == _datasets(fb), rel
            assert {"fields/u", "fields/v", "fields/w", "fields/p"} <= set(names)
            for n in names:
                assert _bits(fa[n]) == _bits(fb[n]), (rel, n)
            assert fa.attrs["threads"] == fb.attrs["threads"] == 1
    # the budgets and stability cases ran under SLURM too
    for pattern in ("runs/*/*/budget_*.csv", "stability/*.csv"):
        files = sorted((remote.cwd / QUICK).glob(pattern))
        assert files, pattern
        for fb in files:
            fa = local.cwd / fb.relative_to(remote.cwd)
            if fa.parent.name == "stability":
                a = pd.read_csv(fa, keep_default_na=False).drop(columns=["wall_time_s"],
                                                                 errors="ignore")
                b = pd.read_csv(fb, keep_default_na=False).drop(columns=["wall_time_s"],
                                                                 errors="ignore")
                assert a.equals(b), fa.relative_to(local.cwd)
            else:
                assert fa.read_bytes() == fb.read_bytes(), fa.relative_to(local.cwd)

"""The warm worker of the run jobs (analysis/workflow/warm.py, its client analysis/workflow/warm_client.py): a
run handed to it writes bitwise the arrays of a run in its own process, one worker serves
every job, an edit of the code makes a new one, a failing run fails its job, and a killed
job takes its run with it."""

import io
import json
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from analysis.workflow import warm, warm_client
from sph.problem.catalogue import problem

CLIENT = [sys.executable, "-S", os.path.join(warm.ROOT, "analysis", "warm_client.py"), "run"]
SPECS = {
    "plate": {**problem("paper_2d"), "nx": 20, "operator": "corrected", "t_end": 0.01},
    "disk": {
        **problem("disk_mode"),
        "nx": 16,
        "operator": "corrected",
        "ghosts": "wall",
        "particles": "relaxed",
        "t_end": 0.005,
    },
}


@pytest.fixture(scope="module")
def worker_dir(tmp_path_factory):
    """A worker of this module's own (SPH_WARM_DIR), stopped at the end."""
    base = tmp_path_factory.mktemp("warm")
    yield base
    for sock in base.glob("*.sock"):
        try:
            os.kill(warm_client.request(sock, {"kind": "ping"})["worker"], signal.SIGTERM)
        except OSError:
            pass


def job(spec, out, env_dir, warm_on=True, background=False):
    env = {**os.environ, "SPH_WARM_DIR": str(env_dir), "SPH_WARM": "1" if warm_on else "0"}
    args = CLIENT + [
        "--spec",
        json.dumps(spec),
        "--output",
        str(out.with_suffix(".npz")),
        "--log",
        str(out.with_suffix(".log")),
        "--study",
        "s",
        "--run-id",
        out.name,
    ]
    if background:
        return subprocess.Popen(args, env=env)
    return subprocess.run(args, env=env, timeout=900).returncode


def arrays(path):
    with np.load(path) as data:
        return {k: data[k] for k in data.files if data[k].dtype.kind in "fiub"}


@pytest.mark.parametrize("name", sorted(SPECS))
def test_a_forked_run_writes_the_arrays_of_its_own_process(name, worker_dir, tmp_path):
    assert job(SPECS[name], tmp_path / "forked", worker_dir) == 0
    assert job(SPECS[name], tmp_path / "plain", worker_dir, warm_on=False) == 0
    assert "in fork" in (tmp_path / "forked.log").read_text()
    assert "own process: SPH_WARM=0" in (tmp_path / "plain.log").read_text()
    forked, plain = arrays(tmp_path / "forked.npz"), arrays(tmp_path / "plain.npz")
    assert forked.keys() == plain.keys() and "u" in forked
    for key in forked:
        assert np.array_equal(forked[key], plain[key], equal_nan=True), key


def test_one_worker_serves_every_job(worker_dir, tmp_path):
    for i in range(3):
        assert job(SPECS["plate"], tmp_path / f"run{i}", worker_dir) == 0
    lines = [(tmp_path / f"run{i}.log").read_text() for i in range(3)]
    found = [re.search(r"in fork (\d+) of the warm worker (\d+)", text) for text in lines]
    assert all(found)
    assert len({m.group(2) for m in found}) == 1  # one worker
    assert len({m.group(1) for m in found}) == 3  # a fork per run


def test_a_failing_run_fails_its_job(worker_dir, tmp_path):
    assert job({"nx": 8, "no_such_key": 1}, tmp_path / "bad", worker_dir) == 1
    assert "no_such_key" in (tmp_path / "bad.log").read_text()


def test_a_killed_job_kills_its_run(worker_dir, tmp_path):
    long = {**SPECS["plate"], "nx": 40, "t_end": 5.0, "dt": 1e-5}
    client = job(long, tmp_path / "long", worker_dir, background=True)
    log = tmp_path / "long.log"
    deadline = time.monotonic() + 120
    while not (log.exists() and "in fork" in log.read_text()):
        assert time.monotonic() < deadline and client.poll() is None
        time.sleep(0.05)
    child = int(re.search(r"in fork (\d+)", log.read_text()).group(1))
    client.kill()
    client.wait()
    deadline = time.monotonic() + 10
    while _alive(child):
        assert time.monotonic() < deadline, "the run outlived its job"
        time.sleep(0.05)


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


def test_the_key_follows_the_code(tmp_path):
    for package in warm.SOURCES:
        (tmp_path / package).mkdir()
    source = tmp_path / "sph" / "solver.py"
    source.write_text("x = 1\n")
    key = warm.source_key(tmp_path)
    assert warm.source_key(tmp_path) == key
    source.write_text("x = 2\n")  # same size, new time
    os.utime(source, ns=(time.time_ns() + 10**9,) * 2)
    assert warm.source_key(tmp_path) != key


def test_the_key_follows_the_installed_distributions(tmp_path, monkeypatch):
    """A plugin installed (or upgraded, or removed) is code a run may load."""
    for package in warm.SOURCES:
        (tmp_path / package).mkdir()
    site = tmp_path / "site"
    site.mkdir()
    monkeypatch.syspath_prepend(str(site))
    key = warm.source_key(tmp_path)
    (site / "sph_plugin_example-0.1.0.dist-info").mkdir()
    assert warm.source_key(tmp_path) != key


def test_an_edit_of_the_code_hands_the_jobs_to_a_new_worker(tmp_path):
    """A worker whose sources changed since its imports answers the next job ``stale`` and
    quits; the client starts a worker of the new code, which runs the job."""
    source = os.path.join(warm.ROOT, "analysis", "environment.yaml")
    before = os.stat(source)
    workers = []
    try:
        for i in range(2):
            assert job(SPECS["plate"], tmp_path / f"run{i}", tmp_path) == 0
            found = re.search(r"warm worker (\d+)", (tmp_path / f"run{i}.log").read_text())
            workers.append(int(found.group(1)))
            os.utime(source, ns=(before.st_atime_ns, time.time_ns() + 10**9))  # an edit
        assert workers[0] != workers[1]
        deadline = time.monotonic() + 10
        while _alive(workers[0]):  # the stale one quits once its runs are done
            assert time.monotonic() < deadline, "the stale worker did not quit"
            time.sleep(0.05)
    finally:
        os.utime(source, ns=(before.st_atime_ns, before.st_mtime_ns))
        for pid in workers:
            if _alive(pid):
                os.kill(pid, signal.SIGTERM)


def test_the_key_survives_a_source_it_cannot_read(tmp_path):
    """An editor's lock link to nowhere (.#solver.py) or a file gone mid-walk is a change
    of the sources, not an error that would stop the worker and its runs."""
    for package in warm.SOURCES:
        (tmp_path / package).mkdir()
    (tmp_path / "sph" / "solver.py").write_text("x = 1\n")
    key = warm.source_key(tmp_path)
    os.symlink(tmp_path / "nowhere", tmp_path / "sph" / ".#solver.py")
    assert warm.source_key(tmp_path) != key


def test_the_worker_refuses_a_request_it_does_not_know(worker_dir, tmp_path, monkeypatch):
    assert job(SPECS["plate"], tmp_path / "run", worker_dir) == 0  # a worker runs
    (sock,) = worker_dir.glob("*.sock")
    reply = warm_client.request(sock, {"kind": "runn"})
    assert "unknown request 'runn'" in reply["error"]
    monkeypatch.setenv("SPH_WARM_DIR", str(worker_dir))
    with pytest.raises(ConnectionError, match="refused the job"):
        warm_client.submit({"kind": "runn"}, start=False)


def test_a_socket_path_too_long_runs_the_job_in_its_own_process(tmp_path):
    deep = tmp_path / ("d" * 100)
    deep.mkdir()
    assert job(SPECS["plate"], tmp_path / "long", deep) == 0
    text = (tmp_path / "long.log").read_text()
    assert "own process: no warm worker" in text and "SPH_WARM_DIR" in text
    assert not list(deep.glob("*.sock"))


def test_the_client_imports_only_what_the_interpreter_has_built_in():
    """The run job's process starts without site-packages and imports neither json nor
    argparse nor hashlib (their imports cost more than the rest of its work)."""
    code = (
        "import sys; sys.path.insert(0, sys.argv[1]); import warm_client; "
        "print(' '.join(sorted(sys.modules)))"
    )
    out = subprocess.run(
        [sys.executable, "-S", "-c", code, os.path.join(warm.ROOT, "analysis")],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert "warm_client" in out
    assert not {"json", "argparse", "hashlib", "socket", "numpy", "re"} & set(out)


@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["serve"],
        ["run", "--spec", "{}"],
        ["run", "--spec", "{}", "--output", "a", "--log", "b", "--x", "1"],
        ["run", "--spec", "{}", "--output", "a", "--log", "b", "--threads", "two"],
    ],
)
def test_the_client_refuses_a_malformed_job(argv, tmp_path):
    done = subprocess.run(
        CLIENT[:3] + argv,
        capture_output=True,
        text=True,
        env={**os.environ, "SPH_WARM_DIR": str(tmp_path)},
    )
    assert done.returncode != 0 and "usage:" in done.stderr
    assert not list(tmp_path.glob("*.sock"))  # and started no worker


def test_a_job_environment_does_not_change_the_workers_numba(tmp_path, monkeypatch):
    """numba rereads NUMBA_NUM_THREADS when it compiles: a job environment with another
    value (or none, numba's default: the CPU count) must not make that fail. A worker of
    its own with an empty numba cache, so that Crank-Nicolson's solve (not in the warm-up)
    is compiled in the fork."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("NUMBA_NUM_THREADS", "3")
    spec = {**SPECS["plate"], "integrator": "crank_nicolson", "dt": 1e-3}
    try:
        assert job(spec, tmp_path / "cn", tmp_path) == 0
        assert "in fork" in (tmp_path / "cn.log").read_text()
        with np.load(tmp_path / "cn.npz") as data:
            assert str(data["status"]) == "ok", (tmp_path / "cn.log").read_text()
    finally:
        for sock in tmp_path.glob("*.sock"):
            os.kill(warm_client.request(sock, {"kind": "ping"})["worker"], signal.SIGTERM)


def _other_name():
    """The interpreter under another of its names (python, python3, python3.X) in its bin
    directory, as a venv and most installs have them."""
    here = sys.executable
    names = ("python", "python3", f"python{sys.version_info.major}.{sys.version_info.minor}")
    others = [
        os.path.join(os.path.dirname(here), name)
        for name in names
        if name != os.path.basename(here)
    ]
    same = [
        o for o in others if os.path.exists(o) and os.path.realpath(o) == os.path.realpath(here)
    ]
    assert same, f"{here} has no other name among {names}"
    return same[0]


def test_the_socket_is_one_per_checkout_and_environment_by_any_name_of_its_interpreter(
    tmp_path, monkeypatch
):
    path = warm_client.socket_path()
    assert warm_client.environment_key(str(tmp_path)) != warm_client.environment_key()
    other = _other_name()
    monkeypatch.setattr(sys, "executable", other)
    assert warm_client.socket_path() == path
    monkeypatch.setattr(sys, "executable", str(tmp_path / "bin" / "python"))  # another one
    assert warm_client.socket_path() != path
    monkeypatch.setattr(sys, "executable", other)
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))  # other packages: plugins, maybe
    assert warm_client.socket_path() != path


def test_the_key_reads_the_versions_importlib_metadata_reads():
    from importlib import metadata

    versions = warm.installed_versions(warm.VERSIONED + ("no_such_package",))
    assert versions == {
        **{p: metadata.version(p) for p in warm.VERSIONED},
        "no_such_package": "none",
    }


SCRIPT = """
import os, sys
sys.path.insert(0, {root!r})
from analysis.workflow import warm
if os.environ.get(warm.IN_WORKER) != "1":
    warm.run_script({log!r}, start={start!r})
    raise SystemExit(7)  # no worker took it
import pandas  # imported by the worker already
print("written by", os.getpid())
open({out!r}, "w").write(str(os.getppid()))
if os.environ.get("FAIL"):
    raise ValueError("asked to fail")
"""


def script_job(tmp_path, worker_dir, python=sys.executable, start=False, **env):
    script = tmp_path / "job.py"
    log, out = tmp_path / "job.log", tmp_path / "out.txt"
    script.write_text(SCRIPT.format(root=str(warm.ROOT), log=str(log), out=str(out), start=start))
    rc = subprocess.run(
        [str(python), str(script)],
        timeout=900,
        env={**os.environ, "SPH_WARM_DIR": str(worker_dir), **env},
    ).returncode
    return rc, log, out


def test_a_script_job_runs_in_a_fork_of_the_worker_and_returns_its_code(worker_dir, tmp_path):
    empty = tmp_path / "no_worker"
    empty.mkdir()
    rc, log, out = script_job(tmp_path, empty)  # a script job starts no worker: runs here
    assert rc == 7 and not list(empty.glob("*.sock"))
    assert job(SPECS["plate"], tmp_path / "run", worker_dir) == 0  # a run job starts one
    rc, log, out = script_job(tmp_path, worker_dir)
    (sock,) = worker_dir.glob("*.sock")
    assert rc == 0 and int(out.read_text()) == warm_client.request(sock, {"kind": "ping"})["worker"]
    assert "written by" in log.read_text()
    rc, log, out = script_job(tmp_path, worker_dir, FAIL="1")
    assert rc == 1 and "ValueError: asked to fail" in log.read_text()
    rc, log, out = script_job(tmp_path, worker_dir, SPH_WARM="0")  # workers off: runs here
    assert rc == 7


def test_a_script_job_started_by_another_name_of_the_interpreter_finds_the_worker(
    worker_dir, tmp_path
):
    """Snakemake starts a script job with its own sys.executable (a venv's bin/python3, the
    shebang of bin/snakemake), a run job's shell with ``python``: one worker serves both."""
    assert job(SPECS["plate"], tmp_path / "run", worker_dir) == 0
    rc, log, out = script_job(tmp_path, worker_dir, python=_other_name())
    assert rc == 0 and "written by" in log.read_text()


def test_a_script_job_that_asks_starts_a_worker(tmp_path):
    """The maps' job (``start_worker``) starts the worker it then runs in."""
    rc, log, out = script_job(tmp_path, tmp_path, start=True)
    (sock,) = tmp_path.glob("*.sock")
    worker = warm_client.request(sock, {"kind": "ping"})["worker"]
    try:
        assert rc == 0 and int(out.read_text()) == worker
    finally:
        os.kill(worker, signal.SIGTERM)


def test_the_warm_up_loads_every_kernel_the_runs_call():
    """After the worker's warm-up, a run on a lattice (translation layout) and on jittered
    particles (plain), explicit and Crank-Nicolson, compiles no new stage or rate kernel:
    a fork would otherwise load it anew (or, on a cold cache, compile it) every run."""
    import sph
    from sph.integrate import sparse

    warm.warm_up(io.StringIO())
    kernels = {
        **{("stage", *k): f for k, f in sparse.STAGE.items()},
        **{("rate", *k): f for k, f in sparse.RATE.items()},
    }
    before = {k: len(f.signatures) for k, f in kernels.items()}
    layouts = set()
    for jitter in (0.0, 0.2):
        for integrator in ("heun", "crank_nicolson"):
            spec = {
                **problem("paper_2d"),
                "nx": 30,
                "jitter": jitter,
                "integrator": integrator,
                "dt": 1e-4,
                "t_end": 6e-4,
            }
            assert sph.run(spec, progress=False).status == "ok"
            layouts.add(
                sparse.kernel_matrix(sph.solver.build_system(sph.parse_spec(spec))[2].A).layout
            )
    assert layouts == {"translation", "plain"}
    assert {k: len(f.signatures) for k, f in kernels.items()} == before
    assert all(
        before[kind, layout, False] == 1 for kind in ("stage", "rate") for layout in sparse.LAYOUTS
    )

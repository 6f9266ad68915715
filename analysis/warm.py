"""A warm worker for the workflow's run jobs: start-up paid once per machine, not per run.

A run job (rule ``run_sph``) is ``python analysis/warm.py run ...``, a client that imports
only the standard library. A serial run goes to a worker process on the same machine over
a Unix socket: the worker has imported the solver and loaded numba's compiled functions
once (``warm_up``: every layout's serial stage and rate kernels, tiny runs of every
registered operator and kernel, and the wall treatments), and runs each job in a fork of
itself. A job then costs a fork instead of the ~1 s of imports and numba loading a fresh
process pays (``python -m analysis.bench``, case ``warm_worker``). Every run is still its
own Snakemake job: its own output, log and rerun, and the SLURM profile's group jobs are
unchanged (a group job's members share the worker of their node).

* Script jobs: a one-thread Snakemake script job (tables, figures, the report) hands its
  script file to a running worker too (``run_script``, called by
  ``analysis.workflow.start``; it starts none):
  the worker has imported pandas, matplotlib and the analysis modules (SCRIPT_MODULES)
  and runs the script as ``__main__`` in a fork, with the job's directory, environment
  and log; the job's process exits with the fork's code.
* Fork safety: numba's OpenMP threading layer aborts a fork once its threads have started,
  so the worker uses numba's ``workqueue`` layer. Only one-thread runs go to the worker;
  a threaded run runs in the job's own process, as a plain ``python`` would.
* No stale code: the socket's name carries a hash of the interpreter, the versions of
  numpy and numba and every source file of the project (path, size, modification time);
  an edit starts a new worker and the old one exits when idle (``IDLE_S``).
* Equal results: a run through the worker writes bitwise the arrays a plain process
  writes (tests/test_warm.py).
* No silent loss: a worker that cannot start, or ``SPH_WARM=0``, makes the job run in
  its own process, and the job's log says so.
"""

from __future__ import annotations

import argparse
import fcntl
import hashlib
import json
import os
import signal
import socket
import sys
import time

# The client (a run job's process) imports only light standard modules: no pathlib and no
# tempfile, whose imports took longer than the rest of its work (docs/performance.md).
ROOT = os.path.dirname(os.path.dirname(os.path.realpath(__file__)))
SOURCES = ("sph", "reference", "analysis")
# The worker's numba and BLAS settings, kept in every fork whatever the job's environment:
# numba rereads its environment when it compiles, and refuses a thread count that differs
# from the one its pool was launched with.
WORKER_ENV = {"NUMBA_THREADING_LAYER": "workqueue", "NUMBA_NUM_THREADS": "1",
              "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
# What the forks of a script job need imported: the table, figure and report modules,
# pandas and matplotlib with them, and Snakemake's script preamble.
SCRIPT_MODULES = ("analysis.figures", "analysis.tables", "analysis.report", "snakemake.script")
IN_WORKER = "SPH_WARM_CHILD"  # set in a fork of the worker: its job runs there
IDLE_S = 120.0  # a worker with no job for this long exits
START_TIMEOUT_S = 1800.0  # a cold numba cache compiles every warm-up function first
REQUEST_TIMEOUT_S = 10.0


VERSIONED = ("numpy", "numba", "scipy")


def installed_versions(packages=VERSIONED) -> dict[str, str]:
    """package -> version of the first ``<package>-<version>.dist-info`` on sys.path (where
    ``importlib.metadata`` looks too; it takes longer to import than a run job's client
    takes for everything else); "none" for a package not found."""
    found: dict[str, str] = {}
    for entry in sys.path:
        try:
            names = os.listdir(entry or ".")
        except OSError:
            continue
        for name in names:
            package, _, version = name.removesuffix(".dist-info").partition("-")
            if name.endswith(".dist-info") and package.lower() in packages:
                found.setdefault(package.lower(), version)
    return {package: found.get(package, "none") for package in packages}


def source_key(root: str | os.PathLike = ROOT) -> str:
    """A hash of what a run's result depends on besides its spec: the interpreter (its
    environment and version, by whichever name it was started), the versions of numpy,
    numba and scipy, and every source file of the project (path, size, mtime)."""
    digest = hashlib.sha1()
    # Snakemake runs a script job with its own sys.executable (a venv's bin/python3, from
    # the shebang of bin/snakemake), a run job's shell with `python`: one environment, whose
    # names may be links or (venv --copies) copies of one binary
    digest.update(f"{sys.prefix}\0{sys.base_prefix}\0{sys.version}\0".encode())
    for package, version in installed_versions().items():
        digest.update(f"{package}={version}\0".encode())
    root = os.fspath(root)
    for package in SOURCES:
        files = []
        for folder, subfolders, names in os.walk(os.path.join(root, package)):
            subfolders[:] = [d for d in subfolders if d != "__pycache__"]
            files += [os.path.join(folder, name) for name in names if name.endswith((".py", ".yaml"))]
        for path in sorted(files):
            stat = os.stat(path)
            digest.update(f"{os.path.relpath(path, root)}\0{stat.st_size}\0"
                          f"{stat.st_mtime_ns}\0".encode())
    return digest.hexdigest()[:16]


def temporary_dir() -> str:
    """``tempfile.gettempdir()`` without importing tempfile where it is plain: the first
    of $TMPDIR, $TEMP, $TMP and /tmp that is a writable directory (absolute), else
    tempfile's own answer."""
    for folder in (*(os.environ.get(name) for name in ("TMPDIR", "TEMP", "TMP")), "/tmp"):
        if folder and os.path.isdir(folder) and os.access(folder, os.W_OK | os.X_OK):
            return os.path.abspath(folder)
    import tempfile

    return tempfile.gettempdir()


def socket_path(key: str | None = None) -> str:
    """The worker's socket: $SPH_WARM_DIR (else the temporary directory) / one per user and
    source key."""
    base = os.environ.get("SPH_WARM_DIR") or temporary_dir()
    return os.path.join(base, f"sph-warm-{os.getuid()}-{key or source_key()}.sock")


# --- the client: a run job ------------------------------------------------------------


def _request(path: str, message: dict) -> dict:
    """Send one request to the worker at ``path`` and wait for its one-line reply."""
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as conn:
        conn.connect(os.fspath(path))
        conn.sendall(json.dumps(message).encode() + b"\n")
        reply = conn.makefile("rb").readline()
    if not reply:
        raise ConnectionError("the worker closed the connection without a reply")
    return json.loads(reply)


def _connectable(path: str) -> bool:
    try:
        _request(path, {"kind": "ping"})
        return True
    except OSError:
        return False


def ensure_worker(path: str) -> None:
    """Start the worker for ``path`` unless one answers there; one client starts it (a
    file lock), the others wait for it. Raises OSError if it does not come up."""
    if _connectable(path):
        return
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(f"{path}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if _connectable(path):
            return
        import subprocess

        log = open(f"{path}.log", "w")
        worker = subprocess.Popen([sys.executable, os.path.realpath(__file__), "serve",
                                   str(path)], stdin=subprocess.DEVNULL, stdout=log,
                                  stderr=subprocess.STDOUT, start_new_session=True)
        started = time.monotonic()
        while not _connectable(path):
            if worker.poll() is not None:
                raise OSError(f"the warm worker exited with {worker.returncode}; its log: "
                              f"{path}.log")
            if time.monotonic() - started > START_TIMEOUT_S:
                worker.kill()
                raise OSError(f"the warm worker did not start in {START_TIMEOUT_S:.0f} s")
            time.sleep(0.05)


def run_here(job: dict, reason: str) -> int:
    """The run in this process (a threaded run, or no worker): the plain path."""
    from analysis.workflow import log_to, thread_env

    thread_env(job["threads"])
    log_to(job["log"])
    import logging

    logging.getLogger("analysis.warm").info("run in the job's own process: %s", reason)
    from analysis.runner import run_one

    run_one(job["spec"], job["output"], job["study"], job["run_id"])
    return 0


def _submit(request: dict, start: bool = True) -> dict:
    """Hand ``request`` to this machine's worker (started if none answers and ``start``)
    and wait for its reply; OSError if no worker takes it."""
    path = socket_path()
    request = {**request, "cwd": os.getcwd(), "env": dict(os.environ)}
    try:
        return _request(path, request)
    except (FileNotFoundError, ConnectionRefusedError):  # no worker yet: start one
        if not start:
            raise
        ensure_worker(path)
        return _request(path, request)


def run_job(job: dict) -> int:
    """A run job: through the warm worker if it is serial and workers are allowed."""
    if job["threads"] > 1:
        return run_here(job, f"{job['threads']} threads")
    if os.environ.get("SPH_WARM", "1") == "0":
        return run_here(job, "SPH_WARM=0")
    try:
        reply = _submit({"kind": "run", **job})
    except OSError as err:
        return run_here(job, f"no warm worker ({err})")
    return int(reply["rc"])


def run_script(log: str | None) -> None:
    """A one-thread Snakemake script job (``analysis.workflow.start``): this process's
    script file run again in a fork of the worker, which has imported pandas, matplotlib
    and the analysis modules (SCRIPT_MODULES); this process then exits with its exit code.
    Returns, for the job to go on here, if workers are off (SPH_WARM=0) or none is running:
    a script job starts none (the run jobs do), so that a single job on a cluster node, or
    one that needs no run at the start of a build, does not wait for a worker's warm-up."""
    if os.environ.get("SPH_WARM", "1") == "0":
        return
    try:
        reply = _submit({"kind": "script", "script": os.path.abspath(sys.argv[0]), "log": log},
                        start=False)
    except OSError:
        return
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(int(reply["rc"]))


# --- the worker ------------------------------------------------------------------------


def warm_specs() -> list[dict]:
    """Tiny runs that load the compiled functions of the common paths: every registered
    operator in 1D to 3D, every kernel, the phantom and wall treatments of a box, and a
    disk's mirror and wall ghosts on relaxed particles (the stage and rate kernels of
    every layout, which such tiny runs do not all reach, ``warm_up`` loads directly)."""
    from sph.catalogue import problem
    from sph.kernels import KERNELS
    from sph.operators import OPERATORS

    base = {"t_end": 2e-4, "dt": 1e-4, "integrator": "euler"}
    specs = []
    for name in ("paper_1d", "paper_2d", "cube_3d"):
        for operator in OPERATORS:
            specs.append({**problem(name), "nx": 8, "operator": operator, **base})
    for kernel in KERNELS:
        specs.append({**problem("paper_2d"), "nx": 8, "kernel": kernel, **base})
    for ghosts in ("mirror", "wall"):
        specs.append({**problem("disk_mode"), "nx": 12, "operator": "corrected",
                      "ghosts": ghosts, "particles": "relaxed", **base})
    return specs


def warm_up(log) -> None:
    import sph
    from sph.sparse import load_serial_kernels

    started = time.perf_counter()
    load_serial_kernels()
    for spec in warm_specs():
        try:
            sph.run(spec)
        except Exception as err:  # a warm-up that fails only leaves its functions cold
            log.write(f"warm-up run {spec.get('description', '')!r}: {err}\n")
    log.write(f"warm-up: {len(warm_specs())} runs in {time.perf_counter() - started:.1f} s\n")
    log.flush()


def _child(request: dict) -> None:
    """In the fork: the job's directory and environment, one thread, then its run or its
    script (``_run``, ``_script``); exits with the job's code."""
    code = 1
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        os.chdir(request["cwd"])
        os.environ.clear()
        os.environ.update({**request["env"], **WORKER_ENV, IN_WORKER: "1"})
        import numba

        numba.set_num_threads(1)
        (_run if request["kind"] == "run" else _script)(request)
        code = 0
    except SystemExit as stop:
        code = stop.code if isinstance(stop.code, int) else int(stop.code is not None)
    except BaseException:  # noqa: BLE001 (the job's log gets the traceback)
        import traceback

        traceback.print_exc()
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


def _run(request: dict) -> None:
    from analysis.runner import run_one
    from analysis.workflow import fork_log

    fork_log(request["log"], "run")
    run_one(request["spec"], request["output"], request["study"], request["run_id"])


def _script(request: dict) -> None:
    """The job's script as ``__main__``, its log as stdout and stderr until
    ``analysis.workflow.start`` takes it over (a script that fails before leaves its
    traceback there)."""
    import runpy

    if request["log"]:
        os.makedirs(os.path.dirname(os.path.abspath(request["log"])), exist_ok=True)
        log = os.open(request["log"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        os.dup2(log, 1)
        os.dup2(log, 2)
    sys.argv = [request["script"]]
    runpy.run_path(request["script"], run_name="__main__")


def serve(path: str) -> None:
    """Listen at ``path``; fork a child per run, reply with its exit code; exit when idle."""
    os.environ.update(WORKER_ENV)  # workqueue: fork-safe (module docstring)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))  # exit through the finally below
    sys.path.insert(0, ROOT)
    import importlib

    import analysis.runner  # noqa: F401  (imported once, for every fork)

    for module in SCRIPT_MODULES:
        importlib.import_module(module)

    warm_up(sys.stdout)
    import selectors

    _remove(path)
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    listener.bind(str(path))
    listener.listen(64)
    # a run's end wakes the loop at once (SIGCHLD to a wake-up socket), not at its next
    # timeout: the reply, and with it the job's end, is not held back
    wake, woken = socket.socketpair()
    wake.setblocking(False)
    woken.setblocking(False)
    signal.set_wakeup_fd(wake.fileno(), warn_on_full_buffer=False)
    signal.signal(signal.SIGCHLD, lambda *_: None)
    selector = selectors.DefaultSelector()
    selector.register(listener, selectors.EVENT_READ)
    selector.register(woken, selectors.EVENT_READ)
    children: dict[int, socket.socket] = {}
    last_job = time.monotonic()
    try:
        while children or time.monotonic() - last_job < IDLE_S:
            for key, _ in selector.select(timeout=1.0):
                if key.fileobj is woken:
                    _drain(woken)
                elif key.fileobj is listener:
                    conn, _ = listener.accept()
                    pid = _answer(conn, (listener, wake, woken), children)
                    if pid:
                        children[pid] = conn
                        selector.register(conn, selectors.EVENT_READ, pid)
                elif not key.fileobj.recv(1):  # the job was killed: so is its run
                    os.kill(key.data, signal.SIGTERM)
            while children:
                pid, status = os.waitpid(-1, os.WNOHANG)
                if pid == 0:
                    break
                conn = children.pop(pid)
                selector.unregister(conn)
                _reply(conn, {"rc": os.waitstatus_to_exitcode(status), "worker": os.getpid()})
                last_job = time.monotonic()
    finally:
        for pid in children:  # a stopped worker stops its runs
            os.kill(pid, signal.SIGTERM)
        _remove(path)


def _remove(path: str) -> None:
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass


def _drain(sock: socket.socket) -> None:
    try:
        while sock.recv(4096):
            pass
    except BlockingIOError:
        pass


def _reply(conn: socket.socket, message: dict) -> None:
    try:
        conn.sendall(json.dumps(message).encode() + b"\n")
    except OSError:
        pass
    conn.close()


def _answer(conn: socket.socket, own: tuple, children: dict) -> int:
    """Read one request: a ping is answered at once, a run forks; returns the child's pid.
    ``own``: the worker's sockets, which a child closes."""
    conn.settimeout(REQUEST_TIMEOUT_S)
    try:
        request = json.loads(conn.makefile("rb").readline())
    except (OSError, ValueError):
        conn.close()
        return 0
    if request.get("kind") not in ("run", "script"):
        _reply(conn, {"rc": 0, "worker": os.getpid()})
        return 0
    pid = os.fork()
    if pid == 0:
        signal.set_wakeup_fd(-1)
        signal.signal(signal.SIGCHLD, signal.SIG_DFL)
        for other in (*own, *children.values()):
            other.close()
        conn.close()
        _child(request)
    return pid


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("run", help="one run job of the workflow")
    run.add_argument("--spec", required=True, help="the run spec, as JSON")
    run.add_argument("--output", required=True)
    run.add_argument("--log", required=True)
    run.add_argument("--study", default="")
    run.add_argument("--run-id", default="")
    run.add_argument("--threads", type=int, default=1)
    serve_cmd = commands.add_parser("serve", help="the worker (started by a run job)")
    serve_cmd.add_argument("socket")
    commands.add_parser("key", help="print this machine's worker socket")
    args = parser.parse_args(argv)
    if args.command == "serve":
        serve(args.socket)
        return 0
    if args.command == "key":
        print(socket_path())
        return 0
    job = {"spec": json.loads(args.spec), "output": args.output, "log": args.log,
           "study": args.study, "run_id": args.run_id, "threads": args.threads}
    return run_job(job)


if __name__ == "__main__":
    sys.path.insert(0, ROOT)
    sys.exit(main())

"""The warm worker of the workflow's jobs: start-up paid once per machine, not per run.

A run job (rule ``run_sph``) is ``python -S analysis/workflow/warm_client.py run ...``, a client
that imports only os, sys, marshal and _socket. A serial run goes to a worker
process on the same machine over a Unix socket: the worker has imported the solver and
loaded numba's compiled functions once (``warm_up``: every layout's serial stage and rate
kernels, tiny runs of every registered operator and kernel, and the wall treatments), and
runs each job in a fork of itself. A job then costs a fork instead of the ~1 s of imports
and numba loading a fresh process pays (``python -m analysis.bench.cases``, case
``warm_worker``). Every run is still its own Snakemake job: its own output, log and rerun,
and the SLURM profile's group jobs are unchanged (a group job's members share the worker
of their node).

* Script jobs: a one-thread Snakemake script job (tables, figures, the report) hands its
  script file to a running worker too (``run_script``, called by
  ``analysis.workflow.jobs.start``): the worker has imported pandas, matplotlib and the
  analysis modules (SCRIPT_MODULES) and runs the script as ``__main__`` in a fork, with
  the job's directory, environment and log; the job's process exits with the fork's code.
  A script job starts no worker unless it asks to (``start``: a job whose runs would
  otherwise compile what the warm-up compiles, the maps and claim 7's comparison).
* Fork safety: numba's OpenMP threading layer aborts a fork once its threads have started,
  so the worker uses numba's ``workqueue`` layer. Only one-thread runs go to the worker;
  a threaded run runs in the job's own process, as a plain ``python`` would.
* No stale code: the worker notes ``source_key`` (the versions of numpy, numba and scipy,
  the installed distributions, and every source file's path, size and modification
  time) before it imports the
  project, and compares it at every job: after an edit it answers ``stale``, stops
  listening and exits once its runs are done; the client starts a new one.
* Copy-on-write: the worker freezes its objects out of the garbage collector
  (``gc.freeze``) once warm, so that a fork's collections do not write to (and copy) every
  page of the parent's objects.
* Equal results: a run through the worker writes bitwise the arrays a plain process
  writes (tests/test_warm.py).
* No silent loss: a worker that cannot start, or ``SPH_WARM=0``, makes the job run in
  its own process, and the job's log says so.
"""

from __future__ import annotations

import argparse
import gc
import hashlib
import json
import os
import signal
import socket
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.realpath(__file__))))
if ROOT not in sys.path:  # run as a script (the worker, a job in its own process)
    sys.path.insert(0, ROOT)
from analysis.workflow.warm_client import receive, send, socket_path, submit  # noqa: E402

SOURCES = ("sph", "reference", "analysis")
# The worker's numba and BLAS settings, kept in every fork whatever the job's environment:
# numba rereads its environment when it compiles, and refuses a thread count that differs
# from the one its pool was launched with.
WORKER_ENV = {
    "NUMBA_THREADING_LAYER": "workqueue",
    "NUMBA_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
}
# What the forks of a script job need imported: the table, figure and report modules,
# pandas and matplotlib with them, and Snakemake's script preamble.
SCRIPT_MODULES = (
    "analysis.figures.plots",
    "analysis.measure.tables",
    "analysis.report.page",
    "snakemake.script",
)
IN_WORKER = "SPH_WARM_CHILD"  # set in a fork of the worker: its job runs there
IDLE_S = 120.0  # a worker with no job for this long exits
REQUEST_TIMEOUT_S = 10.0


VERSIONED = ("numpy", "numba", "scipy")


def installed_versions(packages=VERSIONED) -> dict[str, str]:
    """package -> version of the first ``<package>-<version>.dist-info`` on sys.path (where
    ``importlib.metadata`` looks too, without its import); "none" for a package not found."""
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


def installed_distributions() -> list[str]:
    """The ``<name>-<version>.dist-info`` folders on sys.path: a plugin (docs/extending.md)
    installed, upgraded or removed changes what a run may load."""
    found = []
    for entry in sys.path:
        try:
            names = os.listdir(entry or ".")
        except OSError:
            continue
        found += [os.path.join(entry, name) for name in names if name.endswith(".dist-info")]
    return sorted(found)


def source_key(root: str | os.PathLike = ROOT) -> str:
    """A hash of what a run's result depends on besides its spec and the interpreter: the
    versions of numpy, numba and scipy, the installed distributions (plugins among them)
    and every source file of the project (path, size, mtime)."""
    digest = hashlib.sha1()
    for package, version in installed_versions().items():
        digest.update(f"{package}={version}\0".encode())
    for folder in installed_distributions():
        digest.update(f"{folder}\0".encode())
    root = os.fspath(root)
    for package in SOURCES:
        files = []
        for folder, subfolders, names in os.walk(os.path.join(root, package)):
            subfolders[:] = [d for d in subfolders if d != "__pycache__"]
            files += [
                os.path.join(folder, name) for name in names if name.endswith((".py", ".yaml"))
            ]
        for path in sorted(files):
            try:
                stat = os.stat(path)
                found = f"{stat.st_size}\0{stat.st_mtime_ns}"
            except OSError:  # an editor's dangling lock link, a file gone mid-walk
                found = "missing"
            digest.update(f"{os.path.relpath(path, root)}\0{found}\0".encode())
    return digest.hexdigest()[:16]


# --- the clients in a full interpreter: a job in its own process, a script job -----------


def run_here(job: dict, reason: str) -> int:
    """The run in this process (a threaded run, SPH_WARM=0, or no worker): the plain path."""
    from analysis.workflow.jobs import log_to, thread_env

    thread_env(job["threads"])
    log_to(job["log"])
    import logging

    logging.getLogger("analysis.workflow.warm").info("run in the job's own process: %s", reason)
    from analysis.workflow.runner import run_one

    run_one(job["spec"], job["output"], job["study"], job["run_id"])
    return 0


def run_script(log: str | None, start: bool = False) -> None:
    """A one-thread Snakemake script job (``analysis.workflow.jobs.start``): this process's
    script file run again in a fork of the worker, which has imported pandas, matplotlib
    and the analysis modules (SCRIPT_MODULES); this process then exits with its exit code.
    Returns, for the job to go on here, if workers are off (SPH_WARM=0), if no current
    worker is running and ``start`` is false, or if none could be started: a script job
    starts none by default (the run jobs do), so that a single job on a cluster node, or
    one that needs no compiled function at the start of a build, does not wait for a
    worker's warm-up."""
    if os.environ.get("SPH_WARM", "1") == "0":
        return
    try:
        reply = submit(
            {"kind": "script", "script": os.path.abspath(sys.argv[0]), "log": log}, start=start
        )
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
    from sph.discretise.kernels import KERNELS
    from sph.discretise.operators import OPERATORS
    from sph.problem.catalogue import problem

    base = {"t_end": 2e-4, "dt": 1e-4, "integrator": "euler"}
    specs = []
    for name in ("paper_1d", "paper_2d", "cube_3d"):
        for operator in OPERATORS:
            specs.append({**problem(name), "nx": 8, "operator": operator, **base})
    for kernel in KERNELS:
        specs.append({**problem("paper_2d"), "nx": 8, "kernel": kernel, **base})
    for ghosts in ("mirror", "wall"):
        specs.append(
            {
                **problem("disk_mode"),
                "nx": 12,
                "operator": "corrected",
                "ghosts": ghosts,
                "particles": "relaxed",
                **base,
            }
        )
    return specs


def warm_up(log) -> None:
    import sph
    from sph.integrate.sparse import load_serial_kernels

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
    from analysis.workflow.jobs import fork_log
    from analysis.workflow.runner import run_one

    fork_log(request["log"], "run")
    run_one(json.loads(request["spec"]), request["output"], request["study"], request["run_id"])


def _script(request: dict) -> None:
    """The job's script as ``__main__``, its log as stdout and stderr until
    ``analysis.workflow.jobs.start`` takes it over (a script that fails before leaves its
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
    """Listen at ``path``; fork a child per job, reply with its exit code; exit when idle,
    or, once the sources changed (``source_key``), when its runs are done."""
    key = source_key()  # before the imports: an edit during the warm-up is seen
    os.environ.update(WORKER_ENV)  # workqueue: fork-safe (module docstring)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))  # exit through the finally below
    import importlib

    import analysis.workflow.runner  # noqa: F401  (imported once, for every fork)

    for module in SCRIPT_MODULES:
        importlib.import_module(module)

    warm_up(sys.stdout)
    gc.collect()
    gc.freeze()  # the forks' collections leave the parent's pages shared
    import selectors

    _remove(path)
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    umask = os.umask(0o177)  # the socket is this user's only, from its creation
    try:
        listener.bind(str(path))
    finally:
        os.umask(umask)
    bound = _identity(path)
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
    listening = True
    try:
        while children or (listening and time.monotonic() - last_job < IDLE_S):
            for event, _ in selector.select(timeout=1.0):
                if event.fileobj is woken:
                    _drain(woken)
                elif event.fileobj is listener:
                    conn, _ = listener.accept()
                    request = _read(conn)
                    if request is None:
                        continue
                    if source_key() != key:  # an edit since this worker's imports
                        _remove(path, bound)  # while still listening: the inode is ours
                        selector.unregister(listener)
                        listener.close()
                        listening = False
                        _reply(conn, {"stale": True, "worker": os.getpid()})
                        break
                    if request.get("kind") == "ping":
                        _reply(conn, {"rc": 0, "worker": os.getpid()})
                    elif request.get("kind") not in ("run", "script"):
                        _reply(
                            conn,
                            {
                                "error": f"unknown request {request.get('kind')!r}",
                                "worker": os.getpid(),
                            },
                        )
                    else:
                        try:
                            pid = _fork(conn, request, (listener, wake, woken), children)
                        except OSError as err:  # no fork (memory, process limit): no job
                            _reply(conn, {"error": f"fork: {err}", "worker": os.getpid()})
                            continue
                        children[pid] = conn
                        selector.register(conn, selectors.EVENT_READ, pid)
                elif not event.fileobj.recv(1):  # the job was killed: so is its run
                    os.kill(event.data, signal.SIGTERM)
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
        if listening:
            _remove(path, bound)


def _identity(path: str) -> tuple[int, int]:
    stat = os.stat(path)
    return stat.st_dev, stat.st_ino


def _remove(path: str, identity: tuple[int, int] | None = None) -> None:
    """Unlink ``path`` (only if it is still the socket ``identity``, not a newer worker's)."""
    try:
        if identity is None or _identity(path) == identity:
            os.unlink(path)
    except FileNotFoundError:
        pass


def _drain(sock: socket.socket) -> None:
    try:
        while sock.recv(4096):
            pass
    except BlockingIOError:
        pass


def _read(conn: socket.socket) -> dict | None:
    """One request from a new connection, or None (closed, cut short, not a message)."""
    conn.settimeout(REQUEST_TIMEOUT_S)
    try:
        request = receive(conn)
    except (OSError, ValueError, EOFError, TypeError):
        request = None
    if not isinstance(request, dict):
        conn.close()
        return None
    return request


def _reply(conn: socket.socket, message: dict) -> None:
    try:
        send(conn, message)
    except OSError:
        pass
    conn.close()


def _fork(conn: socket.socket, request: dict, own: tuple, children: dict) -> int:
    """Fork a child for ``request``; returns its pid. ``own``: the worker's sockets, which
    the child closes."""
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
    run = commands.add_parser(
        "run",
        help="one run job in this process (the plain path of analysis/workflow/warm_client.py)",
    )
    run.add_argument("--spec", required=True, help="the run spec, as JSON")
    run.add_argument("--output", required=True)
    run.add_argument("--log", required=True)
    run.add_argument("--study", default="")
    run.add_argument("--run-id", default="")
    run.add_argument("--threads", type=int, default=1)
    run.add_argument("--reason", default="asked for", help="why it is not in a worker")
    serve_cmd = commands.add_parser("serve", help="the worker (started by a client)")
    serve_cmd.add_argument("socket")
    commands.add_parser("socket", help="print the path of this checkout's worker socket")
    args = parser.parse_args(argv)
    if args.command == "serve":
        serve(args.socket)
        return 0
    if args.command == "socket":
        print(socket_path())
        return 0
    job = {
        "spec": json.loads(args.spec),
        "output": args.output,
        "log": args.log,
        "study": args.study,
        "run_id": args.run_id,
        "threads": args.threads,
    }
    return run_here(job, args.reason)


if __name__ == "__main__":
    sys.exit(main())

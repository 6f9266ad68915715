"""A run job's process (rule ``run_sph``): the client of the warm worker (analysis/workflow/warm.py).

    python -S analysis/workflow/warm_client.py run --spec JSON --output OUT --log LOG
        [--study S] [--run-id R] [--threads N]

It imports only os, sys, marshal and _socket, and starts without site-packages (``-S``):
a job's own process costs ~23 ms of CPU on the development machine, not the ~80 ms that
argparse, json, hashlib and site took (docs/performance.md). A one-thread run goes to the
machine's worker over a Unix socket (started here if none answers); a threaded run,
``SPH_WARM=0`` or no worker is run in a process of its own: this one replaced by
``python analysis/workflow/warm.py run`` with site-packages.

* The socket: one per user, checkout and environment, named by a hash of the project's
  root, the interpreter's bin directory, its version and $PYTHONPATH (``python`` and
  ``python3`` of one venv are one environment; two clones on one venv, or a $PYTHONPATH
  that adds a plugin, get a worker each).
* No stale code: the worker checks at every job that the project's sources and packages
  are those it imported (``analysis.workflow.warm.source_key``); if not, it answers ``stale`` and
  quits, and the client starts a new worker.
* The wire: a message is a marshal'd dict behind its length (8 bytes, big-endian). Client
  and worker are one interpreter version, so marshal's format is theirs.
"""

import _socket
import marshal
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.realpath(__file__))))
WORKER = os.path.join(ROOT, "analysis", "workflow", "warm.py")
START_TIMEOUT_S = 1800.0  # a cold numba cache compiles every warm-up function first
MESSAGE_MAX = 64 << 20  # bytes: a longer length header is not one of ours
SOCKET_PATH_MAX = 107  # bytes of an AF_UNIX path (sun_path less its terminating NUL)
FLAGS = {
    "--spec": "spec",
    "--output": "output",
    "--log": "log",
    "--study": "study",
    "--run-id": "run_id",
    "--threads": "threads",
}
USAGE = (
    "usage: python -S analysis/workflow/warm_client.py run --spec JSON --output OUT --log LOG "
    "[--study S] [--run-id R] [--threads N]"
)


def environment_key(root: str = ROOT) -> str:
    """FNV-1a (64 bits) of the project's root, the interpreter's bin directory, its version
    and $PYTHONPATH (which may add plugins): one key for a checkout in an environment, by
    whichever name the interpreter was started."""
    text = (
        f"{root}\0{os.path.dirname(os.path.abspath(sys.executable))}\0{sys.version}"
        f"\0{os.environ.get('PYTHONPATH', '')}"
    )
    value = 0xCBF29CE484222325
    for byte in text.encode():
        value = ((value ^ byte) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return f"{value:016x}"


def temporary_dir() -> str:
    """``tempfile.gettempdir()`` without importing tempfile where it is plain: the first
    of $TMPDIR, $TEMP, $TMP and /tmp that is a writable directory (absolute), else
    tempfile's own answer."""
    for folder in (*(os.environ.get(name) for name in ("TMPDIR", "TEMP", "TMP")), "/tmp"):
        if folder and os.path.isdir(folder) and os.access(folder, os.W_OK | os.X_OK):
            return os.path.abspath(folder)
    import tempfile

    return tempfile.gettempdir()


def socket_path() -> str:
    """The worker's socket: $SPH_WARM_DIR (else the temporary directory) / one per user,
    checkout and environment. OSError if the path is too long for a Unix socket."""
    base = os.path.abspath(os.environ.get("SPH_WARM_DIR") or temporary_dir())
    path = os.path.join(base, f"sph-warm-{os.getuid()}-{environment_key()}.sock")
    if len(os.fsencode(path)) > SOCKET_PATH_MAX:
        raise OSError(
            f"the worker's socket path {path!r} is longer than a Unix socket's "
            f"{SOCKET_PATH_MAX} bytes: set SPH_WARM_DIR to a shorter directory"
        )
    return path


# --- the wire ---------------------------------------------------------------------------


def send(conn, message: dict) -> None:
    data = marshal.dumps(message)
    conn.sendall(len(data).to_bytes(8, "big") + data)


def receive(conn) -> dict | None:
    """The next message on ``conn``; None if the other end closed it first."""
    head = _exactly(conn, 8)
    if head is None:
        return None
    size = int.from_bytes(head, "big")
    if size > MESSAGE_MAX:
        raise ValueError(f"a message of {size} bytes: not one of this protocol's")
    data = _exactly(conn, size)
    if data is None:
        raise ConnectionError("the connection closed inside a message")
    return marshal.loads(data)


def _exactly(conn, size: int) -> bytes | None:
    data = b""
    while len(data) < size:
        chunk = conn.recv(size - len(data))
        if not chunk:
            return None
        data += chunk
    return data


def request(path: str, message: dict) -> dict:
    """Send one request to the worker at ``path`` and wait for its reply."""
    conn = _socket.socket(_socket.AF_UNIX, _socket.SOCK_STREAM)
    try:
        conn.connect(os.fspath(path))
        send(conn, message)
        reply = receive(conn)
    finally:
        conn.close()
    if reply is None:
        raise ConnectionError("the worker closed the connection without a reply")
    return reply


# --- starting a worker and handing it a job ----------------------------------------------


def _connectable(path: str) -> bool:
    """A current worker answers at ``path`` (a stale one answers ``stale`` and quits)."""
    try:
        return not request(path, {"kind": "ping"}).get("stale")
    except OSError:
        return False


def ensure_worker(path: str) -> None:
    """Start the worker for ``path`` unless one answers there; one client starts it (a
    file lock), the others wait for it. Raises OSError if it does not come up."""
    if _connectable(path):
        return
    import fcntl
    import subprocess
    import time

    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(f"{path}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if _connectable(path):
            return
        with open(f"{path}.log", "a") as log:
            worker = subprocess.Popen(
                [sys.executable, WORKER, "serve", path],
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        started = time.monotonic()
        while not _connectable(path):
            if worker.poll() is not None:
                raise OSError(
                    f"the warm worker exited with {worker.returncode}; its log: {path}.log"
                )
            if time.monotonic() - started > START_TIMEOUT_S:
                worker.kill()
                raise OSError(f"the warm worker did not start in {START_TIMEOUT_S:.0f} s")
            time.sleep(0.05)


def submit(message: dict, start: bool = True) -> dict:
    """Hand ``message`` (a run or a script) to this machine's worker, with this process's
    directory and environment, and wait for its reply. With ``start``, a worker is started
    if none answers or the one that answered was stale; OSError if no worker takes it."""
    path = socket_path()
    message = {**message, "cwd": os.getcwd(), "env": dict(os.environ)}
    try:
        reply = request(path, message)
    except (FileNotFoundError, ConnectionError):  # no worker, or one that just quit
        reply = {"stale": True}
    if reply.get("stale"):
        if not start:
            raise ConnectionError("no current warm worker")
        ensure_worker(path)
        reply = request(path, message)
        if reply.get("stale"):
            raise ConnectionError("the warm worker was stale or gone twice")
    if "error" in reply:
        raise ConnectionError(f"the warm worker refused the job: {reply['error']}")
    return reply


# --- a run job -----------------------------------------------------------------------------


def parse(argv: list[str]) -> dict:
    """The job of ``run --flag value ...`` (FLAGS); SystemExit with USAGE on a mistake."""
    if not argv or argv[0] != "run" or len(argv) % 2 == 0:
        raise SystemExit(USAGE)
    job = {"study": "", "run_id": "", "threads": "1"}
    for flag, value in zip(argv[1::2], argv[2::2]):
        if flag not in FLAGS:
            raise SystemExit(f"unknown argument {flag!r}; {USAGE}")
        job[FLAGS[flag]] = value
    if not all(key in job for key in ("spec", "output", "log")) or not job["threads"].isdecimal():
        raise SystemExit(USAGE)
    job["threads"] = int(job["threads"])
    return job


def in_own_process(argv: list[str], reason: str):
    """The plain path: this process replaced by ``analysis/workflow/warm.py run`` (site-packages,
    the solver imported), which runs the job here and logs ``reason``."""
    sys.stdout.flush()
    os.execv(sys.executable, [sys.executable, WORKER, *argv, "--reason", reason])


def main(argv: list[str]) -> int:
    job = parse(argv)
    if job["threads"] > 1:
        in_own_process(argv, f"{job['threads']} threads")
    if os.environ.get("SPH_WARM", "1") == "0":
        in_own_process(argv, "SPH_WARM=0")
    try:
        reply = submit({"kind": "run", **job})
    except OSError as err:
        in_own_process(argv, f"no warm worker ({err})")
    return int(reply["rc"])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

"""The run cache: a finished run's result, addressed by its spec and the solver's code.

A run is a pure function of its spec and of the code that solves it (the defaults it
does not name are the code's), so its result is stored under ``<cache>/<key>.npz`` with

    key = sha256(spec as canonical JSON, code version)[:24]

and a run job that finds its key there copies the result instead of solving again: a
rerun after an edit that does not touch the solver (the analysis, the figures, a study's
table) redoes no run, a study that repeats another's spec pays once, and the runs of a
job that failed half-way are kept for the rerun. The code version (``code_version``) is a
hash of every file of the ``sph`` package (its sources and ``problems.yaml``, by path and
content), the Python version, and the version of each installed distribution that the
package imports (read from its import statements) or that adds a kernel, operator, ghost
treatment or integrator to it (an entry point of ``SOLVER_GROUPS``): an edit of the
solver, an upgrade of numpy, numba, scipy, shapely or pyamg, or a plugin installed or
upgraded makes every key new, so every run that depends on them is redone. Runs that ended ``failed`` are not cached (their cause may be the
machine's, e.g. its memory).

Snakemake's own between-workflow cache (``cache: true`` with ``--cache``) keys a job by
its rule's code, parameters and inputs, which do not include the solver's modules, and
needs a shared folder set in the environment; this cache is keyed by the solver itself.
"""

from __future__ import annotations

import functools
import hashlib
import json
import logging
import os
import re
import shutil
import sys
from importlib import metadata
from pathlib import Path
from typing import Mapping

import sph

log = logging.getLogger(__name__)

PACKAGE = Path(sph.__file__).resolve().parent
CACHED_STATUSES = ("ok", "dt_above_limit", "diverged", "operator_unstable")
# the entry-point groups whose installed plugins add methods to the solver (docs/extending.md)
SOLVER_GROUPS = ("sph.kernels", "sph.operators", "sph.ghosts", "sph.integrators")


def _package_files(root: Path = PACKAGE) -> list[Path]:
    return sorted(
        p
        for p in root.rglob("*")
        if p.is_file() and p.suffix in (".py", ".yaml") and "__pycache__" not in p.parts
    )


def _plugin_distributions() -> list[str]:
    """The installed distributions with entry points in the solver's plugin groups."""
    points = metadata.entry_points()
    return sorted(
        {p.dist.name for g in SOLVER_GROUPS for p in points.select(group=g) if p.dist is not None}
    )


IMPORT = re.compile(r"^\s*(?:import|from)\s+([A-Za-z_]\w*)", re.M)


def _imported_distributions(files: list[Path]) -> list[str]:
    """The installed distributions that the modules in ``files`` import: the top-level
    names their import statements begin with (a line-start match; a stray match only adds
    a version to the hash), mapped by ``importlib.metadata``."""
    names = set()
    for path in files:
        if path.suffix == ".py":
            names.update(IMPORT.findall(path.read_text()))
    owners = metadata.packages_distributions()
    return sorted({dist for name in names for dist in owners.get(name, ())})


@functools.cache
def code_version(root: Path = PACKAGE) -> str:
    """sha256 of the solver's files (path and content), the Python version, and the
    versions of the distributions it imports and of the plugins that add methods to it;
    computed once a process."""
    files = _package_files(root)
    digest = hashlib.sha256(sys.version.encode())
    for path in files:
        digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    for dist in _imported_distributions(files) + _plugin_distributions():
        digest.update(f"{dist}=={metadata.version(dist)}\0".encode())
    return digest.hexdigest()[:24]


def code_stamp(root: Path = PACKAGE) -> str:
    """A hash of the solver's files' paths, sizes and modification times: cheap, and the
    same as long as no file was touched, so a job planned with ``code_version`` takes
    that version when its stamp is the plan's (``job_code``)."""
    digest = hashlib.sha256()
    for path in _package_files(root):
        stat = path.stat()
        digest.update(f"{path.relative_to(root)}\0{stat.st_size}\0{stat.st_mtime_ns}\0".encode())
    return digest.hexdigest()[:24]


def job_code(planned: tuple[str, str] | None) -> str:
    """The code version a job's runs are keyed by: the planned (version, stamp) while the
    files are untouched since planning, else computed from the files (an edit during the
    build is keyed by the code that runs)."""
    if planned is not None and code_stamp() == planned[1]:
        return planned[0]
    return code_version()


def run_key(spec: Mapping, code: str) -> str:
    """The cache key of a run: its spec (as the study expanded it; a default is part of
    the code) and the code version."""
    text = json.dumps(spec, sort_keys=True) + "\0" + code
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def fetch(cache: Path, key: str, output: Path, study: str, run_id: str) -> bool:
    """Put the cached result of ``key`` at ``output`` as the run ``study/run_id``; False
    when there is none (or it cannot be read: it is then solved again)."""
    path = Path(cache) / f"{key}.npz"
    if not path.exists():
        return False
    try:
        result = sph.Result.load(path)
    except (OSError, ValueError, KeyError) as err:
        log.warning("run cache entry %s unreadable (%s): solving again", path, err)
        return False
    if (result.meta.get("study"), result.meta.get("run_id")) == (study, run_id):
        _copy(path, Path(output))
    else:
        result.meta["study"], result.meta["run_id"] = study, run_id
        result.save(output)
    return True


def staging(cache: Path, key: str) -> Path:
    """Where a run of ``key`` writes its result before ``keep`` places it."""
    return Path(cache) / f".{key}.{os.getpid()}.npz"


def keep(cache: Path, key: str, result: sph.Result, staged: Path, output: Path) -> None:
    """The result a run wrote at ``staged``: into the cache under ``key``, then at
    ``output`` (so an output never exists without its cache entry); a failed run goes to
    ``output`` alone."""
    if result.status not in CACHED_STATUSES:
        Path(output).parent.mkdir(parents=True, exist_ok=True)
        os.replace(staged, output)
        return
    path = Path(cache) / f"{key}.npz"
    os.replace(staged, path)
    _copy(path, Path(output))


def _copy(source: Path, target: Path) -> None:
    """A hard link where the file system allows (the two names share the bytes; a result
    is replaced, never rewritten in place), else a copy; whole or none either way."""
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.{os.getpid()}")
    try:
        os.link(source, tmp)
    except OSError:
        shutil.copyfile(source, tmp)
    os.replace(tmp, target)

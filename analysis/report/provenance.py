"""Where and from what the report was built: the date, the project's git commit, the
config files, the results root, the package versions and the machine."""

from __future__ import annotations

import datetime
import os
import platform
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Sequence

PACKAGES = ("sph-diffusion", "numpy", "numba", "scipy", "py-pde", "scikit-fem", "snakemake")


def git_commit(project_dir: str | Path) -> str | None:
    """The project's short commit (``git rev-parse --short HEAD``), None without git or a
    repository."""
    try:
        proc = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=str(project_dir),
            capture_output=True,
            text=True,
            timeout=20,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    commit = proc.stdout.strip()
    return commit if proc.returncode == 0 and commit else None


def package_versions(names: Sequence[str] = PACKAGES) -> dict[str, str]:
    out = {}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def provenance(
    project_dir: str | Path,
    configfiles: Sequence[str],
    out: str,
    user_configfiles: Sequence[str] = (),
    now: datetime.datetime | None = None,
) -> dict:
    """Where and from what the report was built."""
    now = now or datetime.datetime.now().astimezone()
    commit = git_commit(project_dir)
    return {
        "date": now.isoformat(timespec="seconds"),
        "commit": commit or "not available (no git repository or no git)",
        "configfiles": list(configfiles),
        "user_configfiles": list(user_configfiles),
        "results": out,
        "packages": package_versions(),
        "machine": (
            f"{platform.platform()} ({platform.machine() or 'unknown machine'}), "
            f"{os.cpu_count() or 'unknown'} CPUs, Python {platform.python_version()}"
        ),
    }

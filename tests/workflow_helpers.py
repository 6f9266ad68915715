"""Running the project's Snakefile from a test: in a temporary working directory, with
Snakemake's plain output (no profiles/default: the tests read its job counts)."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SNAKEFILE = ROOT / "Snakefile"
SNAKEMAKE = shutil.which("snakemake", path=str(Path(sys.executable).parent)) or "snakemake"


def snakemake(
    workdir: Path,
    *args,
    check: bool = True,
    timeout: int = 600,
    env: dict | None = None,
    snakefile: Path = SNAKEFILE,
) -> subprocess.CompletedProcess:
    """``snakemake -s snakefile -d workdir --workflow-profile none *args``; with ``check``
    a failure raises with the tail of its output."""
    env = {
        **os.environ,
        **(env or {}),
        "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
    }
    proc = subprocess.run(
        [SNAKEMAKE, "-s", str(snakefile), "-d", str(workdir), "--workflow-profile", "none", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )
    if check and proc.returncode != 0:
        raise AssertionError(
            f"snakemake {' '.join(map(str, args))} failed:\n"
            f"{proc.stdout[-3000:]}\n{proc.stderr[-5000:]}"
        )
    return proc

"""A PEP 517 build backend of the standard library alone: the wheel, editable wheel or
source archive of the pure-Python packages beside this file, from the ``[project]`` table
of pyproject.toml (name, version, description, requires-python, dependencies and
entry-points)."""

from __future__ import annotations

import base64
import hashlib
import io
import re
import tarfile
import tomllib
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent


def _project() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def _stem(project: dict) -> str:
    """``name-version`` with the name normalised as wheel file names want it."""
    return f"{re.sub(r'[-_.]+', '_', project['name']).lower()}-{project['version']}"


def _metadata(project: dict) -> bytes:
    lines = ["Metadata-Version: 2.1", f"Name: {project['name']}", f"Version: {project['version']}"]
    if "description" in project:
        lines.append(f"Summary: {project['description']}")
    if "requires-python" in project:
        lines.append(f"Requires-Python: {project['requires-python']}")
    lines += [f"Requires-Dist: {requirement}" for requirement in project.get("dependencies", [])]
    return ("\n".join(lines) + "\n").encode()


def _entry_points(project: dict) -> bytes:
    text = ""
    for group, points in project.get("entry-points", {}).items():
        text += f"[{group}]\n" + "".join(f"{name} = {value}\n" for name, value in points.items())
    return text.encode()


def _sources() -> dict[str, bytes]:
    """Every .py file of the packages (folders with an __init__.py) beside this file."""
    packages = sorted(p for p in ROOT.iterdir() if (p / "__init__.py").is_file())
    return {
        path.relative_to(ROOT).as_posix(): path.read_bytes()
        for package in packages
        for path in sorted(package.rglob("*.py"))
    }


def _hash(data: bytes) -> str:
    return base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()


def _wheel(directory: str, files: dict[str, bytes]) -> str:
    project = _project()
    info = f"{_stem(project)}.dist-info"
    files = {
        **files,
        f"{info}/METADATA": _metadata(project),
        f"{info}/WHEEL": b"Wheel-Version: 1.0\nGenerator: build_backend\n"
        b"Root-Is-Purelib: true\nTag: py3-none-any\n",
        f"{info}/entry_points.txt": _entry_points(project),
    }
    record = [f"{path},sha256={_hash(data)},{len(data)}" for path, data in files.items()]
    name = f"{_stem(project)}-py3-none-any.whl"
    with zipfile.ZipFile(Path(directory) / name, "w", zipfile.ZIP_DEFLATED) as wheel:
        for path, data in files.items():
            wheel.writestr(path, data)
        wheel.writestr(f"{info}/RECORD", "\n".join(record + [f"{info}/RECORD,,"]) + "\n")
    return name


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None) -> str:
    return _wheel(wheel_directory, _sources())


def build_editable(wheel_directory, config_settings=None, metadata_directory=None) -> str:
    """``pip install -e``: a wheel whose .pth line puts this folder on sys.path."""
    return _wheel(wheel_directory, {f"{_stem(_project())}.pth": f"{ROOT}\n".encode()})


def build_sdist(sdist_directory, config_settings=None) -> str:
    project = _project()
    files = {
        "PKG-INFO": _metadata(project),
        "pyproject.toml": (ROOT / "pyproject.toml").read_bytes(),
        "build_backend.py": (ROOT / "build_backend.py").read_bytes(),
        **_sources(),
    }
    name = f"{_stem(project)}.tar.gz"
    with tarfile.open(Path(sdist_directory) / name, "w:gz") as sdist:
        for path, data in files.items():
            member = tarfile.TarInfo(f"{_stem(project)}/{path}")
            member.size = len(data)
            sdist.addfile(member, io.BytesIO(data))
    return name

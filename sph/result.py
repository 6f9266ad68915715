"""The outcome of one run (docs/run-spec.md, "Python API") and its npz round trip."""

from __future__ import annotations

import functools
import hashlib
import json
import os
import platform
import time
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import numpy as np

from sph.atomic import atomic_write

STATUSES = ("ok", "dt_above_limit", "diverged", "operator_unstable", "failed")


PACKAGES = ("sph-diffusion", "numpy", "numba", "scipy")


@functools.cache
def _versions() -> dict[str, str | None]:
    """Package versions, looked up once per process (metadata reads are file I/O)."""
    out: dict[str, str | None] = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def spec_hash(mapping: dict) -> str:
    return hashlib.sha256(json.dumps(mapping, sort_keys=True).encode()).hexdigest()[:16]


def run_meta(mapping: dict, started: float, **fields: Any) -> dict:
    """A result's meta: the spec (with its defaults) ``mapping``, its hash, the versions,
    ``fields`` and the wall time since ``started`` (a ``time.perf_counter()``)."""
    return {
        "spec": mapping,
        "spec_hash": spec_hash(mapping),
        "versions": dict(_versions()),
        **fields,
        "wall_s": time.perf_counter() - started,
    }


@dataclass
class Result:
    """The outcome of ``sph.run``.

    ``x`` (N, dim) particle positions; ``u`` (N,) the field at the final time; ``volume``
    (N,) = m / rho; ``times`` the stored times (each of the spec's ``output_times`` and the
    final time, so t = 0 only when ``output_times`` lists 0) and ``snapshots``
    (len(times), N) the field at each; ``status`` (docs/run-spec.md, "Statuses"); ``meta``:
    the spec with its defaults, dt, steps, counts, versions, wall time and ``message``;
    ``probes``: the spec's probe name -> the field there at each stored time
    (``sph.discretise.probes``); ``heat_flow``: side -> the heat leaving through it at each stored time
    (per unit depth in 2D), from the discrete operator (``sph.discretise.assembly``), with
    ``meta["heat_imbalance"]`` the relative mismatch of stored heat and flows; ``rho_c``
    (N,) the heat capacity per unit volume each particle carries, so that its heat is
    rho_c V u (with ``materials:`` the mean over its cell where an interface cuts it,
    sph.discretise.interfaces; None for a result without it); ``positions``
    (len(times), N, dim) the particles' positions at each stored time when they move
    (``velocity``; then ``x`` is where they end, and ``meta["disorder"]`` measures their
    disorder at each stored time, ``sph.motion.disorder``), else None; ``enthalpy`` and
    ``liquid_fraction`` (len(times), N) the volumetric enthalpy H and the liquid fraction f
    at each stored time of a material that changes phase (``latent_heat``,
    ``sph.nonlinear.phase``), else None. A steady run
    (``t_end: steady``) stores the one time inf.
    """

    x: np.ndarray
    u: np.ndarray
    volume: np.ndarray
    times: np.ndarray
    snapshots: np.ndarray
    status: str
    meta: dict[str, Any] = field(default_factory=dict)
    # name -> values at the stored times
    probes: dict[str, np.ndarray] = field(default_factory=dict)
    # side -> heat leaving at the stored times
    heat_flow: dict[str, np.ndarray] = field(default_factory=dict)
    rho_c: np.ndarray | None = None  # rho C per particle, as the solver took it
    positions: np.ndarray | None = None  # (times, N, dim) for moving particles
    enthalpy: np.ndarray | None = None  # (times, N) volumetric enthalpy H with a phase change
    liquid_fraction: np.ndarray | None = None  # (times, N) liquid fraction f, likewise

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write an npz atomically (``sph.atomic``): a whole file or none."""
        extra: dict[str, Any] = {} if self.rho_c is None else {"rho_c": self.rho_c}
        for name in ("positions", "enthalpy", "liquid_fraction"):
            if getattr(self, name) is not None:
                extra[name] = getattr(self, name)
        return atomic_write(
            path,
            lambda fh: np.savez(
                fh,
                x=self.x,
                u=self.u,
                volume=self.volume,
                times=self.times,
                snapshots=self.snapshots,
                status=np.array(self.status),
                meta=np.array(json.dumps(self.meta, sort_keys=True)),
                probe_names=np.array(list(self.probes), dtype=str),
                probe_values=np.array(list(self.probes.values()), dtype=float).reshape(
                    len(self.probes), len(self.times)
                ),
                flow_sides=np.array(list(self.heat_flow), dtype=str),
                flow_values=np.array(list(self.heat_flow.values()), dtype=float).reshape(
                    len(self.heat_flow), len(self.times)
                ),
                **extra,
            ),
        )

    def columns(self) -> dict[str, np.ndarray]:
        """The per-particle fields by name: x, y, z (as many as dim), volume, then u at each
        stored time (``u@t=<time>``)."""
        out = {axis: self.x[:, a] for a, axis in enumerate("xyz"[: self.x.shape[1]])}
        out["volume"] = self.volume
        out.update({f"u@t={t:.6g}": self.snapshots[k] for k, t in enumerate(self.times)})
        return out

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write :meth:`columns` as CSV, a row per particle."""
        columns = self.columns()
        table = np.column_stack(list(columns.values())) if columns else np.zeros((0, 0))
        return atomic_write(
            path,
            lambda fh: np.savetxt(
                fh, table, delimiter=",", header=",".join(columns), comments="", fmt="%.17g"
            ),
        )

    def to_vtk(self, path: str | os.PathLike[str]) -> Path:
        """Write the particles as a VTK point cloud (meshio; ``.vtu`` or ``.vtk``) with
        ``volume`` and ``u@t=...`` as point data, for ParaView."""
        import meshio

        points = np.zeros((len(self.x), 3))
        points[:, : self.x.shape[1]] = self.x
        data = {k: v for k, v in self.columns().items() if k not in ("x", "y", "z")}
        mesh = meshio.Mesh(points, [("vertex", np.arange(len(points))[:, None])], point_data=data)
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        mesh.write(path)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> "Result":
        with np.load(path, allow_pickle=False) as data:
            probes = {}
            if "probe_names" in data:  # a file without probe names holds no probes
                probes = {str(n): v for n, v in zip(data["probe_names"], data["probe_values"])}
            flows = {}
            if "flow_sides" in data:
                flows = {str(n): v for n, v in zip(data["flow_sides"], data["flow_values"])}
            return cls(
                x=data["x"],
                u=data["u"],
                volume=data["volume"],
                times=data["times"],
                snapshots=data["snapshots"],
                status=str(data["status"]),
                meta=json.loads(str(data["meta"])),
                probes=probes,
                heat_flow=flows,
                rho_c=data["rho_c"] if "rho_c" in data else None,
                positions=data["positions"] if "positions" in data else None,
                enthalpy=data["enthalpy"] if "enthalpy" in data else None,
                liquid_fraction=data["liquid_fraction"] if "liquid_fraction" in data else None,
            )

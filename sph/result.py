"""The outcome of one run (docs/run-spec.md, "Python API") and its npz round trip."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .atomic import atomic_write

STATUSES = ("ok", "dt_above_limit", "diverged", "operator_unstable")


@dataclass
class Result:
    """Real-particle positions ``x`` (N, dim), final ``u`` (N,), ``volume`` (N,) = m / rho,
    snapshot ``times`` and ``snapshots`` (n_times, N), ``status`` and ``meta``."""

    x: np.ndarray
    u: np.ndarray
    volume: np.ndarray
    times: np.ndarray
    snapshots: np.ndarray
    status: str
    meta: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def save(self, path) -> Path:
        """Write an npz atomically (``sph.atomic``): a whole file or none."""
        return atomic_write(path, lambda fh: np.savez(
            fh, x=self.x, u=self.u, volume=self.volume, times=self.times,
            snapshots=self.snapshots, status=np.array(self.status),
            meta=np.array(json.dumps(self.meta, sort_keys=True))))

    @classmethod
    def load(cls, path) -> "Result":
        with np.load(path, allow_pickle=False) as data:
            return cls(x=data["x"], u=data["u"], volume=data["volume"], times=data["times"],
                       snapshots=data["snapshots"], status=str(data["status"]),
                       meta=json.loads(str(data["meta"])))

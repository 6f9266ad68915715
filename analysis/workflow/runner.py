"""One SPH run of a study: ``sph.run(spec)`` saved to ``results/runs/<study>/<run_id>.npz``.

A run whose status is not ``ok`` (``dt_above_limit``, ``diverged``, ``operator_unstable``,
``failed``: the solver refused its particles, e.g. too few neighbours for ``corrected``)
is a result and is saved like any other. A run ``sph.run`` refuses for its size (memory,
``max_steps``) or a numerical error inside the solver is saved with status ``failed`` too,
with the error text in ``meta.message``, so one bad corner of a sweep does not stop the
study. A spec that does not parse is a configuration error and is raised.
"""

from __future__ import annotations

import json
import logging
import time
import traceback
import warnings
from pathlib import Path

import numpy as np

import sph
from sph.problem.errors import SpecError
from sph.solver import failed

log = logging.getLogger(__name__)


def run_one(spec: dict, output: str | Path, study: str = "", run_id: str = "") -> sph.Result:
    """Run ``spec`` and save the Result to ``output``; returns it."""
    started = time.perf_counter()
    parsed = sph.parse_spec(spec)  # a configuration error: raised
    try:
        with warnings.catch_warnings():  # a growing mode: its WARNING line on sph.solver says it
            warnings.simplefilter("ignore", sph.OperatorUnstableWarning)
            result = sph.run(parsed)
    except (
        SpecError,
        ArithmeticError,
        ValueError,
        np.linalg.LinAlgError,
        RuntimeError,
        MemoryError,
    ) as err:
        log.error("run %s/%s failed: %s", study, run_id, err)
        result = failed(parsed, err, started)
        result.meta["traceback"] = traceback.format_exc(limit=5)
    result.meta["study"], result.meta["run_id"] = study, run_id
    result.save(output)
    log.info(
        "%s/%s: status %s, %s particles, %s steps, dt %s, %.2f s%s",
        study,
        run_id,
        result.status,
        result.meta.get("n_particles"),
        result.meta.get("steps"),
        result.meta.get("dt"),
        result.meta.get("wall_s", 0.0),
        f" ({result.meta['message']})" if result.meta.get("message") else "",
    )
    return result


def main(argv=None) -> int:
    """``python -m analysis.workflow.runner spec.json out.npz``: one run outside the workflow."""
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("spec", help="run spec as a JSON file")
    parser.add_argument("output", help="npz to write")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(message)s")
    run_one(json.loads(Path(args.spec).read_text()), args.output)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

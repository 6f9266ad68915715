"""Rule maps: the error map and its fitted truncation model, the stability map, and their
figures (analysis.studies.maps, analysis.figures.maps)."""

import os
import sys
from pathlib import Path

os.environ.setdefault(
    "OPENBLAS_NUM_THREADS", "1"
)  # the dense eigen-solves: one thread beside numba's
sys.path.insert(0, str(Path(snakemake.scriptdir).resolve().parents[1]))  # noqa: F821
from analysis.workflow.jobs import start  # noqa: E402

smk = snakemake  # noqa: F821
log = start(smk, start_worker=True)  # its runs compile what the warm-up compiles
from analysis.figures import maps as map_figures  # noqa: E402
from analysis.studies import maps

settings = dict(smk.params.settings)
error = maps.error_map(**settings.get("error", {}))
error.to_csv(smk.output.error, index=False)
fit = maps.fit_truncation_model(error)
fit.to_csv(smk.output.fit, index=False)
stability = maps.stability_map(**settings.get("stability", {}))
stability.to_csv(smk.output.stability, index=False)
map_figures.error_heatmaps(error, Path(smk.output.error_png).with_suffix(""))
map_figures.stability_heatmap(stability, Path(smk.output.stability_png).with_suffix(""))
log.info(
    "error map %d rows, fit %d rows, stability map %d rows (%d growing cells)",
    len(error),
    len(fit),
    len(stability),
    len(maps.growing_modes(stability)),
)

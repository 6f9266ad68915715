"""Rule maps: the error map and its fitted truncation model, the stability map, and their
figures (analysis.studies.maps, analysis.figures.maps)."""

import os
from pathlib import Path

os.environ.setdefault(
    "OPENBLAS_NUM_THREADS", "1"
)  # the dense eigen-solves: one thread beside numba's
from script_job import start

smk = snakemake
log = start(smk)
from analysis.figures import maps as map_figures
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

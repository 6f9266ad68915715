"""Rule moving_figure: the figure of a study of moving particles (PNG and SVG) for the
report's "Moving particles": one run's particles at its stored times coloured by
temperature, and each method's error over time at the finest nx
(analysis.figures.motion)."""

from pathlib import Path

from script_job import start

smk = snakemake
log = start(smk)
import sph
from analysis.figures.motion import motion_figure

runs = [sph.Result.load(p) for p in smk.input.runs]
stem = Path(smk.output.png).with_suffix("")
motion_figure(runs, smk.params.reference, dict(smk.params.options), stem)
log.info("%s: %d runs drawn", smk.wildcards.study, len(runs))

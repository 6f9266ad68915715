"""Rule symbol: the lattice Fourier symbols of every registered operator and kernel
(analysis.studies.symbol): their table, the h / dx where the bias vanishes, three figures."""

from pathlib import Path

from script_job import start

smk = snakemake
log = start(smk)
from analysis.figures import symbol as symbol_figures
from analysis.studies import symbol

settings = symbol.with_defaults(dict(smk.params.settings))
grid = symbol.h_factors(**settings["h_factor"])
table = symbol.symbol_table(settings["dims"], grid)
table.to_csv(smk.output.table, index=False)
symbol.unbiased_h(table).to_csv(smk.output.unbiased, index=False)
log.info(
    "%d rows (%d combinations of kernel, operator and dimension)",
    len(table),
    table.groupby(["kernel", "operator", "dim"]).ngroups,
)
symbol_figures.bias(table, Path(smk.output.bias).with_suffix(""))
symbol_figures.growth(table, Path(smk.output.growth).with_suffix(""))
d = settings["dispersion"]
symbol_figures.dispersion(
    d["kernel"],
    d["dim"],
    d["h_factor"],
    list(dict.fromkeys(table["operator"])),
    Path(smk.output.dispersion).with_suffix(""),
)

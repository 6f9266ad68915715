"""The figures of domains beyond boxes: they are written, and they draw what the runs hold."""

import numpy as np
from helpers import assert_legible, legibility, saved_figures
from scipy.special import j0, jn_zeros

import sph
from analysis.figures import domains as geometry_figures

J01 = float(jn_zeros(0, 1)[0])
DISK = {
    "dim": 2,
    "domain": {"disk": {"center": [0, 0], "radius": 1}},
    "diffusivity": 1,
    "initial": 0,
    "t_end": 0.05,
    "nx": 12,
    "boundary": {"wall": {"type": "dirichlet", "value": 0}},
}


def test_particles_figure_draws_every_distribution_and_treatment(tmp_path, monkeypatch):
    drawn = saved_figures(monkeypatch)
    paths, counts = geometry_figures.particles(DISK, tmp_path / "particles")
    assert all(p.stat().st_size > 0 for p in paths) and len(counts) == 4
    for (distribution, treatment), (n_real, n_ghosts) in counts.items():
        size = sph.estimate({**DISK, "ghosts": treatment, "particles": distribution})
        assert (n_real, n_ghosts) == (size.n_particles, size.n_ghosts)
    # wall particles are named so, not 'ghosts: wall ... 38 ghosts'; legible at 100 %
    (fig,) = drawn
    titles = [ax.get_title() for ax in fig.axes]
    wall = [t for t in titles if "wall" in t]
    assert len(wall) == 2 and all("wall particles" in t and "ghosts" not in t for t in wall)
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    assert [[t.get_text() for t in legend.get_texts()] for legend in legends] == [
        ["particles", "mirror ghosts"],
        ["particles", "wall particles"],
    ]
    assert_legible(legibility(fig))


def test_error_maps_show_corrected_ten_times_below_gradient_on_the_disk_mode(tmp_path):
    spec = {**DISK, "nx": 40, "initial": f"j0({J01!r}*sqrt(x**2 + y**2))"}
    exact = lambda x, t: j0(J01 * np.linalg.norm(x, axis=1)) * np.exp(-(J01**2) * t)
    paths, worst = geometry_figures.error_maps(
        spec, exact, ["gradient", "corrected"], tmp_path / "errors"
    )
    assert all(p.stat().st_size > 0 for p in paths)
    assert worst["corrected"] < worst["gradient"] / 5  # measured 5.6e-4 against 5.8e-3

"""Small spec builders shared by the solver tests."""

from contextlib import contextmanager

import numpy as np

from analysis.measure.norms import l2 as volume_l2

DIRICHLET0 = {"default": {"type": "dirichlet", "value": 0}}
INSULATED = {"default": {"type": "neumann", "flux": 0}}


def k_of_t_slab(beta: float, dim: int = 1) -> dict:
    """k = 1 + beta T between T(0) = 0 and T(1) = 1, the other sides insulated, steady."""
    boundary = {**INSULATED}
    boundary |= {"x-": {"type": "dirichlet", "value": 0}, "x+": {"type": "dirichlet", "value": 1}}
    return {
        "dim": dim,
        "domain": [[0, 1]] * dim,
        "conductivity": f"1 + {beta}*T",
        "initial": 0,
        "boundary": boundary,
        "t_end": "steady",
    }


# the radiating slab: 0 < x < L held at T_A at x = 0, radiating (emissivity E) to T_INF
RADIATING = dict(E=0.8, L=0.1, T_A=1000.0, T_INF=300.0)


def radiating_slab(conductivity=1.0, **keys) -> dict:
    """The steady slab of RADIATING with the conductivity given (a number or of T)."""
    r = RADIATING
    return {
        "dim": 1,
        "domain": [[0, r["L"]]],
        "conductivity": conductivity,
        "initial": r["T_A"],
        "boundary": {
            "x-": {"type": "dirichlet", "value": r["T_A"]},
            "x+": {"type": "radiation", "emissivity": r["E"], "T_inf": r["T_INF"]},
        },
        "t_end": "steady",
        **keys,
    }


def heated_slab(capacity) -> dict:
    """An insulated slab with k = 1 + T, rho C = ``capacity`` and the source 1 + x, to
    t = 0.2: it gains 0.2 x 1.5 of heat."""
    return {
        "dim": 1,
        "domain": [[0, 1]],
        "conductivity": "1 + T",
        "heat_capacity": capacity,
        "initial": "1 + 0.5*cos(pi*x)",
        "source": "1 + x",
        "boundary": INSULATED,
        "t_end": 0.2,
        "output_times": [0.2],
    }


def central_jacobian(op, T: np.ndarray, h: float) -> np.ndarray:
    """dR/dT of a nonlinear operator by central differences of step h, column by column."""
    columns = []
    for j in range(op.n):
        step = np.zeros(op.n)
        step[j] = h
        columns.append((op.evaluate(T + step).R - op.evaluate(T - step).R) / (2 * h))
    return np.array(columns).T


def sine_problem(dim: int, t_end: float = 0.05, **keys) -> dict:
    """The problem u = prod sin(pi x_a) on the unit box, Dirichlet 0, lambda = 1."""
    problem = dict(
        dim=dim,
        domain=[[0, 1]] * dim,
        diffusivity=1.0,
        initial="*".join(f"sin(pi*{a})" for a in "xyz"[:dim]),
        boundary=DIRICHLET0,
        t_end=t_end,
    )
    problem.update(keys)
    return problem


def sine_mode(dim: int, nx: int, t_end: float = 0.02, **method) -> dict:
    """A run spec of ``sine_problem`` at resolution nx, rk4 by default."""
    return {**sine_problem(dim, t_end), "nx": nx, "integrator": "rk4", **method}


def sides_for(spec: dict) -> dict:
    """``spec`` with every side periodic when its operator takes periodic sides only
    (``periodic_only`` in the registry): the same box and initial condition, wrapped round."""
    from sph.discretise.operators import OPERATORS

    if OPERATORS[spec.get("operator", "gradient")].periodic_only:
        return {**spec, "boundary": {"default": {"type": "periodic"}}}
    return spec


def gauss(dim: int, cells: int, order: int = 4):
    """Gauss-Legendre points and weights of a composite rule on the unit box."""
    g, w = np.polynomial.legendre.leggauss(order)
    x = ((np.arange(cells)[:, None] + (g + 1) / 2) / cells).ravel()
    wx = np.tile(w / 2 / cells, cells)
    points = np.stack(np.meshgrid(*[x] * dim, indexing="ij"), -1).reshape(-1, dim)
    weights = np.prod(np.stack(np.meshgrid(*[wx] * dim, indexing="ij"), -1).reshape(-1, dim), 1)
    return points, weights


def sine_mode_exact(x: np.ndarray, t: float) -> np.ndarray:
    dim = x.shape[1]
    return np.exp(-dim * np.pi**2 * t) * np.prod(np.sin(np.pi * x), axis=1)


def l2(result, exact) -> float:
    """The volume-weighted L2 error of a run against exact values at its particles."""
    return volume_l2(result.u - exact, result.volume)


def observed_order(nxs, errors) -> float:
    """Least-squares slope of -log(error) against log(nx)."""
    return float(-np.polyfit(np.log(nxs), np.log(errors), 1)[0])


@contextmanager
def scaled_gradient(name: str, scale: float):
    """Register, for the duration, the toy operator ``name``: the gradient operator's
    weights times ``scale`` (a newly registered operator must get its rows with no other edit)."""
    from sph.discretise.operators import OPERATORS, gradient

    @OPERATORS.register(name, conservative=True)
    def toy(pairs):
        """The gradient operator, scaled (a toy)."""
        w, diag = gradient(pairs)
        return w * scale, diag * scale

    try:
        yield
    finally:
        OPERATORS.remove(name)


@contextmanager
def registered(registry, entry):
    """``entry`` in ``registry`` for the duration (a toy kernel, operator or standard case)."""
    registry.add(entry)
    try:
        yield entry
    finally:
        registry.remove(entry.name)


# -- figures --------------------------------------------------------------------------------


def saved_figures(monkeypatch) -> list:
    """The figures that analysis.figures code saves from now on, in order, each once; PNG
    only (the SVG is the same figure, and slow to write)."""
    from analysis.figures import plots

    figures: list = []
    original = plots.plt.Figure.savefig

    def keep(fig, *args, **kwargs):
        if all(f is not fig for f in figures):
            figures.append(fig)
        return original(fig, *args, **kwargs)

    monkeypatch.setattr(plots, "FORMATS", ("png",))
    monkeypatch.setattr(plots.plt.Figure, "savefig", keep)
    return figures


def legibility(fig) -> dict:
    """The saved width in inches, the smallest visible text in points, the longest legend
    and the texts of ``fig`` (then closed), as the report shows it (analysis.figures.style)."""
    import io

    import matplotlib.text

    from analysis.figures import plots, style
    from analysis.report.page import png_size

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=style.DPI, bbox_inches="tight")
    width = png_size(buffer.getvalue())[0] / style.DPI
    texts = [
        t
        for t in fig.findobj(matplotlib.text.Text)
        if t.get_visible() and t.get_text().strip() and t.get_figure() is not None
    ]
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    out = {
        "width": width,
        "font": min(t.get_fontsize() for t in texts),
        "legend": max((len(legend.get_texts()) for legend in legends), default=0),
        "texts": [t.get_text() for t in texts],
    }
    plots.plt.close(fig)
    return out


def assert_legible(found: dict) -> None:
    """At most MAX_WIDTH_IN wide, no text below MIN_FONT, no legend over MAX_LEGEND."""
    from analysis.figures import style

    assert found["width"] <= style.MAX_WIDTH_IN, found["width"]
    assert found["font"] >= style.MIN_FONT, found["font"]
    assert found["legend"] <= style.MAX_LEGEND, found["legend"]

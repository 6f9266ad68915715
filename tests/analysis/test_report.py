"""The report (analysis.report.page) and the figures' readability (analysis.figures.plots, the figure
functions of analysis.bench.cases), on constructed tables: no simulation runs here, seconds.

What a reader of results/report.html needs: a header naming the config it came from and
its provenance, statuses as text, a glossary, readable set-ups, convergence tables that
scroll in their own container with the notes below them and the orders highlighted, the
command that rebuilds each output, no paper sections in a report of a config without
them, and odd findings explained from the tables' numbers. In the figures: coinciding
series marked, slope labels apart from each other and from the data, the legend beside
the axes, plain tick labels, and the benchmark's points labelled with their resolution.
"""

import json
import math
import re
from html import unescape as html_unescape
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.bench import cases as bench
from analysis.figures import plots as figures
from analysis.figures import style
from analysis.report import page as report
from analysis.report import provenance as report_provenance
from analysis.report import text as report_text
from analysis.report.sentences import sentences
from analysis.studies import explanations

PNG = bytes.fromhex("89504e470d0a1a0a")  # the signature suffices for embedding


# -- constructed inputs -----------------------------------------------------------------------


def _study_table(statuses=("ok", "ok", "operator_unstable"), study="s"):
    rows = []
    for i, status in enumerate(statuses):
        nx = 10 * 2**i
        rows.append(
            {
                "study": study,
                "run_id": f"nx={nx}",
                "status": status,
                "n_particles": nx * nx,
                "n_ghosts": 4 * nx,
                "n_pairs": 20 * nx * nx,
                "l1": 1e-3,
                "l2": 1e-3,
                "linf": 2e-3,
                "l2_rel": 0.01 / 2**i,
                "l2_rel_tmax": 0.02,
                "heat_drift": 0.0,
                "heat_error": -0.01,
                "dt_used": 1e-4,
                "dt_limit": 2e-4,
                "n_steps": 500,
                "t_final": 0.05,
                "wall_s": 0.1,
                "message": "" if status == "ok" else "operator has a growing eigenmode",
                "operator": "gradient",
                "kernel": "cubic_spline",
                "nx": nx,
                "t_end": 0.05,
                "h_factor": 1.2,
                "ghosts": "mirror",
            }
        )
    return pd.DataFrame(rows)


LONG_NOTE = (
    "nx=10: failed (SpecError: h_factor: the corrected operator's second-moment matrix "
    "is singular (condition inf): the kernel support holds too few neighbours; raise "
    "h_factor), not fitted; nx=20: failed (SpecError: h_factor: the corrected operator's "
    "second-moment matrix is singular (condition inf): the kernel support holds too few "
    "neighbours; raise h_factor), not fitted; fewer than 2 ok points: no order"
)


def _convergence():
    return pd.DataFrame(
        [
            {
                "operator": "gradient",
                "kernel": "cubic_spline",
                "h_factor": 1.2,
                "ghosts": "mirror",
                "l2_rel@nx=10": 0.04,
                "l2_rel@nx=20": 0.02,
                "n_fitted": 2,
                "order_l2_rel": 1.0,
                "order_last_l2_rel": 1.0,
                "note": np.nan,
            },
            {
                "operator": "corrected",
                "kernel": "muller",
                "h_factor": 1.2,
                "ghosts": "mirror",
                "l2_rel@nx=10": np.nan,
                "l2_rel@nx=20": np.nan,
                "n_fitted": 0,
                "order_l2_rel": np.nan,
                "order_last_l2_rel": np.nan,
                "note": LONG_NOTE,
            },
        ]
    )


PROBLEM = {
    "description": "a sine mode",
    "dim": 2,
    "domain": [[0, 1], [0, 1]],
    "diffusivity": 1.0,
    "initial": "sin(pi*x)*sin(pi*y)",
    "t_end": 0.05,
    "output_times": [],
    "boundary": {
        "default": {"type": "dirichlet", "value": 0},
        "y-": {"type": "neumann", "flux": 0},
    },
}
STUDY = {
    "description": "A user's sweep.",
    "problem": "mode",
    "reference": "analytic",
    "fixed": {"kernel": "cubic_spline"},
    "sweep": {"nx": [10, 20, 40]},
    "plot": {"kind": "convergence", "slopes": [1, 2]},
    "convergence": {"variable": "nx"},
}


def _provenance(tmp_path, user=("mine.yaml",), out="results/mine"):
    configs = ["config/config.yaml", *user]
    return report_provenance.provenance(tmp_path, configs, out, list(user))


def _build(
    tmp_path,
    *,
    claims=None,
    paper_figures=(),
    performance=None,
    user=("mine.yaml",),
    out="results/mine",
    table=None,
    conv=None,
    studies=None,
    problems=None,
    settings=None,
):
    plot = tmp_path / "s.png"
    plot.write_bytes(PNG)
    studies = studies or {"s": STUDY}
    parts = {
        name: {
            "table": _study_table(study=name) if table is None else table,
            "convergence": _convergence() if conv is None else conv,
            "plot": str(plot),
        }
        for name in studies
    }
    if isinstance(table, dict):
        parts = {
            name: {"table": table[name], "convergence": _convergence(), "plot": str(plot)}
            for name in studies
        }
    return report.build(
        title="t",
        problems=problems or {"mode": PROBLEM},
        studies=studies,
        claims=claims,
        paper_figures=list(paper_figures),
        study_parts=parts,
        performance=performance,
        provenance=_provenance(tmp_path, user, out),
        out=out,
        user_configfiles=list(user),
        claim_settings=settings,
    )


def _claims(ap_fd=0.0296, dr_fd=0.0577, ap_exact=0.0296, dr_exact=0.0574, study="paper_1d"):
    rows = [
        {
            "claim": "1",
            "statement": "1D: Laplace agrees with FD.",
            "as_printed_study": study,
            "as_printed_evidence": "e",
            "as_printed_verdict": "partly",
            "as_printed_numbers": json.dumps({"l2_rel_vs_fd": ap_fd, "l2_rel_vs_exact": ap_exact}),
            "done_right_study": study,
            "done_right_evidence": "e",
            "done_right_verdict": "partly",
            "done_right_numbers": json.dumps({"l2_rel_vs_fd": dr_fd, "l2_rel_vs_exact": dr_exact}),
            "verdict": "partly",
        }
    ]
    return pd.DataFrame(rows)


def _paper_1d_table(he_mirror=-0.057356, he_phantom=0.013478, e_mirror=0.057356):
    base = {
        "study": "paper_1d",
        "status": "ok",
        "n_particles": 50,
        "n_ghosts": 6,
        "n_pairs": 250,
        "operator": "laplace",
        "kernel": "cubic_spline",
        "h_factor": 1.2,
        "nx": 50,
        "t_end": 1.0,
        "t_final": 1.0,
        "message": "",
    }
    return pd.DataFrame(
        [
            {
                **base,
                "run_id": "ghosts=phantom_operator=laplace",
                "ghosts": "phantom",
                "l2_rel": 0.0296,
                "heat_error": he_phantom,
            },
            {
                **base,
                "run_id": "ghosts=mirror_operator=laplace",
                "ghosts": "mirror",
                "l2_rel": e_mirror,
                "heat_error": he_mirror,
            },
        ]
    )


PAPER_1D = {
    "description": "bar",
    "dim": 1,
    "domain": [[0, 1]],
    "diffusivity": 0.1,
    "initial": "sin(pi*x)",
    "boundary": {"default": {"type": "dirichlet", "value": 0}},
    "t_end": 1.0,
}
CLAIM_SETTINGS = {
    "claim1": {
        "as_printed": {"study": "paper_1d", "match": {"ghosts": "phantom"}},
        "done_right": {"study": "paper_1d", "match": {"ghosts": "mirror"}},
        "norm": "l2_rel_vs_fd",
    }
}


def _section(html, anchor):
    """The HTML from the heading with id ``anchor`` to the next h2."""
    m = re.search(rf"<h2 id='{anchor}'>.*?(?=<h2 |</body>)", html, re.S)
    return m.group(0) if m else ""


# -- the report ---------------------------------------------------------------------------------


def test_status_counts_are_text_not_a_dict(tmp_path):
    html = _build(tmp_path)
    assert "Runs: 2 ok, 1 operator_unstable." in html
    assert "{'ok'" not in html_unescape(html)
    assert (
        report_text.status_counts(_study_table(("failed", "ok", "diverged", "ok")))
        == "2 ok, 1 diverged, 1 failed"
    )  # the order of docs/run-spec.md, not by count


def test_glossary_names_every_status_and_the_columns(tmp_path):
    glossary = _section(_build(tmp_path), "glossary")
    assert glossary
    for status in ("ok", "dt_above_limit", "diverged", "operator_unstable", "failed"):
        assert f"<td><code>{status}</code></td>" in glossary, status
    for column in (
        "l1, l2, linf",
        "l2_rel",
        "*_tmax",
        "*_vs_fd",
        "*_semi",
        "heat_drift",
        "heat_error",
        "dt_used, dt_limit, n_steps",
        "n_particles, n_ghosts, n_pairs",
        "wall_s",
        "order_&lt;norm&gt;",
    ):
        assert column in glossary, column


def test_provenance_at_the_top(tmp_path):
    html = _build(tmp_path)
    top = html[: html.index("<h2")]
    table = re.search(r"<table class=.provenance.*?</table>", top, re.S).group(0)
    for field in (
        "config files",
        "results root",
        "built",
        "project commit",
        "packages",
        "machine",
        "rebuild",
    ):
        assert f"<td>{field}</td>" in table, field
    for package in (
        "sph-diffusion",
        "numpy",
        "numba",
        "scipy",
        "py-pde",
        "scikit-fem",
        "snakemake",
    ):
        assert package in table, package
    assert re.search(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d", table)
    assert "CPUs" in table and "mine.yaml" in table and "results/mine/" in table


def test_git_commit_is_read_and_its_absence_handled(tmp_path):
    ROOT = Path(__file__).resolve().parents[2]
    commit = report_provenance.git_commit(ROOT)
    if (ROOT / ".git").exists():
        assert commit and re.fullmatch(r"[0-9a-f]{4,40}", commit)
    assert report_provenance.git_commit(tmp_path) is None  # not a repository
    assert report_provenance.provenance(tmp_path, [], "results")["commit"].startswith(
        "not available"
    )


def test_a_user_config_report_has_no_paper_sections(tmp_path):
    html = _build(tmp_path)  # no claims, no paper figures, no benchmark
    for anchor in ("assumptions", "claims-sec", "figures", "performance"):
        assert f"id='{anchor}'" not in html, anchor
        assert f"href='#{anchor}'" not in html, anchor
    assert "No claims evaluated" not in html and "No paper figures" not in html
    header = html[: html.index("<h2")]
    assert "config/config.yaml" in header and "mine.yaml" in header and "results/mine/" in header
    # the same builder with the paper's parts shows them: the test above can fail
    fig = tmp_path / "fig1.png"
    fig.write_bytes(PNG)
    full = _build(
        tmp_path,
        claims=_claims(study="s"),
        paper_figures=[("fig1", str(fig), "Fig. 1")],
        performance=pd.DataFrame({"case": ["scaling"], "wall_s": [1.0]}),
        user=(),
        out="results",
    )
    for anchor in ("assumptions", "claims-sec", "figures", "performance"):
        assert f"id='{anchor}'" in full, anchor


def test_claims_of_studies_not_in_the_report_are_left_out(tmp_path):
    unevaluated = _claims(study="not_selected").assign(
        as_printed_verdict="not evaluated", done_right_verdict="not evaluated"
    )
    html = _build(tmp_path, claims=unevaluated)
    assert "id='claims-sec'" not in html and "id='assumptions'" not in html


def _claim7(verdict="refuted"):
    return pd.DataFrame(
        [
            {
                "claim": "7",
                "statement": "The main advantage of SPH is the approximation at the edges.",
                "as_printed_study": "wall_accuracy",
                "as_printed_evidence": "best SPH near the wall: laplace, mirror, lattice",
                "as_printed_verdict": verdict,
                "as_printed_numbers": "{}",
                "done_right_study": "wall_accuracy",
                "done_right_evidence": "best SPH near the wall: corrected, wall, relaxed",
                "done_right_verdict": verdict,
                "done_right_numbers": "{}",
                "verdict": verdict,
            }
        ]
    )


def test_every_claim_with_evidence_is_in_the_claims_table(tmp_path):
    """Claim 7 reads the wall-accuracy table, no study's: it is shown with its evidence,
    and only the claims without any are counted as not evaluated (in words that agree)."""
    unevaluated = _claims(study="not_selected").assign(
        claim="3", as_printed_verdict="not evaluated", done_right_verdict="not evaluated"
    )
    claims = pd.concat([_claims(study="s"), _claim7(), unevaluated], ignore_index=True)
    section = _section(_build(tmp_path, claims=claims), "claims-sec")
    table = re.search(r"<table id=\"claims\">.*?</table>", section, re.S).group(0)
    assert "<td>7</td>" in table and "best SPH near the wall: corrected, wall, relaxed" in table
    assert "<td>3</td>" not in table
    assert "1 more claim is not evaluated: its study is not in this build." in section
    assert "1 more claims" not in section


def _wall_rows():
    rows = []
    for operator, ghosts, particles, errors in (
        ("corrected", "wall", "relaxed", (1e-3, 1e-4)),
        ("laplace", "mirror", "lattice", (2e-2, 8e-3)),
    ):
        for nx, unknowns, e in zip((16, 32), (200, 800), errors):
            rows.append(
                {
                    "method": "sph",
                    "operator": operator,
                    "ghosts": ghosts,
                    "particles": particles,
                    "nx": nx,
                    "status": "ok",
                    "unknowns": unknowns,
                    "wall_s": 0.1 * nx,
                    "band": 2,
                    "wall_error": e,
                    "interior_error": e / 2,
                }
            )
    for method, errors in (("fem_p1", (4e-3, 1e-3)), ("fem_p2", (2e-4, 2e-5))):
        for n, unknowns, e in zip((8, 16), (100, 400), errors):
            rows.append(
                {
                    "method": method,
                    "order": int(method[-1]),
                    "n": n,
                    "status": "ok",
                    "unknowns": unknowns,
                    "wall_s": 0.05 * n,
                    "band": 2,
                    "wall_error": e,
                    "interior_error": e,
                }
            )
    return pd.DataFrame(rows)


def test_the_error_at_the_wall_has_its_section(tmp_path):
    html = report.build(
        title="t",
        problems={"mode": PROBLEM},
        studies={"s": STUDY},
        claims=None,
        paper_figures=[],
        study_parts={"s": {"table": _study_table(), "convergence": _convergence()}},
        domains={"studies": [], "wall_accuracy": {"problem": "disk_mode"}},
        wall_accuracy=_wall_rows(),
    )
    section = _section(html, "wall-accuracy")
    assert section and "href='#wall-accuracy'" in html
    assert "<code>disk_mode</code>" in section and "within 2 equivalent spacings" in section
    table = re.search(r"<table id=\"wall-accuracy\">.*?</table>", section, re.S).group(0)
    first = table[table.index("<tbody>") :]
    assert first.index("corrected, wall, relaxed") < first.index("laplace, mirror, lattice")
    assert "P2, as many unknowns" in table and "P1, the same wall time" in table
    assert "SPH / P2 = " in table and "background:#f7d4d4" in table  # P2 beats SPH here
    assert "the whole table (8 rows" in section
    bare = report.build(
        title="t",
        problems={"mode": PROBLEM},
        studies={"s": STUDY},
        claims=None,
        paper_figures=[],
        study_parts={"s": {"table": _study_table(), "convergence": _convergence()}},
    )
    assert "wall-accuracy" not in bare  # no table, no section


def test_rebuild_commands_name_the_root_and_the_user_config(tmp_path):
    html = _build(tmp_path)
    assert "snakemake -c2 results/mine/figures/s.png --configfile mine.yaml" in html
    assert (
        "snakemake -c2 results/mine/tables/s.csv results/mine/tables/s_convergence.csv "
        "--configfile mine.yaml"
    ) in html
    assert "snakemake -c2 results/mine/report.html --configfile mine.yaml" in html
    default = _build(tmp_path, user=(), out="results")
    assert "snakemake -c2 results/figures/s.png<" in default.replace("</code>", "<")
    assert "--configfile" not in default


def test_convergence_tables_scroll_with_notes_below_and_orders_highlighted(tmp_path):
    html = _build(tmp_path)
    study = html[html.index("<h3 id='study-s'>") :]
    m = re.search(
        r"<div class='scroll'><table><thead><tr><th>#</th>(.*?)</table></div>", study, re.S
    )
    assert m, "the convergence table is not in its scrolling container"
    table = m.group(0)
    assert ".scroll { overflow-x: auto" in html
    assert ">note<" not in table and "singular" not in table  # no note column
    notes = study[m.end() :]
    notes = notes[: notes.index("</ul>")]
    assert "class='notes'" in notes and "#2" in notes and "corrected, muller" in notes
    assert "nx=10, 20: failed (SpecError" in notes  # the same message once for both runs
    assert "fewer than 2 ok points" in notes
    assert re.search(r'<th class="order">order_<wbr>l2_<wbr>rel</th>', table)
    assert re.search(r'<td class="order num">1</td>', table)
    assert ".order { background" in html.replace("th.order, td.order", ".order")
    assert "Every row: h_factor = 1.2, ghosts = mirror" in study  # constant columns above


def test_set_up_reads_as_text(tmp_path):
    assert (
        report_text.boundary_text(PROBLEM["boundary"], 2)
        == "x-, x+, y+: u = 0; y-: -k du/dn = 0 (insulated)"
    )
    assert (
        report_text.boundary_text({"default": {"type": "dirichlet", "value": 0}}, 1)
        == "every side: u = 0"
    )
    assert (
        report_text.material_text(
            {"conductivity": "where(x < 0.5, 1, 4)", "density": 1, "heat_capacity": 1}
        )
        == "k = where(x < 0.5, 1, 4), ρ = 1, C = 1"
    )
    regions = [
        {"name": "left", "where": "x < 0.5", "conductivity": 1},
        {"name": "right", "conductivity": 4, "density": 2},
    ]
    assert (
        report_text.material_text({"materials": regions})
        == "left (x < 0.5): k = 1; right: k = 4, ρ = 2"
    )
    assert report_text.domain_text([[0, 1], [0, 2]]) == "[0, 1] × [0, 2]"
    setup = _section(_build(tmp_path), "setup")
    assert "y-: -k du/dn = 0" in setup and "λ = 1" in setup
    assert '{"' not in html_unescape(setup) and '"type"' not in html_unescape(setup)  # no JSON
    numbers = _section(_build(tmp_path), "numbers")
    assert "dimensionless" in numbers


def test_plot_caption_says_against_what_and_when(tmp_path):
    html = _build(tmp_path)
    caption = html_unescape(re.search(r"<figcaption>(.*?)</figcaption>", html, re.S).group(1))
    assert "A user's sweep." in caption
    assert "against the exact (Fourier-series) solution [analytic]" in caption
    assert "t_end = 0.05" in caption
    semi = report_text.measured_text("l2_rel_semi", STUDY, _study_table(), PROBLEM)
    assert "semi-discrete" in semi and "t_end = 0.05" in semi
    fd = report_text.measured_text(
        "l2_rel_tmax_vs_fd", {**STUDY, "also_options": {"fd": {"nx": 50}}}
    )
    assert "finite differences (py-pde) (nx = 50) [fd]" in fd and "largest value" in fd


def test_claim1_note_reads_the_numbers_and_holds_only_when_observed(tmp_path):
    studies = {"paper_1d": {**STUDY, "problem": "paper_1d"}}
    kwargs = dict(
        studies=studies,
        problems={"paper_1d": PAPER_1D},
        settings=CLAIM_SETTINGS,
        table={"paper_1d": _paper_1d_table()},
    )
    html = _build(tmp_path, claims=_claims(), **kwargs)
    claims = _section(html, "claims-sec")
    note = re.search(r"<div class='finding'>(.*?)</div>", claims, re.S)
    assert note, "no note on claim 1"
    text = html_unescape(note.group(1))
    assert "further from FD (0.0577) than 'as printed' (0.0296)" in text
    # the bias from heat_error of the mirror run: -ln(1 - 0.057356) / (0.1 pi^2 1) = +6.0 %
    expected = -math.log1p(-0.057356) / (0.1 * math.pi**2)
    assert f"{expected:+.1%}" in text and "+6.0%" in text
    assert "opposite sign" in text  # the phantom run's heat_error is positive
    # other numbers, another text: nothing is hard-coded
    other = _build(
        tmp_path,
        claims=_claims(ap_fd=0.011, dr_fd=0.033, ap_exact=0.0111, dr_exact=0.0332),
        **{**kwargs, "table": {"paper_1d": _paper_1d_table(-0.0332, -0.005, 0.0332)}},
    )
    text = re.search(
        r"<div class='finding'>(.*?)</div>", _section(other, "claims-sec"), re.S
    ).group(1)
    assert "(0.033)" in text and "(0.011)" in text
    assert f"{-math.log1p(-0.0332) / (0.1 * math.pi**2):+.1%}" in text
    assert "opposite sign" not in text
    # no observation, no explanation
    plain = _build(tmp_path, claims=_claims(ap_fd=0.05, dr_fd=0.01), **kwargs)
    assert "class='finding'" not in _section(plain, "claims-sec")


def _muller_table(e_muller=1.17, he_muller=1.17):
    rows = []
    for kernel, e, neighbours in (
        ("cubic_spline", 0.02, 20),
        ("quintic_spline", 0.01, 36),
        ("muller", e_muller, 4),
    ):
        for nx in (20, 40):
            rows.append(
                {
                    "study": "m",
                    "run_id": f"{kernel}_{nx}",
                    "status": "ok",
                    "operator": "gradient",
                    "kernel": kernel,
                    "nx": nx,
                    "l2_rel": e,
                    "n_particles": nx * nx,
                    "n_pairs": neighbours * nx * nx,
                    "heat_error": he_muller if kernel == "muller" else e,
                    "h_factor": 1.2,
                    "t_end": 0.05,
                    "t_final": 0.05,
                    "message": "",
                }
            )
    return pd.DataFrame(rows)


def test_muller_note_reads_the_study_table(tmp_path):
    problem = PROBLEM | {"boundary": {"default": {"type": "dirichlet", "value": 0}}}
    (note,) = explanations.support_explanations(_muller_table(), problem)
    assert (note.operator, note.nx, note.l2_rel) == ("gradient", 40, 1.17)
    assert note.neighbours == 4 and note.others_neighbours == (20, 36)
    assert note.others_l2_rel == (0.01, 0.02)
    bias = -math.log1p(1.17) / (2 * math.pi**2 * 0.05)
    assert note.rate == pytest.approx(1 + bias, rel=1e-12)
    (text,) = sentences(note)
    assert "l2_rel = 1.17 at nx = 40" in text and "4 neighbours" in text and "20 to 36" in text
    assert "support is h" in text
    assert f"lambda_eff/lambda = {1 + bias:.2g}" in text
    assert explanations.support_explanations(_muller_table(0.03, 0.03), PROBLEM) == []
    # an insulated side: sin(pi y) is no eigenmode there, so no decay rate is claimed
    (insulated,) = explanations.support_explanations(_muller_table(), PROBLEM)
    assert insulated.rate is None and "decay rate" not in sentences(insulated)[0]
    html = _build(tmp_path, studies={"m": STUDY}, table={"m": _muller_table()})
    assert "class='finding'" in html and "support is h" in html


def _every_section(tmp_path, request, probes=((10, 2.3), (20, 2.05)), **overrides):
    """A page with every section, each from small constructed tables: the toy case's SPH
    runs at (nx, T(mid)) ``probes``; ``overrides`` replace arguments of report.build."""
    from analysis.studies import findings, precision, standard, symbol
    from analysis.studies.standard import PROBE, Case, Quantity

    png = tmp_path / "fig.png"
    png.write_bytes(PNG)
    case = Case(
        name="toy",
        description="A toy <case>",
        tabulated=lambda: (Quantity("T(mid)", PROBE, "mid", 2.0, 0.1, "C", "t"),),
        source="made up",
    )
    runs = [
        {
            "solver": "sph",
            "study": "s",
            "run_id": f"nx={nx}",
            "status": "ok",
            "operator": "corrected",
            "kernel": "cubic_spline",
            "h_factor": 1.2,
            "nx": nx,
            "n_particles": nx,
            "n_pairs": 10 * nx,
            "wall_s": 0.1,
            "probes": {"mid": mid},
            "heat_flow": {},
        }
        for nx, mid in probes
    ]
    if case.name not in standard.CASES:  # once per test, however many pages it builds
        standard.CASES.add(case)
        request.addfinalizer(lambda: standard.CASES.remove(case.name))
    rows = pd.DataFrame(standard.case_rows(case, runs), columns=standard.COLUMNS)
    table = symbol.symbol_table(
        dims=(2,), grid=[1.0, 1.2], kernels=["cubic_spline"], operators=["laplace", "corrected"]
    )
    stability = pd.DataFrame(
        {
            "kernel": ["cubic_spline"] * 2,
            "operator": ["laplace"] * 2,
            "jitter": [0.0, 0.1],
            "h_factor": [1.2, 1.2],
            "max_real": [0.5, -1.0],
            "status": ["ok", "ok"],
        }
    )
    studies = {"s": {**STUDY, "description": "A <b>bold</b> & plain sweep."}}
    arguments = dict(
        title="every <section> & more",
        problems={"mode": PROBLEM},
        studies=studies,
        claims=_claims(study="s"),
        paper_figures=[("fig1", str(png), "Fig. 1")],
        study_parts={
            "s": {"table": _study_table(), "convergence": _convergence(), "plot": str(png)}
        },
        notes=["A closing note."],
        performance=pd.DataFrame({"case": ["scaling"], "wall_s": [1.0]}),
        performance_figures=[(str(png), "Scaling.")],
        provenance=_provenance(tmp_path),
        out="results/mine",
        user_configfiles=["mine.yaml"],
        claim_settings={},
        standard={
            "table": rows,
            "summary": standard.summary(rows),
            "precision": precision.cheapest(standard.summary(rows)),
            "precision_figures": {"toy": str(png)},
        },
        standard_settings={"toy": {"studies": ["s"]}},
        domains={"studies": ["s"], "corners": {}},
        domain_figures=[("shapes", str(png), "Shapes.")],
        symbols={
            "table": table,
            "unbiased": symbol.unbiased_h(table),
            "figures": [(str(png), "B.")],
        },
        scorecard=pd.DataFrame({"operator": ["corrected"], "kernel": ["cubic_spline"]}),
        findings=[findings.StandardPassed(("toy",), ())],
        maps={
            "fit": pd.DataFrame({"kernel": ["cubic_spline"], "beta": [2.0]}),
            "stability": stability,
            "figures": [(str(png), "Maps.")],
        },
        nonlinear=_nonlinear(str(png)),
    )
    return report.build(**{**arguments, **overrides})


def _nonlinear(png: str) -> dict:
    """The nonlinear section's part: two slab runs per rule and a Stefan line."""
    from analysis.studies import pair_rules

    runs = pd.DataFrame(
        [
            dict(
                problem="slab",
                operator="corrected",
                pair_conductivity=rule,
                beta=2.0,
                nx=nx,
                status="ok",
                max_error=e / nx**2,
                mean_error=e / nx**2,
                iterations=4,
                steps=float("nan"),
                wall_s=0.1,
            )
            for rule, e in (("harmonic", 1.0), ("kirchhoff", 1e-14))
            for nx in (10, 20)
        ],
        columns=pair_rules.COLUMNS,
    )
    fronts = pd.DataFrame(
        {
            "operator": ["corrected"] * 2,
            "T_0": [0.0] * 2,
            "st": [1.0] * 2,
            "nx": [20, 40],
            "volume": [4e-3, 1e-3],
            "jumps": [5e-2, 2.5e-2],
            "t_end": [0.1] * 2,
        }
    )
    return {
        "settings": {"stefan": {"default_nx": 40}},
        "pair_rules": pair_rules.orders(runs),
        "pair_rules_png": png,
        "stefan": fronts,
        "stefan_png": png,
    }


def test_the_page_is_valid_html_with_every_section(tmp_path, request):
    import html5lib

    html = _every_section(tmp_path, request)
    html5lib.HTMLParser(strict=True).parse(html)  # raises on the first parse error
    for anchor in (
        "findings",
        "claims-sec",
        "figures",
        "standard",
        "domains",
        "symbols",
        "maps",
        "nonlinear",
        "scorecard",
        "studies",
        "performance",
    ):
        assert f"<h2 id='{anchor}'>" in html and f"href='#{anchor}'" in html, anchor
    assert html.count("data:image/png;base64,") == 9  # every figure embedded
    # the toy case's work precision: nx = 20 passes (T = 2.05), nx = 10 does not (2.3)
    assert 'id="standard-precision-toy"' in html
    num = '<td class="num">'
    assert f"<td>SPH</td><td>nx=20</td>{num}20</td>{num}0.5</td>" in html
    assert "Standard cases passed by some SPH run: toy; every case is passed." in html
    assert "The cheapest passing run is corrected / cubic_spline / nx = 20" in html
    assert "growing modes: laplace with cubic_spline, jitter 0, at h/dx 1.2" in html
    assert "<p class='small'>A closing note.</p>" in html
    with pytest.raises(html5lib.html5parser.ParseError):  # the check can fail
        html5lib.HTMLParser(strict=True).parse(html.replace("</table>", "", 1))


def test_text_is_escaped_once_and_the_css_inlined(tmp_path, request):
    html = _every_section(tmp_path, request)
    assert "<title>every &lt;section&gt; &amp; more</title>" in html
    assert "<p>A &lt;b&gt;bold&lt;/b&gt; &amp; plain sweep.</p>" in html
    assert "A toy &lt;case&gt;</h3>" in html and "&amp;amp;" not in html
    assert "<b>bold</b>" not in html and "<case>" not in html
    css = (Path(report.__file__).with_name("report.css")).read_text()
    style = re.search(r"<style>(.*?)</style>", html, re.S).group(1)
    assert style.strip() == css.strip() and "<link" not in html and "<script" not in html


def test_a_frame_table_marks_numbers_orders_and_long_names():
    from analysis.report.tables import frame_table

    table = frame_table(
        pd.DataFrame({"operator": ["a"], "l2_rel@nx=10": [0.5], "order_l2_rel": [2.0]})
    )
    head = {c.text: c for c in table.head}
    assert not head["operator"].breaks and head["l2_rel@nx=10"].breaks
    assert head["order_l2_rel"].cls == "order"
    ((op, error, order),) = table.rows
    assert (op.text, op.cls) == ("a", "") and (error.text, error.cls) == ("0.5", "num")
    assert (order.text, order.cls) == ("2", "order num")  # a whole float as an integer


# -- the figures ------------------------------------------------------------------------------


def _conv_table(series, nxs=(10, 20, 40, 80)):
    """A study table with one operator per entry of ``series``: name -> error at nx = 10,
    falling at order 1."""
    rows = []
    for operator, e0 in series.items():
        for nx in nxs:
            rows.append(
                {
                    "study": "s",
                    "run_id": f"{operator}_{nx}",
                    "status": "ok",
                    "operator": operator,
                    "kernel": "cubic_spline",
                    "nx": nx,
                    "l2_rel": e0 * 10 / nx,
                    "t_final": 0.05,
                }
            )
    return pd.DataFrame(rows)


def _legend_texts(fig):
    return [t.get_text() for legend in fig.legends for t in legend.get_texts()]


def test_coinciding_series_are_marked():
    # two_material_bar: corrected and gradient agree to 1 %; laplace is 2x away
    frame = _conv_table({"corrected": 1.375e-3, "gradient": 1.389e-3, "laplace": 2.8e-3})
    fig = figures.study_plot(frame, {"kind": "convergence"}, "s")
    texts = _legend_texts(fig)
    assert "gradient (coincides with corrected)" in texts
    assert "corrected" in texts and "laplace" in texts  # the others unmarked
    lines = {
        line.get_label(): line for line in fig.axes[0].lines if not line.get_label().startswith("_")
    }
    assert lines["gradient"].get_linestyle() != lines["corrected"].get_linestyle()
    assert lines["gradient"].get_fillstyle() == "none"
    assert lines["laplace"].get_fillstyle() == "full"
    figures.plt.close(fig)


def _bboxes(fig, texts):
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    return [t.get_window_extent(renderer) for t in texts]


def _overlap(a, b, pad=1.0):
    return not (
        a.x1 + pad <= b.x0 or b.x1 + pad <= a.x0 or a.y1 + pad <= b.y0 or b.y1 + pad <= a.y0
    )


@pytest.mark.parametrize("kind, x", [("time", "dt_used"), ("convergence", "nx")])
def test_slope_labels_clear_each_other_and_the_data(kind, x):
    # the integrators study: errors from 1 down to 1e-13, slopes 1, 2 and 4
    rows = []
    values = (0.001, 0.0005, 0.00025, 0.000125) if kind == "time" else (10, 20, 40, 80)
    for integrator, (e0, p) in {
        "as_printed": (0.63, 0),
        "euler": (9e-3, 1),
        "heun": (6e-5, 2),
        "rk4": (1e-9, 4),
    }.items():
        for i, v in enumerate(values):
            rows.append(
                {
                    "study": "s",
                    "run_id": f"{integrator}_{v}",
                    "status": "ok",
                    "integrator": integrator,
                    x: v,
                    "l2_rel": e0 / 2 ** (p * i),
                    "l2_rel_semi": e0 / 2 ** (p * i),
                    "t_final": 0.05,
                }
            )
    frame = pd.DataFrame(rows)
    fig = figures.study_plot(frame, {"kind": kind, "hue": ["integrator"], "slopes": [1, 2, 4]}, "s")
    ax = fig.axes[0]
    labels = [t for t in ax.texts if t.get_text().startswith("order ")]
    assert len(labels) == 3
    boxes = _bboxes(fig, labels)
    for i in range(3):
        for j in range(i + 1, 3):
            assert not _overlap(boxes[i], boxes[j]), (labels[i].get_text(), labels[j].get_text())
    for line in ax.lines:
        if line.get_label().startswith("_"):
            continue
        points = ax.transData.transform(np.column_stack(line.get_data()))
        for box, label in zip(boxes, labels):
            inside = (
                (points[:, 0] >= box.x0 - 3)
                & (points[:, 0] <= box.x1 + 3)
                & (points[:, 1] >= box.y0 - 3)
                & (points[:, 1] <= box.y1 + 3)
            )
            assert not inside.any(), (label.get_text(), line.get_label())
    # every guide runs below every data point
    data = [line for line in ax.lines if not line.get_label().startswith("_")]
    guides = [
        line
        for line in ax.lines
        if line.get_label().startswith("_") and line.get_linestyle() == ":"
    ]
    assert len(guides) == 3
    for guide in guides:
        gx, gy = guide.get_data()
        for line in data:
            lx, ly = line.get_data()
            at = np.interp(np.log(lx), np.log(gx[np.argsort(gx)]), np.log(gy[np.argsort(gx)]))
            assert np.all(np.log(ly) > at)
    figures.plt.close(fig)


def test_the_legend_covers_no_axes():
    frame = _conv_table({"corrected": 1e-3, "gradient": 2e-2, "laplace": 0.1, "laplace_naive": 1.0})
    frame = pd.concat([frame.assign(jitter=j) for j in (0.0, 0.1, 0.2)], ignore_index=True)
    fig = figures.study_plot(
        frame, {"kind": "parameter", "x": "nx", "facet": "jitter", "logx": False}, "jitter"
    )
    assert fig.legends and not any(ax.get_legend() for ax in fig.axes)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legend = fig.legends[0].get_window_extent(renderer)
    for ax in fig.axes:
        if ax.get_visible():
            assert not _overlap(legend, ax.get_window_extent(renderer), pad=0), ax.get_title()
    figures.plt.close(fig)


def test_short_title_and_plain_ticks():
    fig = figures.study_plot(
        _conv_table({"gradient": 1e-2}), {"kind": "convergence"}, "two_material_bar"
    )
    assert fig._suptitle.get_text() == "two_material_bar"
    fig.canvas.draw()
    ticks = [t.get_text() for t in fig.axes[0].get_xticklabels() if t.get_text()]
    assert ticks == ["10", "20", "40", "80"]
    assert fig.axes[0].get_ylabel() == "l2_rel at t = 0.05"
    figures.plt.close(fig)


def _bench_frame():
    rows = []
    for problem in ("mode_2d", "paper_2d"):
        for operator, walls in (
            ("gradient", (0.03, 0.07, 0.02)),
            ("corrected", (0.027, 0.067, 0.037)),
        ):
            for nx, wall in zip((10, 20, 40), walls):
                rows.append(
                    {
                        "case": "work_precision",
                        "dim": 2,
                        "N": nx * nx,
                        "kernel": "cubic_spline",
                        "operator": operator,
                        "threads": 1.0,
                        "wall_s": wall,
                        "error": 1.0 / nx**2,
                        "note": f"{problem} sph nx={nx}",
                    }
                )
        for n, wall in ((5, 0.09), (10, 0.17)):
            rows.append(
                {
                    "case": "work_precision",
                    "dim": 2,
                    "N": n * n,
                    "kernel": np.nan,
                    "operator": "fem",
                    "threads": np.nan,
                    "wall_s": wall,
                    "error": 1e-3 / n,
                    "note": f"{problem} fem n={n}",
                }
            )
    for dim, threads in ((2, 1.0), (2, 2.0)):
        for n in (1000, 10000):
            rows.append(
                {
                    "case": "scaling",
                    "dim": dim,
                    "N": n,
                    "kernel": "cubic_spline",
                    "operator": "gradient",
                    "threads": threads,
                    "step_s": n * 1e-8 / threads,
                }
            )
    return pd.DataFrame(rows)


def test_work_precision_points_carry_their_resolution_and_threads_read_plainly():
    fig = bench.work_precision_plot(_bench_frame())
    labels = _legend_texts(fig)
    assert "sph gradient, cubic_spline, 1 thread" in labels and "fem" in labels
    assert not any("thread(s)" in t or "1.0" in t for t in labels)
    for ax in fig.axes:
        notes = {t.get_text() for t in ax.texts}
        assert {"nx=10", "nx=20", "nx=40", "n=5", "n=10"} <= notes
    figures.plt.close(fig)
    fig = bench.scaling_plot(_bench_frame())
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any(t.startswith("2D, 1 thread, slope") for t in labels)
    assert any(t.startswith("2D, 2 threads, slope") for t in labels)
    assert not any("thread(s)" in t or "1.0 thread" in t for t in labels)
    figures.plt.close(fig)
    assert style.threads_label(1.0) == "1 thread" and style.threads_label(np.nan) == ""


def test_the_bench_parts_merge_into_one_table_and_its_figures(tmp_path):
    """The workflow runs the bench's threaded and serial cases as two jobs (rule
    bench_part) and joins them (rule bench): every row of both parts, in order, and the
    three figures."""
    frame = _bench_frame()
    threaded, serial = frame[frame["case"] == "scaling"], frame[frame["case"] != "scaling"]
    threaded.to_csv(tmp_path / "threaded.csv", index=False)
    serial.to_csv(tmp_path / "serial.csv", index=False)
    assert (
        bench.main(
            [
                "--merge",
                str(tmp_path / "threaded.csv"),
                str(tmp_path / "serial.csv"),
                "--out",
                str(tmp_path / "bench.csv"),
                "--figures",
                str(tmp_path),
            ]
        )
        == 0
    )
    merged = pd.read_csv(tmp_path / "bench.csv")
    assert list(merged.columns) == bench.COLUMNS
    assert list(merged["case"]) == list(threaded["case"]) + list(serial["case"])
    assert np.array_equal(
        merged["wall_s"].to_numpy(),
        pd.concat([threaded, serial])["wall_s"].to_numpy(),
        equal_nan=True,
    )
    for name in ("bench_scaling", "bench_roofline", "bench_work_precision"):
        assert (tmp_path / f"{name}.png").stat().st_size > 0


def test_convergence_tables_show_each_run_s_wall_time_below_its_error(tmp_path):
    conv = _convergence().assign(**{"wall_s@nx=10": [0.012, 0.5], "wall_s@nx=20": [0.25, 1.5]})
    html = _build(tmp_path, conv=conv)
    study = html[html.index("<h3 id='study-s'>") :]
    table = re.search(r"<table><thead><tr><th>#</th>(.*?)</table>", study, re.S).group(0)
    assert "wall_s@" not in table  # no column of its own: below each error
    assert "<td class=\"num\">0.04<br><span class='small'>0.012 s</span></td>" in table
    assert "0.25 s" in table and "1.5 s" in table
    assert "each with its run's wall time below it" in study
    # a steady study: no integrator among the columns common to every row
    steady = _build(
        tmp_path,
        conv=conv.assign(integrator="heun"),
        problems={"mode": {**PROBLEM, "t_end": "steady"}},
    )
    assert "integrator = heun" not in steady
    transient = _build(tmp_path, conv=conv.assign(integrator="heun"))
    assert "integrator = heun" in transient


def _verdict_table():
    from analysis.studies import verdicts

    base = dict(
        kernel="cubic_spline",
        h_factor=1.2,
        integrator="heun",
        distribution="lattice",
        material="uniform",
        insulated=False,
        robin=False,
        dim=2,
        n_fitted=3,
        failures=(),
        finest_nx=64.0,
        finest_error=1e-3,
        drift=float("nan"),
        wall_s=1.0,
    )
    rows = [
        {**base, "study": "s", "operator": "corrected", "wall": "mirror", "order": 2.02},
        {**base, "study": "s", "operator": "gradient", "wall": "mirror", "order": 0.26},
        {
            **base,
            "study": "d",
            "operator": "corrected",
            "wall": "wall",
            "order": float("nan"),
            "n_fitted": 0,
            "failures": (("diverged", (16.0, 32.0)),),
        },
        {**base, "study": "d", "operator": "gradient", "wall": "wall", "order": 1.9},
    ]
    frame = pd.DataFrame(rows, columns=verdicts.CASE_COLUMNS)
    return verdicts.verdicts(frame, operators=("laplace", "gradient", "corrected"))


def test_the_page_opens_with_which_operator_when(tmp_path):
    html = report.build(
        title="t",
        problems={"mode": PROBLEM},
        studies={"s": STUDY},
        claims=None,
        paper_figures=[],
        study_parts={"s": {"table": _study_table(), "convergence": _convergence()}},
        provenance=_provenance(tmp_path),
        verdicts=_verdict_table(),
    )
    first = re.search(r"<h2 id='(\w[\w-]*)'>", html).group(1)
    assert first == "verdict"  # the verdict is the first section, above every other
    section = _section(html, "verdict")
    table = re.search(r"<table class=\"verdicts\" id=\"verdicts\">.*?</table>", section, re.S)
    table = table.group(0)
    head = table[: table.index("</thead>")]
    assert [h for h in re.findall(r"operator-(\w+)", head)] == ["laplace", "gradient", "corrected"]
    rows = re.findall(r"<tr><th class=\"situation\">(.*?)</th>(.*?)</tr>", table, re.S)
    cells = {
        label: re.findall(r">(recommended|usable|avoid|not measured)<", rest)
        for label, rest in rows
    }
    assert cells["mirror ghosts, box · lattice"] == ["not measured", "avoid", "recommended"]
    assert cells["wall particles · lattice"] == ["not measured", "recommended", "avoid"]
    assert "stalls: order 0.26" in table and "order 2.02" in table and "diverges (d)" in table
    assert 'title="d: diverged at nx = 16, 32"' in table  # the runs behind it, on hover
    # the contents stay in view beside the page
    assert "<nav class='toc'" in html and "nav.toc { position: fixed" in html
    nav = html[html.index("<nav") : html.index("</nav>")]
    assert nav.index("#verdict") < nav.index("#studies") and "#study-s" in nav


def test_a_user_config_report_without_the_extras_speaks_of_its_studies(tmp_path):
    """No scorecard, symbols, maps or standard cases (a config with only:): the Key findings
    are the study's own, no section is printed empty, no nan, no '0 of 0'."""
    from analysis.studies import findings, verdicts

    conv = _convergence()
    parts = {"s": {"table": _study_table(), "convergence": conv, "plot": None}}
    studies = {"s": STUDY}
    table = verdicts.verdicts(verdicts.cases(studies, parts, {"mode": PROBLEM}))
    found = findings.key_findings(
        None, None, None, None, table, findings.study_results(studies, parts)
    )
    html = report.build(
        title="mine",
        problems={"mode": PROBLEM},
        studies=studies,
        claims=None,
        paper_figures=[],
        study_parts=parts,
        provenance=_provenance(tmp_path),
        out="results/mine",
        user_configfiles=["mine.yaml"],
        findings=found,
        verdicts=table,
        domains={"studies": [], "figures": {}},
    )
    key = html_unescape(re.sub(r"<[^>]+>", " ", _section(html, "findings")))
    assert "s: gradient (kernel cubic_spline) converges fastest, first order (order 1.00;" in key
    assert "no order for corrected (kernel muller)" in key
    assert "1 of the 3 runs is not ok: gradient (kernel cubic_spline): operator_unstable" in key
    for anchor in (
        "standard",
        "symbols",
        "maps",
        "scorecard",
        "domains",
        "wall-accuracy",
        "claims-sec",
    ):
        assert f"id='{anchor}'" not in html, anchor
    text = html_unescape(re.sub(r"<[^>]+>", " ", html))
    assert not re.search(r"\bnan\b", text, re.I) and "0 of 0" not in text
    assert "No problems." not in text and "No convergence table" not in text


def test_the_performance_section_shows_the_pysph_comparison(tmp_path):
    bench_rows = pd.DataFrame(
        [
            {"case": "scaling", "N": 100, "wall_s": 1.0, "note": ""},
            {
                "case": "plate160",
                "N": 25600,
                "wall_s": 1.5,
                "error": 0.02922,
                "note": "sph whole process",
            },
            {
                "case": "plate160",
                "N": 25600,
                "wall_s": 22.0,
                "error": 0.02923,
                "note": "pysph whole process",
            },
            {
                "case": "plate320",
                "N": 102400,
                "wall_s": 4.24,
                "error": 0.01848,
                "note": "sph whole process",
            },
        ]
    )
    html = _build(tmp_path, performance=bench_rows)
    section = _section(html, "performance")
    table = re.search(r"<table id=\"pysph\">.*?</table>", section, re.S).group(0)
    assert "plate160" in table and "14.7x" in table and "0.02923" in table
    assert "PySPH not installed" in table  # plate320 has no PySPH row
    quick = _section(_build(tmp_path, performance=bench_rows.iloc[:1]), "performance")
    assert '<table id="pysph">' not in quick and "benchmark: full" in quick


def test_figures_are_shown_at_their_size_in_inches(tmp_path):
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(5, 2))
    fig.savefig(tmp_path / "f.png", dpi=style.DPI)
    plt.close(fig)
    shown = report.figure(tmp_path / "f.png", "c")
    assert shown.width == 5 * report.CSS_DPI  # 9 pt in the figure is 9 pt on the page
    assert (
        report.png_size(PNG) is None
        and report.figure(
            tmp_path / "s.png" if (tmp_path / "s.png").exists() else tmp_path / "f.png", "c"
        ).width
    )


# -- words --------------------------------------------------------------------------------

# words of the people and tools that made the code, not of its results
INTERNAL_WORDS = re.compile(
    r"\b(issues?|as asked|stop note|stop|sessions?|reviews?|reviewers?|mends?|mended|"
    r"warm[ _-]worker|todo|fixme)\b",
    re.I,
)
# the nouns generated text counts
COUNTED = (
    "run|claim|case|study|operator|kernel|quantity|point|entry|ghost|particle|crossing|row|"
    "seed|mode|panel|pair|step|layer|neighbour|configuration|figure|cell|value|method"
)
PLURALS = {"study": "studies", "quantity": "quantities", "entry": "entries"}
COUNTED_PLURAL = "|".join(PLURALS.get(n, n + "s") for n in COUNTED.split("|"))
NUMBER_WORDS = r"(?:more |other |SPH |passing |ok )*"
ONE_WITH_PLURAL = re.compile(rf"(?<![.\d])\b1 {NUMBER_WORDS}({COUNTED_PLURAL})\b")
# a whole number (not the end of 0.276), not a noun before a noun ('200 neighbour
# pairs', '36 operator and kernel pairs'), not a name ('ISO 10211 case 1')
MANY_WITH_SINGULAR = re.compile(
    rf"(?<![.\d])\b(?:0|[2-9]|[1-9][0-9]+) {NUMBER_WORDS}({COUNTED})\b"
    r"(?![-_/=]| [a-z]+s\b| [0-9]|,| and | or )"
)


def wording_mistakes(text: str) -> list[str]:
    """Internal words, plurals that disagree with their number, nan and '0 of 0' in
    ``text``, each with its context."""
    found = []
    for pattern, keep in (
        (INTERNAL_WORDS, lambda m: True),
        (ONE_WITH_PLURAL, lambda m: True),
        (MANY_WITH_SINGULAR, lambda m: True),
        (re.compile(r"\bnan\b|\b0 of (?:the )?0\b|at no nx run", re.I), lambda m: True),
    ):
        found += [
            text[max(0, m.start() - 40) : m.end() + 20] for m in pattern.finditer(text) if keep(m)
        ]
    return found


def page_text(html: str) -> str:
    """The words a reader sees: no style, no tags, entities decoded, spaces collapsed."""
    html = re.sub(r"<style>.*?</style>", " ", html, flags=re.S)
    return re.sub(r"\s+", " ", html_unescape(re.sub(r"<[^>]+>", " ", html)))


def test_the_wording_check_finds_each_kind_of_mistake():
    for wrong in (
        "as the issue asks",
        "the warm worker",
        "1 more claims are not evaluated",
        "of 1 SPH runs",
        "2 run of the case",
        "at no nx run (10, 20)",
        "order nan",
        "0 of 0 runs",
    ):
        assert wording_mistakes(f"Some text: {wrong}."), wrong
    assert (
        wording_mistakes("1 run has 2 runs; 1 more claim is; 1 holds; its error stops falling")
        == []
    )


def test_the_page_and_the_readme_use_plain_words_and_right_plurals(tmp_path, request):
    """Rendered pages (every section; a case whose one SPH run fails, one claim not
    evaluated, a study on a disk) and the README: no internal words, plurals that agree,
    no nan, and the wordings that replaced the wrong ones."""
    from analysis.studies import findings

    disk = {
        **PROBLEM,
        "description": "a disk, convective wall",
        "domain": {"disk": {"center": [0, 0], "radius": 1}},
        "boundary": {"wall": {"type": "robin", "h": 2, "T_inf": 0}},
    }
    unevaluated = _claims(study="not_selected").assign(
        claim="3", as_printed_verdict="not evaluated", done_right_verdict="not evaluated"
    )
    png = tmp_path / "d.png"
    png.write_bytes(PNG)
    pages = [
        _every_section(tmp_path, request),
        _every_section(
            tmp_path,
            request,
            probes=((10, 2.3),),
            problems={"mode": PROBLEM, "disk": disk},
            studies={"s": STUDY, "d": {**STUDY, "problem": "disk"}},
            study_parts={
                name: {"table": _study_table(study=name), "convergence": _convergence()}
                | {"plot": str(png)}
                for name in ("s", "d")
            },
            claims=pd.concat([_claims(study="s"), unevaluated], ignore_index=True),
            findings=[
                findings.ClaimCounts(1, {"partly": 1}, {"partly": 1}, (), not_evaluated=1),
                findings.StandardPassed((), ("toy",)),
            ],
        ),
    ]
    for html in pages:
        assert wording_mistakes(page_text(html)) == [], wording_mistakes(page_text(html))
    text = page_text(pages[1])
    assert "corrected / cubic_spline in none of its runs (nx = 10)" in text
    assert "its one SPH run does not have every quantity within its tolerance" in text
    assert "1 more claim is not evaluated (its study is not in this build)" in text
    assert "reference: the exact (Bessel-series) solution [analytic]" in text
    assert "reference: the exact (Fourier-series) solution [analytic]" in text  # the box
    readme = (Path(__file__).parents[2] / "README.md").read_text()
    assert wording_mistakes(readme) == []


def test_the_page_says_where_each_operator_comes_from(tmp_path):
    """A reader who knows SPHinXsys finds brookshaw_tensor's origin; every registered
    operator has its reference, with or without a scorecard."""
    from sph.discretise.operators import OPERATORS

    table = report.operators_table()
    sources = {row[0].text: row[1].text for row in table.rows}
    assert set(sources) == {entry.name for entry in OPERATORS.entries()}
    assert all(text and text != "–" for text in sources.values())
    assert "SPHinXsys" in sources["brookshaw_tensor"] and "2003" in sources["brookshaw_tensor"]
    assert "Brookshaw 1985" in sources["gradient"]
    text = page_text(_build(tmp_path))  # no scorecard: the operators have a section of their own
    assert "Where each operator comes from" in text and "as in SPHinXsys" in text

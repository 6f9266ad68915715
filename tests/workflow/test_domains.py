"""Domains beyond boxes in the workflow: the exact-expression reference, the config key
``domains`` and its checks, the report's "Domains beyond boxes" read from constructed tables,
and a small workflow (tests/workflow/domains_config.yaml) whose tables hold the orders the theory
gives and whose report states them; the default config's studies and lint."""

import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from workflow_helpers import snakemake

import sph
from analysis.measure import references
from analysis.report import page as report
from analysis.report import text as report_text
from analysis.report.sentences import sentences
from analysis.studies import domain_findings
from analysis.workflow.config import ConfigError, make_plan

pytestmark = pytest.mark.workflow  # every test here runs Snakemake

ROOT = Path(__file__).resolve().parents[2]
CONFIG = Path(__file__).with_name("domains_config.yaml")

CORNER = "(x**2 + y**2)**(1/3) * sin(2/3*where(atan2(y, x) < 0, atan2(y, x) + 2*pi, atan2(y, x)))"
J01 = 2.404825557695773


def _problem(name):
    return {k: v for k, v in sph.problem.catalogue.load()[name].items() if k != "description"}


def _plan_errors(config):
    with pytest.raises(ConfigError) as error:
        make_plan(config, ROOT)
    return error.value.lines


# -- the exact reference -------------------------------------------------------------------


def test_exact_reference_evaluates_its_expression_and_matches_the_series():
    disk = _problem("disk_mode")
    x = np.array([[0.0, 0.0], [0.3, -0.4], [0.0, 0.99]])
    times = np.array([0.0, 0.05])
    u = f"exp(-{J01!r}**2*t)*j0({J01!r}*sqrt(x**2 + y**2))"
    exact = references.at_particles(disk, x, times, "exact", {"u": u}, cache_dir=None)
    series = references.at_particles(disk, x, times, "analytic")
    assert np.allclose(exact, series, atol=1e-10)
    corner = references.solve(
        _problem("l_corner"),
        np.array([[-0.5, 0.0], [0.0, -0.5]]),
        np.array([np.inf]),
        "exact",
        {"u": CORNER},
    )
    # theta = pi and 3 pi / 2: r^(2/3) sin(2 pi / 3) and r^(2/3) sin(pi)
    assert np.allclose(corner[0], [0.5 ** (2 / 3) * math.sin(2 * math.pi / 3), 0.0], atol=1e-12)


@pytest.mark.parametrize(
    "options, key, text",
    [
        ({}, "reference_options.u", "needs the solution"),
        ({"u": "x*"}, "reference_options.u", "cannot parse"),
        ({"u": "x + t"}, "reference_options.u", "steady"),
        ({"v": "x"}, "reference_options.v", "unknown option"),
    ],
)
def test_a_bad_exact_reference_is_refused_before_any_job(options, key, text):
    config = {
        "studies": {
            "c": {"problem": "l_corner", "reference": "exact", "reference_options": options}
        }
    }
    (line,) = _plan_errors(config)
    assert f"study 'c', key '{key}'" in line and text in line, line


def test_an_unknown_reference_names_exact_among_the_valid_ones():
    (line,) = _plan_errors({"studies": {"c": {"problem": "l_corner", "reference": "exakt"}}})
    assert "did you mean 'exact'" in line and "valid: analytic, fd, fem" in line


# -- the domains key -----------------------------------------------------------------------


def test_domains_mistakes_are_reported_together_naming_the_key():
    config = yaml.safe_load(CONFIG.read_text())
    config["domains"] = {
        "studies": ["disk", "nope"],
        "corners": {"disk2": {"angle": 270}},
        "figures": {
            "corner": {"kind": "particles", "problem": "l_corner"},  # a study's name
            "ball": {"kind": "particles", "problem": "cube_3d"},  # 3D
            "maps": {"kind": "error_maps", "problem": "disk_mode", "operators": ["corected"]},
            "ref": {"kind": "error_maps", "problem": "l_corner", "reference": "exact"},
            "gone": {"kind": "particles", "problem": "no_such"},
        },
    }
    lines = "\n".join(_plan_errors(config))
    for expected in (
        "domains.studies: unknown study 'nope'",
        "domains.corners.disk2: not one of",
        "domains.figures.corner: the name of a study",
        "domains.figures.ball.problem",
        "domains.figures.maps: operator corected",
        "domains.figures.ref.reference_options.u",
        "domains.figures.gone.problem: unknown problem 'no_such'",
    ):
        assert expected in lines, (expected, lines)


def test_the_default_config_studies_shapes_with_every_treatment_and_distribution():
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    plan = make_plan(config, ROOT)
    domains = plan.config["domains"]
    assert set(domains["studies"]) <= set(plan.studies) and "l_corner" in domains["corners"]
    for shape in ("disk", "annulus"):
        specs = [
            plan.full[(s, r.run_id)]
            for s in (f"{shape}_lattice", f"{shape}_relaxed")
            for r in plan.runs[s]
        ]
        kinds = {(s["operator"], s["ghosts"], s["particles"], s["jitter"]) for s in specs}
        for operator in ("gradient", "corrected"):
            for ghosts in ("mirror", "wall"):
                for particles, jitter in (("lattice", 0.0), ("lattice", 0.1), ("relaxed", 0.0)):
                    assert (operator, ghosts, particles, jitter) in kinds
        assert {s["nx"] for s in specs} == {16, 32, 64}
    assert plan.studies["l_corner"]["reference"] == "exact"
    assert plan.studies["fin_3d"]["reference"] == "fem"
    assert set(domains["figures"]) == {
        "shapes_particles",
        "shapes_errors_disk",
        "shapes_errors_corner",
    }


# -- the report's section, from constructed tables ----------------------------------------


def _convergence(rows):
    return pd.DataFrame(rows)


def test_section_states_the_orders_and_the_runs_not_ok_from_the_tables(tmp_path):
    conv = _convergence(
        [
            {
                "operator": "corrected",
                "ghosts": "mirror",
                "jitter": 0.0,
                "l2_rel@nx=16": 3e-3,
                "l2_rel@nx=32": 8e-4,
                "l2_rel@nx=64": 2e-4,
                "n_fitted": 3,
                "order_l2_rel": 1.953,
                "order_last_l2_rel": 2.0,
                "order_linf": 1.712,
                "order_last_linf": 1.8,
                "note": "",
            },
            {
                "operator": "corrected",
                "ghosts": "wall",
                "jitter": 0.1,
                "l2_rel@nx=16": float("nan"),
                "l2_rel@nx=32": float("nan"),
                "l2_rel@nx=64": float("nan"),
                "n_fitted": 0,
                "order_l2_rel": float("nan"),
                "order_last_l2_rel": float("nan"),
                "order_linf": float("nan"),
                "order_last_linf": float("nan"),
                "note": "nx=16: diverged (diverged at step 7 of 10 (t = 0.1)), not fitted; nx=32: diverged "
                "(x), not fitted; nx=64: diverged (y), not fitted; fewer than 2 ok points: no order",
            },
            {
                "operator": "gradient",
                "ghosts": "mirror",
                "jitter": 0.0,
                "l2_rel@nx=16": 3.01e-3,
                "l2_rel@nx=32": 8.02e-4,
                "l2_rel@nx=64": 2.01e-4,
                "n_fitted": 3,
                "order_l2_rel": 1.95,
                "order_last_l2_rel": 2.0,
                "order_linf": 0.5,
                "order_last_linf": 0.4,
                "note": "",
            },
        ]
    )
    table = pd.DataFrame({"particles": ["lattice"] * 9, "status": ["ok"] * 9})
    studies = {"s": {"problem": "disk_mode", "reference": "analytic", "convergence": {}}}
    parts = {"s": {"convergence": conv, "table": table}}
    rows = domain_findings.domain_orders(["s"], studies, parts)
    assert list(rows["distribution"]) == ["lattice", "lattice + jitter 0.1", "lattice"]
    assert rows.loc[1, "not ok"] == "diverged at nx = 16, 32, 64"
    findings = domain_findings.findings(domain_findings.sort_methods(rows))
    text = " ".join(t for f in findings for t in sentences(f))
    assert (
        "gradient: order 1.95 (mirror, lattice) in l2_rel, 0.50 (mirror, lattice) in linf" in text
    )
    assert "corrected: order 1.95 (mirror, lattice) in l2_rel" in text
    assert "over 1 of 2 wall treatment x distribution combinations" in text
    assert "no order with wall, lattice + jitter 0.1 (diverged at nx = 16, 32, 64)" in text
    assert (
        "gradient and corrected give the same l2_rel at every nx with mirror, lattice (within 0.5%)"
        in text
    )
    html = report.domains_html(
        {"studies": ["s"], "corners": {}},
        studies,
        parts,
        {"disk_mode": sph.problem.catalogue.load()["disk_mode"]},
        [],
        "results",
        [],
    )
    assert html.index(">gradient<") < html.index(">corrected<")  # the registry's order
    assert "disk, centre (0, 0), radius 1" in html


def test_a_step_up_in_a_falling_series_is_named_with_its_numbers():
    rows = pd.DataFrame(
        [
            {
                "operator": "corrected",
                "ghosts": "mirror",
                "distribution": "lattice",
                "norm": "l2_rel",
                "variable": "nx",
                "l2_rel@nx=16": 0.047,
                "l2_rel@nx=24": 0.0153,
                "l2_rel@nx=32": 0.0204,
                "finest nx": 32,
                "l2_rel at finest": 0.0204,
                "order_l2_rel": 1.3,
                "order_linf": 0.69,
                "not ok": "",
            }
        ]
    )
    (text,) = (t for f in domain_findings.findings(rows) for t in sentences(f))
    assert (
        "not monotone: l2_rel rises with mirror, lattice from 0.015 at nx = 24 to 0.02 at nx = 32"
        in text
    )


def test_corner_findings_set_the_orders_against_the_theory():
    rows = pd.DataFrame(
        [
            {
                "operator": "corrected",
                "ghosts": "mirror",
                "norm": "l2_rel",
                "order_linf": 0.639,
                "order_l2": 1.306,
                "order_linf_vs_fem": 0.644,
                "order_l2_vs_fem": 1.242,
                "not ok": "",
            }
        ]
    )
    theory, measured, versus = sentences(domain_findings.corner_orders(rows, 270))
    assert "λ = π / ω = 0.667" in theory and "order 0.67, linf" in theory and "order 1.33" in theory
    assert "corrected / mirror: 0.64 in linf (-0.03) and 1.31 in l2 (-0.03)" in measured
    assert "finite elements" in versus and "0.64 (linf), 1.24 (l2)" in versus


def test_shapes_read_as_text():
    problems = sph.problem.catalogue.load()
    assert (
        report_text.domain_text(problems["annulus_steady"]["domain"])
        == "annulus, centre (0, 0), radii 0.5 to 1"
    )
    assert (
        report_text.domain_text(problems["l_corner"]["domain"])
        == "([-1, 1] × [-1, 1]) minus ([0, 1] × [-1, 0])"
    )
    assert report_text.domain_text(problems["fin_3d"]["domain"]).startswith(
        "union of ([0, 1] × [0, 0.25] × [0, 0.25]) and"
    )
    fin = problems["fin_3d"]
    assert (
        report_text.boundary_text(fin["boundary"], 3, fin["domain"])
        == "z-: u = 1; every other part: -k du/dn = 2 (u - 0)"
    )


# -- a small workflow ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    work = tmp_path_factory.mktemp("domains")
    (work / "config").mkdir()
    shutil.copy(CONFIG, work / "config" / "config.yaml")
    snakemake(work, "-c2", "-q")
    return work


def test_the_tables_hold_the_orders_the_theory_gives(built):
    disk = pd.read_csv(built / "results/tables/disk_convergence.csv").set_index("operator")
    # corrected is second order (the Bessel mode: linf above 1.5 as in tests/test_shapes.py)
    assert disk.loc["corrected", "order_l2_rel"] > 1.8 and disk.loc["corrected", "order_linf"] > 1.5
    corner = pd.read_csv(built / "results/tables/corner_convergence.csv").iloc[0]
    # the re-entrant corner limits corrected to h^(2/3) pointwise and h^(4/3) in L2
    assert 0.55 < corner["order_linf"] < 0.8 and 1.15 < corner["order_l2"] < 1.5
    assert (pd.read_csv(built / "results/tables/corner.csv")["status"] == "ok").all()


def test_the_report_section_states_the_tables_numbers_and_shows_the_figures(built):
    html = (built / "results/report.html").read_text()
    section = html[html.index("id='domains'") : html.index("id='studies'")]
    corner = pd.read_csv(built / "results/tables/corner_convergence.csv").iloc[0]
    assert f"corrected / mirror: {corner['order_linf']:.2f} in linf" in section
    assert f"{corner['order_l2']:.2f} in l2" in section
    disk = pd.read_csv(built / "results/tables/disk_convergence.csv").set_index("operator")
    assert (
        f"corrected: order {disk.loc['corrected', 'order_l2_rel']:.2f} (mirror, lattice)" in section
    )
    assert section.count("data:image/png;base64,") == 2
    for caption in ("Particles of the disk (test).", "Errors on the L-shape (test)."):
        assert caption in section
    for name in ("disk_particles", "corner_errors"):
        assert (built / f"results/figures/{name}.svg").exists()
        assert (built / f"results/logs/figures/{name}.log").exists()
    assert "Nothing to be done" in (p := snakemake(built, "-n")).stdout + p.stderr


def test_lint_is_clean_for_this_config_and_the_default_one(built):
    for workdir in (built, ROOT):
        proc = snakemake(workdir, "--lint", check=False)
        assert (
            "Congratulations, your workflow is in a good condition" in proc.stdout + proc.stderr
        ), proc.stdout[-2000:] + proc.stderr[-2000:]

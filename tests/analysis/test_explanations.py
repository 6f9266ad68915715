"""The explanations of odd results (analysis.studies.explanations) on constructed tables:
claim 1's numbers and the decay-rate bias of its done-right run, the muller kernel's
neighbours, each present only when the observation holds."""

import json
import math

import pandas as pd
import pytest

from analysis.studies import explanations

BAR = {
    "dim": 1,
    "domain": [[0, 1]],
    "diffusivity": 0.1,
    "initial": "sin(pi*x)",
    "boundary": {"default": {"type": "dirichlet", "value": 0}},
    "t_end": 1.0,
}
SETTINGS = {
    "claim1": {
        "as_printed": {"study": "bar", "match": {"ghosts": "phantom"}},
        "done_right": {"study": "bar", "match": {"ghosts": "mirror"}},
        "norm": "l2_rel_vs_fd",
    }
}
STUDIES = {"bar": {"problem": "bar"}}


def claim(ap_fd, dr_fd, ap_exact, dr_exact):
    row = {
        "claim": "1",
        "as_printed_numbers": json.dumps({"l2_rel_vs_fd": ap_fd, "l2_rel_vs_exact": ap_exact}),
        "done_right_numbers": json.dumps({"l2_rel_vs_fd": dr_fd, "l2_rel_vs_exact": dr_exact}),
    }
    return pd.DataFrame([row])


def runs(he_mirror, he_phantom, e_mirror):
    base = {"status": "ok", "operator": "laplace", "h_factor": 1.2, "t_end": 1.0}
    return pd.DataFrame(
        [
            {**base, "ghosts": "phantom", "l2_rel": 0.03, "heat_error": he_phantom},
            {**base, "ghosts": "mirror", "l2_rel": e_mirror, "heat_error": he_mirror},
        ]
    )


def explain(claims, table, problem=BAR):
    return explanations.claim_explanations(
        claims, {"bar": table}, SETTINGS, STUDIES, {"bar": problem}
    )


def test_claim1_reads_both_cases_and_the_bias_of_the_done_right_run():
    (note,) = explain(claim(0.0296, 0.0577, 0.0296, 0.0574), runs(-0.057356, 0.013478, 0.057356))
    assert (note.done_right, note.as_printed) == (0.0577, 0.0296)
    assert note.exact == (0.0574, 0.0296)  # within 10 % of the FD errors: FD is not the cause
    a = note.amplitude
    assert a.bias == pytest.approx(-math.log1p(-0.057356) / (0.1 * math.pi**2), rel=1e-12)
    assert a.k2_pi2 == pytest.approx(1.0, rel=1e-12) and a.t_end == 1.0
    assert (a.ghosts, a.operator, a.heat_error) == ("mirror", "laplace", -0.057356)
    assert a.opposite == ("phantom", 0.013478)  # the as-printed run's heat_error is positive


def test_claim1_explains_only_what_holds():
    # FD far from the exact solution: that part is left out
    (note,) = explain(claim(0.0296, 0.0577, 0.01, 0.02), runs(-0.057356, 0.013478, 0.057356))
    assert note.exact is None and note.amplitude is not None
    (note,) = explain(claim(0.0296, 0.0577, 0.0296, 0.04), runs(-0.057356, 0.013478, 0.057356))
    assert note.exact is None  # the done-right case's errors 30 % apart
    # the same sign for both runs: no compensation to name
    (note,) = explain(claim(0.011, 0.033, 0.0111, 0.0332), runs(-0.0332, -0.005, 0.0332))
    assert note.amplitude.opposite is None
    # heat_error not the size of l2_rel: the error is not one of the amplitude
    (note,) = explain(claim(0.0296, 0.0577, 0.0296, 0.0574), runs(-0.03, 0.01, 0.057356))
    assert note.amplitude is None
    # no single mode (two modes in u0): no rate to speak of
    two = {**BAR, "initial": "sin(pi*x) + 0.5*sin(2*pi*x)"}
    (note,) = explain(claim(0.0296, 0.0577, 0.0296, 0.0574), runs(-0.057, 0.01, 0.057), two)
    assert note.amplitude is None
    # done right closer to FD: nothing to explain
    assert explain(claim(0.05, 0.01, 0.05, 0.01), runs(-0.01, 0.01, 0.01)) == []


def muller_table(e_muller, he_muller):
    rows = []
    for kernel, e, neighbours in (("cubic_spline", 0.02, 20), ("quintic_spline", 0.01, 36)):
        rows += [{"kernel": kernel, "l2_rel": e, "neighbours": neighbours, "heat_error": e}]
    rows.append({"kernel": "muller", "l2_rel": e_muller, "neighbours": 4, "heat_error": he_muller})
    return pd.DataFrame(
        [
            {
                "status": "ok",
                "operator": "gradient",
                "nx": nx,
                "n_particles": nx * nx,
                "n_pairs": r["neighbours"] * nx * nx,
                "h_factor": 1.2,
                "t_end": 0.05,
                **{k: v for k, v in r.items() if k != "neighbours"},
            }
            for r in rows
            for nx in (20, 40)
        ]
    )


def test_the_muller_explanation_counts_the_neighbours_and_the_rate():
    mode = {**BAR, "dim": 2, "domain": [[0, 1], [0, 1]], "initial": "sin(pi*x)*sin(pi*y)"}
    mode["diffusivity"] = 1.0
    (note,) = explanations.support_explanations(muller_table(1.17, 1.17), mode)
    assert (note.operator, note.nx, note.l2_rel) == ("gradient", 40, 1.17)
    assert note.others_l2_rel == (0.01, 0.02)
    assert (note.neighbours, note.others_neighbours) == (4, (20, 36))
    assert note.rate == pytest.approx(1 - math.log1p(1.17) / (2 * math.pi**2 * 0.05), rel=1e-12)
    # an error far from the heat_error: not the rate's
    (note,) = explanations.support_explanations(muller_table(1.17, 0.3), mode)
    assert note.rate is None
    # an error near 1 but not 5x the other kernels'; an error well below 1
    assert explanations.support_explanations(muller_table(0.09, 0.09), mode) == []
    assert explanations.support_explanations(muller_table(0.15, 0.15), mode) == []
    # near 1 but the other kernels' errors within 5x of it
    close = muller_table(0.3, 0.3)
    close.loc[close["kernel"] != "muller", "l2_rel"] = 0.1
    assert explanations.support_explanations(close, mode) == []
    # no muller kernel in the table
    table = muller_table(1.17, 1.17)
    assert explanations.support_explanations(table[table["kernel"] != "muller"], mode) == []

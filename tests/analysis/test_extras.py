"""What a build makes beside its studies (analysis.workflow.config.extras): the default
config alone builds every extra it sets; a user's config that selects studies (`only:`)
gets only the extras it sets itself or whose studies it selects
(docs/workflow-config.md, "A config of your own"). The Snakefile's side, on
examples/my_study.yaml: tests/workflow/test_extras.py."""

from pathlib import Path

import pytest
import yaml

from analysis.workflow.config import extras, user_config, with_defaults

ROOT = Path(__file__).resolve().parents[2]
DEFAULT = ROOT / "config" / "config.yaml"
MINE = {"problem": "mode_2d", "sweep": {"nx": [10, 20]}}


@pytest.fixture(scope="module")
def default():
    return yaml.safe_load(DEFAULT.read_text())


def built(user: dict | None):
    """The extras of the default config with ``user`` merged over it (as Snakemake does)."""
    from snakemake.utils import update_config

    merged = yaml.safe_load(DEFAULT.read_text())
    update_config(merged, user or {})
    config = with_defaults(merged)
    return extras(config, list(config["only"]) or list(config["studies"]), user)


def test_the_default_config_alone_builds_every_extra(default):
    alone = built(None)
    assert alone.benchmark == "quick" and alone.maps and alone.symbol and alone.scorecard
    assert set(alone.standard_cases) == set(default["standard_cases"])
    assert alone.domain_figures == list(default["domains"]["figures"]) and alone.wall_accuracy
    assert alone.peclet and alone.nonlinear
    # a config that only adds a study builds the default's extras too
    adds = built({"studies": {"mine": MINE}})
    assert adds == alone


def test_a_user_config_with_only_gets_only_its_studies(default):
    own = built({"only": ["mine"], "studies": {"mine": MINE}})
    assert own.benchmark == "none"
    assert not (own.maps or own.symbol or own.scorecard or own.wall_accuracy)
    assert not (own.peclet or own.nonlinear)
    assert own.standard_cases == {} and own.domain_figures == [] and own.domain_studies == []


def test_a_user_config_with_only_gets_the_extras_it_sets(default):
    figure = {"kind": "particles", "problem": "disk_mode", "fixed": {"nx": 12}}
    own = built(
        {
            "only": ["mine"],
            "studies": {"mine": MINE},
            "benchmark": "full",
            "maps": {"error": {"nxs": [16, 32]}},
            "domains": {"figures": {"mine_particles": figure}},
        },
    )
    assert own.benchmark == "full" and own.maps and not own.symbol and not own.scorecard
    assert own.domain_figures == ["mine_particles"] and not own.wall_accuracy  # not the default's
    mine = {"only": ["mine"], "studies": {"mine": MINE}}
    assert built({**mine, "symbol": {"dims": [2]}}).symbol
    assert built({**mine, "nonlinear": {"operators": ["corrected"]}}).nonlinear
    # an empty setting asks for nothing (Snakemake's merge keeps the default's under it)
    assert not built({**mine, "maps": {}}).maps


def test_a_user_config_that_selects_a_default_study_gets_that_studys_extras(default):
    jitter = built({"only": ["jitter"]})  # read by the scorecard, which reads the symbols
    assert jitter.scorecard and jitter.symbol and not jitter.maps and jitter.benchmark == "none"
    assert jitter.standard_cases == {} and jitter.domain_figures == []
    case = built({"only": ["nafems_t4", "disk_lattice"]})
    assert set(case.standard_cases) == {"nafems_t4"} and case.domain_studies == ["disk_lattice"]
    assert case.domain_figures == list(default["domains"]["figures"]) and case.wall_accuracy
    assert case.scorecard  # disk_lattice is one of its geometry studies


def test_user_config_merges_the_given_files_but_the_default_and_the_command_line(tmp_path):
    (tmp_path / "a.yaml").write_text(yaml.safe_dump({"only": ["a"], "maps": {"error": {}}}))
    (tmp_path / "b.json").write_text('{"only": ["b"], "title": "B"}')
    assert user_config([DEFAULT], DEFAULT) is None  # the default config alone
    assert user_config([], DEFAULT, {"only": ["x"]}) == {"only": ["x"]}  # --config only=[x]
    assert user_config([DEFAULT, tmp_path / "a.yaml", tmp_path / "b.json"], DEFAULT) == {
        "only": ["b"],
        "maps": {"error": {}},
        "title": "B",
    }
    assert user_config([tmp_path / "a.yaml"], DEFAULT, {"benchmark": "quick"})["benchmark"] == (
        "quick"
    )


def test_nonlinear_is_built_only_for_the_studies_it_sets():
    """A config of its own without nonlinear: (its schema default holds an empty list of
    linked studies) builds none of it; the pair rules need their four keys together."""
    from analysis.workflow.config import ConfigError, make_plan

    config = with_defaults({"title": "t", "studies": {"mine": MINE}})
    assert config["nonlinear"] == {"studies": []}
    assert not extras(config, ["mine"], None).nonlinear
    stefan = {"operators": ["gradient"], "stefan_numbers": [1], "T_0": [0], "nx": [10, 20]}
    fronts = with_defaults(
        {
            "title": "t",
            "studies": {"mine": MINE},
            "nonlinear": {"stefan": {**stefan, "default_nx": 10}},
        }
    )
    assert extras(fronts, ["mine"], None).nonlinear
    with pytest.raises(ConfigError, match="'slab' is a dependency of 'operators'"):
        make_plan(
            {"title": "t", "studies": {"mine": MINE}, "nonlinear": {"operators": ["gradient"]}}
        )

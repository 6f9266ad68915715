"""Check a workflow config (docs/workflow-config.md) and expand it into a plan of runs.

The schema (``config/schema.yaml``) is the one place that fixes the config's shape and its
defaults. :func:`make_plan` validates the config against it once a process
(``snakemake.utils.validate``, which fills the defaults in; the Snakefile takes the
filled-in config from the plan) and collects every complaint when it is not valid. It
then checks what a schema cannot: every study names a known problem, reference method, claim and run-spec
key, and every run spec parses (``sph.parse_spec``). Any error names the study, the run
and the key, before any job runs.

Problems come from the catalogue (``problem_catalogue``: ``builtin``, the catalogue
shipped with ``sph``; a YAML file of name -> problem keys; or ``""`` for none), updated by
the config's own ``problems:`` section.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import yaml

import reference
import sph
from analysis.measure.references import EXACT, exact_expression, methods, unknown_method
from analysis.measure.tables import table_columns
from analysis.studies.claims import CLAIMS, config_key
from analysis.studies.standard import CASES as STANDARD_CASES
from analysis.studies.standard import case_checks, check_label, check_options
from analysis.workflow.expansion import (
    Run,
    StudyError,
    apply,
    coerce,
    config_problems,
    expand,
)
from sph.problem.errors import SpecError
from sph.problem.validate import did_you_mean

SCHEMA = Path(__file__).resolve().parents[2] / "config" / "schema.yaml"


def with_defaults(config: Mapping) -> dict:
    """A copy of ``config`` checked against the schema (``snakemake.utils.validate``), with
    the schema's defaults filled in; raises at its first error."""
    from snakemake.utils import validate

    filled = json.loads(json.dumps(config, default=str))
    validate(filled, str(SCHEMA), set_default=True)
    return filled


def _checked(config: Mapping) -> tuple[dict | None, list[str], set[str]]:
    """``config`` with the schema's defaults, the schema's complaints and the studies it
    refused: one validation when it is valid; when not, every complaint
    (``schema_errors``), and the config less what the schema refused (a study, a figure, a
    key that takes its default again: ``_without_schema_errors``) if that leaves a valid
    one, so that the rest is checked in the same pass; else None."""
    from snakemake.exceptions import WorkflowError

    try:
        return with_defaults(config), [], set()
    except WorkflowError:
        found = schema_errors(config)
        rest, refused = _without_schema_errors(config, found)
        lines = [line for _path, line in found]
        return (None if rest is None else with_defaults(rest)), lines, refused


# the keys of the config's nonlinear: that make its own studies (rules pair_rules, stefan)
NONLINEAR_STUDIES = {"operators", "stefan"}


@dataclass
class Extras:
    """What a build makes beside its studies' tables and plots (the paper figures and the
    claims follow their studies), by :func:`extras` (docs/workflow-config.md, "A config of
    your own")."""

    benchmark: str = "none"  # the benchmark run: none, quick or full
    maps: bool = False
    symbol: bool = False
    scorecard: bool = False
    standard_cases: dict = field(default_factory=dict)  # case -> entry, its selected studies
    domain_studies: list = field(default_factory=list)  # the selected studies of domains
    domain_figures: list = field(default_factory=list)  # the names of domains.figures drawn
    wall_accuracy: bool = False  # claim 7's comparison (domains.wall_accuracy)
    peclet: bool = False  # SPH against the Eulerian solvers over Péclet numbers (peclet:)
    nonlinear: bool = False  # the pair rules on k(T) and the Stefan fronts (nonlinear:)


@dataclass
class Plan:
    """The checked workflow: problems, study settings (defaults filled), runs per study."""

    problems: dict
    studies: dict
    config: dict = field(default_factory=dict)  # the whole config, schema defaults filled in
    root: str = "results"  # where this config's outputs go
    runs: dict = field(default_factory=dict)  # study -> list[Run]
    selected: list = field(default_factory=list)
    full: dict = field(default_factory=dict)  # (study, run_id) -> spec with defaults filled
    domain_figures: dict = field(default_factory=dict)  # name -> run spec of a domains figure
    wall_accuracy: dict = field(default_factory=dict)  # the run spec of claim 7's comparison
    refused: set = field(default_factory=set)  # studies the schema refused (reported already)
    extras: Extras = field(default_factory=lambda: Extras())  # what is built beside the studies

    def run(self, study: str, run_id: str) -> Run:
        for run in self.runs[study]:
            if run.run_id == run_id:
                return run
        raise KeyError(f"study {study!r} has no run {run_id!r}")

    def find(self, study: str, match: Mapping | None = None) -> list[Run]:
        """The runs of ``study`` whose spec has every value of ``match`` (dotted keys allowed)."""
        return [
            r
            for r in self.runs.get(study, [])
            if _spec_matches(self.full.get((study, r.run_id), r.spec), match or {})
        ]

    def pair(self, case: Mapping) -> tuple | None:
        """Claim 2: the two runs of ``case`` (match + compare {key: [a, b]}), as (path, id)."""
        compare = dict(case.get("compare") or {"operator": ["laplace", "gradient"]})
        ((key, values),) = compare.items()
        found = []
        for value in values[:2]:
            runs = self.find(case["study"], {**(case.get("match") or {}), key: value})
            if len(runs) != 1:
                return None
            found.append((f"{self.root}/runs/{case['study']}/{runs[0].run_id}.npz", runs[0].run_id))
        return tuple(found)

    def run_ids(self, study: str) -> list[str]:
        return [r.run_id for r in self.runs[study]]

    def run_paths(self, study: str) -> list[str]:
        return [f"{self.root}/runs/{study}/{r.run_id}.npz" for r in self.runs[study]]


def _spec_matches(spec: Mapping, match: Mapping) -> bool:
    for key, want in match.items():
        value = spec
        for part in key.split("."):
            if not isinstance(value, Mapping) or part not in value:
                value = None
                break
            value = value[part]
        want = coerce(want)
        if (
            isinstance(want, (int, float))
            and not isinstance(want, bool)
            and isinstance(value, (int, float))
            and not isinstance(value, bool)
        ):
            if abs(float(value) - float(want)) > 1e-12 * max(1.0, abs(float(want))):
                return False
        elif value != want:
            return False
    return True


def check_problems(problems: Mapping[str, Mapping]) -> list[str]:
    """One line per problem that does not parse."""
    errors = []
    for name, problem in problems.items():
        try:
            sph.parse_problem(problem)
        except SpecError as err:
            errors.append(f"problems.{name}.{err}")
    return errors


def results_root(config: Mapping, configfiles, default_config: str | Path) -> str:
    """Where a config's outputs go: its ``results`` key if set; else ``results`` for the
    default config alone and ``results/<stem>`` for a config file given on the command line
    (the last one), so that a user's studies never overwrite the default results."""
    if config.get("results"):
        return str(config["results"]).rstrip("/")
    default = Path(default_config).resolve()
    given = [Path(p) for p in configfiles or () if Path(p).resolve() != default]
    return f"results/{given[-1].stem}" if given else "results"


def user_config(
    configfiles, default_config: str | Path, overrides: Mapping | None = None
) -> dict | None:
    """What the user's own config sets, or None for the default config alone: the files
    given with ``--configfile`` (the default config aside), merged in order as Snakemake
    merges them, then the values given with ``--config``."""
    from snakemake.common.configfile import load_configfile
    from snakemake.utils import update_config

    default = Path(default_config).resolve()
    files = [Path(p) for p in configfiles or () if Path(p).resolve() != default]
    if not files and not overrides:
        return None
    user: dict = {}
    for path in files:
        update_config(user, load_configfile(str(path)))
    update_config(user, json.loads(json.dumps(dict(overrides or {}), default=str)))
    return user


def extras(config: Mapping, selected: list, user: Mapping | None = None) -> Extras:
    """What a build makes beside the studies of ``selected``, from the checked ``config``.

    ``user`` is what the user's own config sets (:func:`user_config`). When it selects
    studies (``only``), it gets only what it asks for: the maps, the symbols and the
    benchmark when it sets them itself, the scorecard when it sets it or one of the
    scorecard's studies is selected (and the symbols with it, which it reads), a figure of
    ``domains`` and claim 7's comparison when it sets them or one of the section's studies
    is selected, the Péclet comparison when it sets it. Otherwise (the default config alone, or a config that only adds studies)
    everything the merged config sets is built. Either way a standard case and the section
    "Domains beyond boxes" follow their selected studies."""
    own = bool(user and user.get("only"))

    def asks(key: str, *path: str) -> bool:  # the user's config sets it, non-empty
        value = user.get(key) if user else None
        for part in path:
            value = value.get(part) if isinstance(value, Mapping) else None
        return bool(value)

    chosen = set(selected)
    scorecard = dict(config.get("scorecard") or {})
    score_studies = {
        (scorecard.get(k) or {}).get("study") for k in ("lattice", "jitter", "conservation", "flow")
    } | set(scorecard.get("geometry") or [])
    on_scorecard = bool(scorecard and config.get("symbol")) and (
        not own or asks("scorecard") or bool(score_studies & chosen)
    )
    domains = config.get("domains") or {}
    domain_studies = [s for s in domains.get("studies", []) if s in chosen]
    section = bool(domain_studies) or not domains.get("studies")
    figures = list(domains.get("figures") or {})
    if own:
        figures = [f for f in figures if domain_studies or asks("domains", "figures", f)]
        wall = bool(domains.get("wall_accuracy")) and (
            bool(domain_studies) or asks("domains", "wall_accuracy")
        )
    else:
        figures = figures if section else []
        wall = bool(domains.get("wall_accuracy")) and section
    return Extras(
        benchmark=config.get("benchmark", "none")
        if not own or "benchmark" in (user or {})
        else "none",
        maps=bool(config.get("maps")) and (not own or asks("maps")),
        symbol=bool(config.get("symbol")) and (not own or asks("symbol") or on_scorecard),
        scorecard=on_scorecard,
        standard_cases={
            name: {**entry, "studies": [s for s in entry["studies"] if s in chosen]}
            for name, entry in (config.get("standard_cases") or {}).items()
            if any(s in chosen for s in entry["studies"])
        },
        domain_studies=domain_studies,
        domain_figures=figures,
        wall_accuracy=wall,
        peclet=bool(config.get("peclet")) and (not own or asks("peclet")),
        nonlinear=bool(NONLINEAR_STUDIES & set(config.get("nonlinear") or {}))
        and (not own or asks("nonlinear")),
    )


class ConfigError(ValueError):
    """Every mistake found in a workflow config, one line each."""

    def __init__(self, lines: list[str]):
        self.lines = lines
        super().__init__("\n".join(lines))


@functools.cache
def _schema() -> dict:
    """config/schema.yaml, read once a process (libyaml's loader where PyYAML has it)."""
    return yaml.load(SCHEMA.read_text(), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))


def schema_errors(config: Mapping) -> list[tuple[tuple, str]]:
    """The schema's complaints about ``config``, every one, as (path, line): each line names
    the key (an unknown key with the nearest valid one)."""
    import jsonschema

    validator = jsonschema.Draft202012Validator(_schema())
    lines = []
    for error in sorted(
        validator.iter_errors(json.loads(json.dumps(config, default=str))),
        key=lambda e: list(map(str, e.absolute_path)),
    ):
        where = ".".join(map(str, error.absolute_path)) or "config"
        if error.validator == "additionalProperties" and isinstance(error.instance, Mapping):
            allowed = list(error.schema.get("properties", {}))
            what = "key" if error.absolute_path else "top-level key"
            for key in error.instance:
                if key not in allowed:
                    lines.append(
                        (
                            tuple(error.absolute_path),
                            f"{where}: unknown {what} {key!r}{did_you_mean(key, allowed)}; "
                            f"valid: {', '.join(allowed)}",
                        )
                    )
        elif error.validator == "enum" and isinstance(error.instance, str):
            options = [str(o) for o in error.validator_value]
            lines.append(
                (
                    tuple(error.absolute_path),
                    f"{where}: {error.instance!r} is not one of "
                    f"{', '.join(options)}{did_you_mean(error.instance, options)}",
                )
            )
        else:
            message = (
                error.message
                if len(error.message) < 160
                else f"{error.message[:150]}... ({error.validator} {error.validator_value!r})"
            )
            lines.append((tuple(error.absolute_path), f"{where}: {message}"))
    return lines


# The sections whose entries the user names: a schema mistake inside an entry leaves out
# that entry alone (a study, a problem, a paper figure, ...).
_NAMED = (("studies",), ("problems",), ("paper_figures",), ("claims",), ("standard_cases",))
_NAMED_IN = (("domains", "figures"), ("domains", "corners"))


def _refused_part(path: tuple) -> tuple:
    """The part of the config that a schema mistake at ``path`` leaves out: the named entry
    it is in (``studies.<name>``, ``domains.figures.<name>``, ...), else the key of a
    section (``maps.error``, ``resources.chunk_runs``), else the top-level key (which takes
    its default again)."""
    for named in _NAMED_IN + _NAMED:
        if path[: len(named)] == named and len(path) > len(named):
            return path[: len(named) + 1]
    return path[:2] if len(path) > 1 and isinstance(path[1], str) else path[:1]


def _without_schema_errors(
    config: Mapping, found: list[tuple[tuple, str]]
) -> tuple[dict | None, set[str]]:
    """``config`` less what the schema refused (``_refused_part`` of each mistake; an
    unknown top-level key is dropped), if that leaves a valid config, so that the rest is
    checked in the same pass; None otherwise. Also the names of the studies refused (a
    reference to one is not a mistake of its own)."""
    rest = json.loads(json.dumps(config, default=str))
    if not isinstance(rest, dict):
        return None, set()
    known = set(_schema()["properties"])
    refused: set[str] = set()
    for path, _line in found:
        if not path:  # the top level: an unknown key (or no studies: nothing to check)
            for key in [k for k in rest if k not in known]:
                del rest[key]
            continue
        part = _refused_part(tuple(path))
        if part[0] == "studies" and len(part) == 2:
            refused.add(str(part[1]))
        parent = rest
        for key in part[:-1]:
            parent = parent.get(key) if isinstance(parent, dict) else None
        if isinstance(parent, dict):
            parent.pop(part[-1], None)
    if isinstance(rest.get("only"), list):
        rest["only"] = [s for s in rest["only"] if s not in refused]
    return (rest if not schema_errors(rest) else None), refused


def _unknown_study(plan: Plan, where: str, study: str) -> list[str]:
    """The line for a reference to a study that does not exist; none for one the schema
    refused, whose own line says why."""
    if study in plan.studies or study in plan.refused:
        return []
    return [f"{where}: unknown study {study!r}{did_you_mean(study, plan.studies)}"]


def _study_errors(name: str, study: Mapping, problems: Mapping, plan: Plan) -> list[str]:
    """What is wrong with one study: reference methods, keys, every run spec, plot and
    convergence columns."""
    errors = []
    for key, method in [("reference", study["reference"])] + [
        ("also_against", extra) for extra in study["also_against"]
    ]:
        if method not in methods():
            errors.append(str(StudyError(name, key, unknown_method(method))))
        elif method == EXACT and study["problem"] in problems:  # its closed form parses
            options, where = (
                (study["reference_options"], "reference_options")
                if key == "reference"
                else (study["also_options"].get(EXACT), f"also_options.{EXACT}")
            )
            try:
                exact_expression(problems[study["problem"]], options, where)
            except SpecError as err:
                if err.key.startswith(where):  # else the problem itself: check_problems says so
                    errors.append(
                        str(StudyError(name, err.key, str(err).removeprefix(f"{err.key}: ")))
                    )
    columns = table_columns(study)
    plot, convergence = study["plot"], study["convergence"]
    wanted = [(f"plot.{k}", plot.get(k)) for k in ("x", "y", "facet")]
    wanted += [("plot.hue", h) for h in plot["hue"]]
    wanted += [("convergence.norm", convergence["norm"])]
    wanted += [("convergence.fit_norms", n) for n in convergence["fit_norms"]]
    for key, column in wanted:
        if column is not None and column not in columns:
            errors.append(
                str(
                    StudyError(
                        name,
                        key,
                        f"{column!r} is not a column of the study's "
                        f"table{did_you_mean(column, columns)}",
                    )
                )
            )
    try:
        runs = expand(name, study, problems)
    except StudyError as err:
        return errors + [str(err)]
    seen = set()
    for run in runs:
        try:
            plan.full[(name, run.run_id)] = sph.parse_spec(run.spec).mapping
        except SpecError as err:
            if err.key not in seen:  # one line per key, not one per run of a sweep
                seen.add(err.key)
                errors.append(str(StudyError(name, err.key, f"run {run.run_id!r}: {err}")))
    plan.runs[name] = runs
    return errors


def make_plan(
    config: Mapping,
    basedir: str | Path | None = None,
    root: str = "results",
    user: Mapping | None = None,
) -> Plan:
    """Check ``config`` and expand every study into its runs (schema defaults filled in);
    ``root`` is the folder its outputs go to, ``user`` what the user's own config sets
    (:func:`user_config`; it decides the extras built, :func:`extras`). Every mistake is
    collected and raised at once as a :class:`ConfigError`, before any job runs."""
    config, errors, refused = _checked(config)
    if config is None:
        raise ConfigError(errors)
    try:
        problems = config_problems(config, basedir)
    except (ValueError, SpecError) as err:
        raise ConfigError([str(err)]) from None
    claim_names = [config_key(cid) for cid in CLAIMS]
    for name in config["claims"]:
        if name not in claim_names:
            errors.append(
                f"claims.{name}: unknown claim{did_you_mean(name, claim_names)}; "
                f"valid: {', '.join(claim_names)}"
            )
    studies = dict(config["studies"])
    used = {s["problem"] for s in studies.values()}
    errors += check_problems({k: v for k, v in problems.items() if k in used})
    plan = Plan(problems=problems, studies=studies, config=config, root=root, refused=refused)
    for name, study in studies.items():
        errors += _study_errors(name, study, problems, plan)
    for name in config["only"]:
        if name not in studies:
            errors.append(
                f"only: {name!r} is not a study{did_you_mean(name, studies)}; "
                f"studies: {', '.join(studies)}"
            )
    plan.selected = list(config["only"]) or list(studies)
    plan.extras = extras(config, plan.selected, user)
    for fig, entry in config["paper_figures"].items():
        errors += _reference_to_run_errors(plan, f"paper_figures.{fig}", entry)
    for name, entry in config["standard_cases"].items():
        errors += _standard_case_errors(plan, name, entry)
    errors += _domains_errors(plan, config["domains"], config["paper_figures"])
    errors += _scorecard_errors(plan, config.get("scorecard") or {}, config.get("symbol") or {})
    if errors:
        raise ConfigError(errors)
    return plan


def _standard_case_errors(plan: Plan, name: str, entry: Mapping) -> list[str]:
    """A registered standard case (analysis.studies.standard.CASES), studies that exist and whose
    runs have every probe the case reads and the sides of its heat flows; its checks (one or
    a list) of known methods, each solve labelled apart from the others (its run_id)."""
    where = f"standard_cases.{name}"
    if name not in STANDARD_CASES:
        return [f"{where}: {STANDARD_CASES.unknown(name)}"]
    case, errors = STANDARD_CASES[name], []
    for study in entry["studies"]:
        if study not in plan.studies:
            errors += _unknown_study(plan, f"{where}.studies", study)
            continue
        for run in plan.runs.get(study, []):  # a study with errors of its own has none here
            spec = plan.full.get((study, run.run_id)) or {}
            missing = [p for p in case.probes() if p not in (spec.get("probes") or {})]
            try:  # the boundary's parts: its sides, or the names of their patches
                parts = [name for name, _s, _c in sph.parse_spec(spec).problem.parts()]
            except SpecError:
                parts = []  # the study reports the spec's error itself
            missing += [f"boundary part {s}" for s in case.sides() if s not in parts]
            if missing:
                errors.append(
                    f"{where}.studies: study {study!r}, run {run.run_id!r}: the case "
                    f"reads {', '.join(map(repr, missing))}, which its problem "
                    f"{plan.studies[study]['problem']!r} does not have (probes: "
                    f"{', '.join(spec.get('probes') or {}) or 'none'})"
                )
                break
    checks = case_checks(entry)
    labels: dict[str, str] = {}
    for index, check in enumerate(checks):
        at = f"{where}.check" + (f".{index}" if isinstance(entry["check"], list) else "")
        if check["method"] not in reference.METHODS:
            errors.append(f"{at}.method: {reference.METHODS.unknown(check['method'])}")
        options, sizes = check.get("options") or {}, check.get("sizes") or {}
        both = sorted(set(sizes) & set(options))
        if both:
            errors.append(
                f"{at}.sizes: {both[0]!r} is given in options too; give its values in sizes alone"
            )
        for solve in check_options(check):  # each solve's run_id is its own
            label = check_label(check["method"], solve, check.get("name"))
            if label in labels:
                errors.append(
                    f"{at}: its solve {label!r} has the label of one of {labels[label]} "
                    "(a label leaves out options that are mappings or lists): give one of "
                    "the checks a name"
                )
                break
            labels[label] = at
    return errors


def _domains_errors(plan: Plan, domains: Mapping, paper_figures: Mapping) -> list[str]:
    """The report's "Domains beyond boxes": its studies exist, its corners are its studies',
    and each figure names a known 2D problem whose spec parses with every operator,
    distribution and treatment drawn, a known reference, and a name no study plot or paper
    figure has (they share the figures folder)."""
    errors = []
    for study in domains["studies"]:
        errors += _unknown_study(plan, "domains.studies", study)
    for study in domains["corners"]:
        if study not in domains["studies"]:
            errors.append(
                f"domains.corners.{study}: not one of domains.studies "
                f"({', '.join(domains['studies']) or 'none'})"
            )
    for name, entry in domains["figures"].items():
        where = f"domains.figures.{name}"
        if name in plan.studies or name in paper_figures:
            errors.append(
                f"{where}: the name of a {'study' if name in plan.studies else 'paper figure'}, "
                f"whose figure is results/figures/{name}.png too; choose another"
            )
        problem = plan.problems.get(entry["problem"])
        if problem is None:
            errors.append(
                f"{where}.problem: unknown problem {entry['problem']!r}"
                f"{did_you_mean(entry['problem'], plan.problems)}"
            )
            continue
        base = apply({k: v for k, v in problem.items() if k != "description"}, entry["fixed"])
        variants = (
            [{"operator": op} for op in entry["operators"]]
            if entry["kind"] == "error_maps"
            else [
                {"particles": d, "ghosts": g}
                for d in entry["distributions"]
                for g in entry["treatments"]
            ]
        )
        for values in variants:
            try:
                spec = sph.parse_spec({**base, **values})
            except SpecError as err:
                errors.append(f"{where}: {', '.join(f'{k} {v}' for k, v in values.items())}: {err}")
                break
            if spec.problem.dim != 2:
                errors.append(
                    f"{where}.problem: {entry['problem']!r} is {spec.problem.dim}D; the "
                    "figures of shapes draw 2D problems"
                )
                break
        plan.domain_figures[name] = base
        if entry["kind"] == "error_maps":
            method = entry["reference"]
            if method not in methods():
                errors.append(f"{where}.reference: {unknown_method(method)}")
            elif method == EXACT:
                try:
                    exact_expression(
                        problem, entry["reference_options"], f"{where}.reference_options"
                    )
                except SpecError as err:
                    errors.append(str(err))
    return errors + _wall_accuracy_errors(plan, domains.get("wall_accuracy"))


def _scorecard_errors(plan: Plan, settings: Mapping, symbol: Mapping) -> list[str]:
    """scorecard: needs symbol, and names studies that exist."""
    if not settings:
        return []
    errors = (
        []
        if symbol
        else [
            "scorecard: needs symbol (its bias, stability and cost columns read the symbol table)"
        ]
    )
    for key in ("lattice", "jitter", "conservation"):
        study = (settings.get(key) or {}).get("study")
        if study is not None:
            errors += _unknown_study(plan, f"scorecard.{key}.study", study)
    for study in settings.get("geometry", []):
        errors += _unknown_study(plan, "scorecard.geometry", study)
    return errors


def _wall_accuracy_errors(plan: Plan, entry: Mapping | None) -> list[str]:
    """domains.wall_accuracy (claim 7): a known problem on a shape with an exact solution,
    whose spec parses with every SPH configuration; its spec is ``plan.wall_accuracy``."""
    if not entry:
        return []
    where = "domains.wall_accuracy"
    problem = plan.problems.get(entry["problem"])
    if problem is None:
        return [
            f"{where}.problem: unknown problem {entry['problem']!r}"
            f"{did_you_mean(entry['problem'], plan.problems)}"
        ]
    base = apply({k: v for k, v in problem.items() if k != "description"}, entry["fixed"])
    for index, values in enumerate(entry["configs"]):
        try:
            spec = sph.parse_spec({**base, **values, "nx": entry["nx"][0]})
        except SpecError as err:
            return [f"{where}.configs[{index}]: {err}"]
    if spec.problem.shape is None:
        return [
            f"{where}.problem: {entry['problem']!r} is a box; the finite elements mesh "
            "shapes (reference.meshing)"
        ]
    plan.wall_accuracy = base
    return []


def _reference_to_run_errors(plan: Plan, where: str, entry: Mapping) -> list[str]:
    study = entry["study"]
    if study not in plan.runs:  # a study with mistakes of its own has no runs: said there
        return _unknown_study(plan, f"{where}.study", study)
    ids = plan.run_ids(study)
    return [
        f"{where}.runs: study {study!r} has no run {run_id!r}{did_you_mean(run_id, ids)}"
        for run_id in entry["runs"]
        if run_id not in ids
    ]

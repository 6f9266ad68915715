"""Command line: ``python -m sph run spec.yaml [-o out.npz] [--set key=value ...]``.

Exit status: 0 for an ok run, 1 for a run whose status is not ok, 2 for a user error
(bad spec, unreadable file); user errors print one line, never a traceback.

The numerics know nothing of the reference solvers or the analysis that judge them, so
what needs those comes from the layers above through entry-point groups: the summary's
lines (the error against the exact solution) as functions ``lines(result) -> list[str]``
under ``sph.summary`` (the project registers ``analysis.measure.summary:exact_error``), and
the registries ``list`` prints beside the package's under ``sph.registries`` (the
project's reference methods and standard cases).
"""

from __future__ import annotations

import argparse
import logging
import sys
import warnings
from pathlib import Path

import yaml

from sph.problem import catalogue
from sph.problem.errors import SpecError
from sph.problem.registry import installed_entry_points, load_plugin
from sph.problem.spec import set_key

SUMMARY_GROUP = "sph.summary"
REGISTRIES_GROUP = "sph.registries"

EXAMPLE = """example:
  python -m sph run spec.yaml --set nx=80 --set operator=laplace -o plate.npz

spec.yaml (every key: docs/run-spec.md):
  dim: 2
  domain: [[0, 2], [0, 2]]
  diffusivity: 1.0
  initial: 1
  boundary: {default: {type: dirichlet, value: 0}}
  t_end: 0.05
  nx: 40
  operator: gradient
  ghosts: phantom
  dt: 5.0e-5
"""


def load_spec(path: str, overrides: list[str]) -> dict:
    """Read a YAML/JSON spec, or take a problem of the catalogue by name, and apply
    ``key=value`` overrides (values parsed as YAML)."""
    if Path(path).exists() or Path(path).suffix in (".yaml", ".yml", ".json"):
        spec = _read(path)
    else:  # a name of the problem catalogue (did you mean, if it is none)
        spec = catalogue.problem(path)
    for item in overrides:
        key, sep, value = item.partition("=")
        if not sep:
            raise SpecError("--set", f"expected key=value, got {item!r}")
        try:
            parsed = yaml.safe_load(value)
        except yaml.YAMLError:
            raise SpecError(key, f"cannot parse value {value!r}") from None
        spec = set_key(spec, key.strip(), parsed, remove=parsed is None)  # key=null removes it
    return spec


def _read(path: str) -> dict:
    try:
        spec = yaml.safe_load(Path(path).read_text())
    except OSError as err:
        raise SpecError("spec", f"cannot read {path}: {err.strerror}") from None
    except yaml.YAMLError as err:
        raise SpecError("spec", f"{path} is not valid YAML: {err}") from None
    if not isinstance(spec, dict):
        raise SpecError("spec", f"{path} must hold a mapping of spec keys")
    return spec


def summary(result) -> str:
    """The run's status (with its message, once), sizes, step and error lines."""
    m = result.meta
    lines = [f"status      {result.status}" + (f"  ({m['message']})" if m["message"] else "")]
    if result.status != "failed":
        lines.append(
            f"particles   {m['n_particles']}  ghosts {m['n_ghosts']}  "
            f"neighbour pairs {m['n_pairs']}"
        )
        if "residual" in m:
            lines.append(f"steady      one sparse solve, relative residual {m['residual']:.2e}")
        else:
            lines.append(
                f"dt          {m['dt']:.4g}  (stability limit {m['dt_limit']:.4g})  "
                f"steps {m['steps']}"
            )
    for name, values in result.probes.items():
        lines.append(f"probe       {name} = {values[-1]:.6g}")
    if result.heat_flow:
        flows = "  ".join(f"{side} {v[-1]:.6g}" for side, v in result.heat_flow.items())
        lines.append(
            f"heat out    {flows}  (sum {sum(v[-1] for v in result.heat_flow.values()):.6g};"
            f" imbalance with the stored heat {m['heat_imbalance']:.1e})"
        )
    lines.append(f"wall time   {m['wall_s']:.3f} s")
    for point in installed_entry_points().select(group=SUMMARY_GROUP):
        lines_of, _failure = load_plugin(point, registers=False)
        if lines_of is not None:
            lines.extend(lines_of(result))
    return "\n".join(lines)


def cmd_run(args) -> int:
    from sph.solver import OperatorUnstableWarning, run

    spec = load_spec(args.spec, args.set)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = run(spec, progress=None if not args.quiet else False)
        if args.output:
            result.save(args.output)
        text = summary(result)
    if not args.quiet:  # a growing mode was logged (WARNING: ...) before the first step
        caught = [w for w in caught if not issubclass(w.category, OperatorUnstableWarning)]
        for message in dict.fromkeys(str(w.message).splitlines()[0] for w in caught):
            print(f"warning: {message}", file=sys.stderr)  # one line each, no source path
        print(text)
    return 0 if result.ok else 1


def registries() -> dict:
    """Every registry of the package, by the spec key it answers."""
    from sph.method import REGISTRIES
    from sph.problem.conditions import CONDITIONS

    return {**REGISTRIES, "boundary type": CONDITIONS}


def listed() -> dict:
    """The registries ``list`` prints: the package's, then those of the layers above named
    under the entry-point group ``sph.registries``."""
    out = registries()
    for point in installed_entry_points().select(group=REGISTRIES_GROUP):
        registry, _failure = load_plugin(point, registers=False)
        if registry is not None:
            out[point.name.replace("_", " ")] = registry
    return out


def _facts(registry, entry) -> str:
    facts = [f"{k} {v}" for k, v in entry.constraints().items()]
    origin = registry.origin(entry.name)
    return ", ".join(facts + ([f"plugin {origin}"] if origin else []))


def cmd_list(args) -> int:
    for key, registry in listed().items():
        group = f" (plugins: entry-point group {registry.group})" if registry.group else ""
        print(f"{key}{group}:")
        for entry in registry.entries():
            print(f"  {entry.name:16s} {entry.description}")
            if _facts(registry, entry):
                print(f"  {'':16s} [{_facts(registry, entry)}]")
    print("problems (python -m sph run <name>):")
    for name, problem in catalogue.load().items():
        print(f"  {name:16s} {problem.get('description', '')}")
    return 0


def parser() -> argparse.ArgumentParser:
    top = argparse.ArgumentParser(
        prog="python -m sph",
        description="SPH heat-conduction runs",
        epilog=EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = top.add_subparsers(dest="command", required=True)
    run = sub.add_parser(
        "run",
        help="run one simulation from a spec file",
        epilog=EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    run.add_argument("spec", help="YAML or JSON run spec, or a problem name of `list`")
    run.add_argument("-o", "--output", help="write the Result to this .npz")
    run.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a spec key (dotted for nested, e.g. boundary.default.value=1); "
        "key=null removes it",
    )
    run.add_argument("-q", "--quiet", action="store_true", help="print nothing")
    run.set_defaults(func=cmd_run)
    lst = sub.add_parser(
        "list",
        help="kernels, operators, integrators, ghosts, boundaries, references, standard "
        "cases, problems",
    )
    lst.set_defaults(func=cmd_list)
    return top


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    logging.basicConfig(
        level=logging.ERROR if getattr(args, "quiet", False) else logging.WARNING,
        format="%(levelname)s: %(message)s",
    )
    try:
        return args.func(args)
    except SpecError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2

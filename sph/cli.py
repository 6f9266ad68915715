"""Command line: ``python -m sph run spec.yaml [-o out.npz|.csv|.vtu] [--set key=value ...]``.

Exit status: 0 for an ok run, 1 for a run whose status is not ok, 2 for a user error
(bad spec, unreadable file), 3 for a fault of the program; errors print one line, never a
traceback.

The numerics know nothing of the reference solvers or the analysis that judge them, so
what needs those comes from the layers above through entry-point groups: the summary's
lines (the error against the exact solution) as functions ``lines(result) -> list[str]``
under ``sph.summary`` (the project registers ``analysis.measure.summary:exact_error``), and
the registries ``list`` prints beside the package's under ``sph.registries`` (the
project's reference methods and standard cases).
"""

from __future__ import annotations

import argparse
import inspect
import logging
import re
import shutil
import sys
import textwrap
import traceback
import warnings
from pathlib import Path
from typing import Any, Callable

from sph.problem import catalogue, loader
from sph.problem.errors import SpecError, excerpt
from sph.problem.registry import installed_entry_points, load_plugin
from sph.problem.spec import set_key
from sph.problem.validate import did_you_mean, shown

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
            raise SpecError("--set", f"expected key=value, got {shown(item)}")
        parsed = loader.load(value, f"--set {excerpt(key, 40)}", key.strip() or "--set")
        spec = set_key(spec, key.strip(), parsed, remove=parsed is None)  # key=null removes it
    return spec


def _read(path: str) -> dict:
    """The mapping of a spec file: bounded plain data (``sph.problem.loader``) or a refusal."""
    spec = loader.read(path)
    if not isinstance(spec, dict):
        raise SpecError("spec", f"{excerpt(path, 80)} must hold a mapping of spec keys")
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


# What ``run -o`` writes, by the file's extension: the method of sph.Result and what it is.
OUTPUT_FORMATS = {
    ".npz": ("save", "the Result, read back by sph.Result.load"),
    ".csv": ("to_csv", "a row per particle: x, y, z, volume, u at each stored time"),
    ".vtu": ("to_vtk", "a VTK point cloud for ParaView (XML)"),
    ".vtk": ("to_vtk", "a VTK point cloud for ParaView (legacy)"),
}


def output_writer(path: str | None) -> Callable[[Any], None] | None:
    """What writes a run's result to ``-o path``, chosen by its extension (None without
    ``-o``); an unknown extension is a SpecError (exit 2), raised before any run."""
    if path is None:
        return None
    suffix = Path(path).suffix.lower()
    if suffix not in OUTPUT_FORMATS:
        raise SpecError(
            "-o",
            f"{path}: unknown extension {suffix!r}{did_you_mean(suffix, OUTPUT_FORMATS)}; "
            f"valid: {', '.join(OUTPUT_FORMATS)}"
            if suffix
            else f"{path}: no extension; valid: {', '.join(OUTPUT_FORMATS)}",
        )
    method = OUTPUT_FORMATS[suffix][0]

    def write(result) -> None:
        try:
            getattr(result, method)(path)
        except OSError as err:
            raise SpecError("-o", f"cannot write {path}: {err.strerror or err}") from None

    return write


LONG_RUN_S = 10.0  # a run expected to take longer is announced before it starts


def announce(spec, quiet: bool) -> None:
    """Say on stderr, before a run that ``sph.estimate`` expects to take more than
    LONG_RUN_S, how many steps it takes and how long it is expected to take."""
    from sph.sizing import estimate

    if quiet:
        return
    try:
        size = estimate(spec)
    except SpecError:  # particles the solver refuses: the run says so (status failed)
        return
    if size.seconds > LONG_RUN_S:
        steps = f"{size.steps:.3g} steps" if size.steps else "a steady solve"
        hours = f" ({size.seconds / 3600:.3g} h)" if size.seconds > 3600 else ""
        print(
            f"sph: {steps}, about {size.seconds:.3g} s expected{hours}; "
            "--max-wall SECONDS bounds a run",
            file=sys.stderr,
            flush=True,
        )


def cmd_run(args) -> int:
    from sph.method import parse_spec
    from sph.solver import OperatorUnstableWarning, run

    write = output_writer(args.output)  # a wrong -o is refused before the run
    spec = load_spec(args.spec, args.set)
    if args.max_wall is not None:
        spec = set_key(spec, "max_wall_s", args.max_wall)
    spec = parse_spec(spec)
    announce(spec, args.quiet)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = run(spec, progress=None if not args.quiet else False)
        if write is not None:
            write(result)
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


# The end of a sentence: a stop (and a closing bracket or quote) before a space or the end
# of the text, not that of an initial ("J. Comput.") or an abbreviation ("eq. 28", "e.g.").
_ABBREVIATIONS = ("eq", "eqs", "e.g", "i.e", "cf", "al", "vs", "fig", "Fig", "Phys", "Rev")
_SENTENCE_END = re.compile(
    r"(?<!\b[A-Z])"
    + "".join(rf"(?<!\b{re.escape(a)})" for a in _ABBREVIATIONS)
    + r"[.!?][)\]'\"]*(?=\s|$)"
)
NAME_WIDTH = 16  # the names' column of ``list``; descriptions start two spaces and this on


def first_paragraph(doc: str | None) -> str:
    """A docstring's first paragraph on one line."""
    lines = []
    for line in inspect.cleandoc(doc or "").splitlines():
        if not line.strip():
            if lines:
                break
            continue
        lines.append(line.strip())
    return " ".join(lines)


def ends_sentence(text: str) -> bool:
    """Whether ``text`` ends with the end of a sentence."""
    return any(m.end() == len(text) for m in _SENTENCE_END.finditer(text))


def described(registry, entry) -> str:
    """What ``list`` says of an entry: its description (the first line of its docstring)
    carried on to the end of the sentence that line cuts, from its docstring's first
    paragraph; the description alone if the docstring does not start with it."""
    text = " ".join(entry.description.split())
    implementation = getattr(entry, registry.implementation, None)
    paragraph = first_paragraph(getattr(implementation, "__doc__", None))
    if not paragraph.startswith(text) or ends_sentence(text):
        return text
    end = _SENTENCE_END.search(paragraph, len(text) - 1)
    return paragraph[: end.end()] if end else paragraph


def wrapped(name: str, text: str, width: int) -> str:
    """``name`` in its column and ``text`` after it, wrapped to ``width`` and indented
    under its start (a word longer than a line is not broken)."""
    if not text:
        return f"  {name}"
    return textwrap.fill(
        text,
        width=width,
        initial_indent=f"  {name:{NAME_WIDTH}s} ",
        subsequent_indent=" " * (NAME_WIDTH + 3),
        break_long_words=False,
        break_on_hyphens=False,
    )


def list_width() -> int:
    """The terminal's width (``COLUMNS``, else 100 when the output is not a terminal),
    at least 60."""
    return max(60, shutil.get_terminal_size((100, 24)).columns)


def cmd_list(args) -> int:
    width = list_width()
    for key, registry in listed().items():
        group = f" (plugins: entry-point group {registry.group})" if registry.group else ""
        print(f"{key}{group}:")
        for entry in registry.entries():
            print(wrapped(entry.name, described(registry, entry), width))
            if _facts(registry, entry):
                print(wrapped("", f"[{_facts(registry, entry)}]", width))
    print("problems (python -m sph run <name>):")
    for name, problem in catalogue.load().items():
        print(wrapped(name, " ".join(str(problem.get("description", "")).split()), width))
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
    run.add_argument(
        "-o",
        "--output",
        metavar="OUT",
        help="write the result to OUT, in the format of its extension: "
        + "; ".join(f"{ext} {what}" for ext, (_m, what) in OUTPUT_FORMATS.items()),
    )
    run.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a spec key (dotted for nested, e.g. boundary.default.value=1); "
        "key=null removes it",
    )
    run.add_argument(
        "--max-wall",
        type=float,
        metavar="SECONDS",
        help="stop the run after SECONDS of wall time (status failed), or refuse it if it "
        "is expected to take longer (spec key max_wall_s)",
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
    except Exception as err:  # a fault of the program, not of the spec: one line, status 3
        print(f"error: {internal_error(err)}", file=sys.stderr)
        return 3


def internal_error(err: BaseException) -> str:
    """One line for an exception that is not a refusal: its type, an excerpt of its
    message, and the innermost place of the package it came from."""
    where = ""
    for frame in traceback.extract_tb(err.__traceback__)[::-1]:
        path = Path(frame.filename)
        if "sph" in path.parts:
            where = f" (at {'/'.join(path.parts[path.parts.index('sph') :])} line {frame.lineno})"
            break
    return f"internal error, not a fault of the spec{where}: {type(err).__name__}: " + excerpt(
        str(err), 80
    )

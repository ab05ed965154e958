"""The ``graspcli`` command line: parse options, call the stages, map errors to exit codes.

Nothing here computes. Output goes through an injected :class:`Environment` (two rich
consoles), so tests drive the real commands and read what a terminal or a script would see.
Exit codes (:class:`graspcli.errors.ExitStatus`): 0 success — an unstable verdict is a result —,
2 invalid input, 3 numerical failure, 1 anything else.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import click
from rich.console import Console

from graspcli import __version__
from graspcli.errors import ExitStatus, GraspcliError, SpecError

EPILOG = """\b
Examples:
  graspcli analyze specs/example1.yaml               report in the terminal
  graspcli analyze specs/example1.yaml -o ex1.h5     also write every matrix to HDF5
  graspcli analyze specs/example1.yaml --analyzer rolling --format json | jq .rolling.attrs.verdict
  cat grasp.yaml | graspcli analyze -                read the spec from stdin
  graspcli validate specs/*.yaml                     check specs without analyzing
  graspcli report ex1.h5                             re-render a stored result
  graspcli schema > grasp-spec.schema.json           the spec format (JSON Schema)

Exit status: 0 done (whatever the verdict), 2 invalid input, 3 numerical failure, 1 other.
Units: SI throughout (m, rad, N, N·m, kg).
"""


@dataclass
class Environment:
    """Where the commands write: standard output and standard error as rich consoles."""

    stdout: Console = field(default_factory=lambda: Console(highlight=False))
    stderr: Console = field(default_factory=lambda: Console(stderr=True, highlight=False))


def _env() -> Environment:
    ctx = click.get_current_context()
    if ctx.obj is None:
        ctx.obj = Environment()
    return ctx.obj


@click.group(epilog=EPILOG, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, "--version", prog_name="graspcli")
def cli() -> None:
    """Grasp-stability analysis of YAML grasp specifications.

    A spec describes a grasp (fingers as chains of revolute/prismatic joints, contacts with
    local curvatures, joint springs, forces, masses); the analyzers decide whether it is
    stable and say why: grasp wrench, stiffness matrix, eigenvalues, per-finger conditions
    and the effect of each parameter.
    """


ANALYZER_HELP = "Run only this analyzer (repeatable): sliding, rolling, gravity-spring. Default: those the spec names."


@cli.command()
@click.argument("spec", metavar="SPEC")
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path),
              help="Write the full result to this HDF5 file (atomically: no partial file on failure).")
@click.option("--analyzer", "analyzers", multiple=True, metavar="NAME", help=ANALYZER_HELP)
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True,
              help="text: a report for people; json: the whole result tree on stdout, full precision.")
@click.option("--detail", is_flag=True, help="Report every matrix (per finger: J, E_q, C, D, Q, conditions, "
              "parameter effects), not just the verdicts and the grasp matrices.")
def analyze(spec: str, output: Path | None, analyzers: tuple[str, ...], fmt: str, detail: bool) -> None:
    """Analyze the grasp in SPEC (a YAML file, or - for stdin) and report the verdicts.

    \b
    Every matrix is written to -o OUT.h5 with its units; see README "Output" for the layout.
    """
    from graspcli import pipeline
    from graspcli.spec import load_spec

    env = _env()
    if output is not None:
        _check_writable(output)
    model = load_spec(spec)
    root = pipeline.analyze(model, analyzers)
    root.children["provenance"] = pipeline.provenance(model)
    if output is not None:
        from graspcli.io.hdf5 import write_result

        write_result(root, output)
    _emit(root, fmt, env, detail)
    if output is not None and fmt == "text":
        env.stderr.print(f"wrote {output}")


@cli.command()
@click.argument("specs", nargs=-1, required=True, metavar="SPEC...")
def validate(specs: tuple[str, ...]) -> None:
    """Check spec files (schema and semantic checks) without analyzing them.

    Prints one line per file; exits 2 when any is invalid.
    """
    from graspcli.spec import load_spec

    env = _env()
    bad = 0
    for s in specs:
        try:
            load_spec(s)
            env.stdout.print(f"ok       {s}")
        except SpecError as exc:
            bad += 1
            env.stdout.print(f"invalid  {exc}", markup=False)
    if bad:
        raise SystemExit(int(ExitStatus.INVALID_INPUT))


@cli.command()
def schema() -> None:
    """Print the spec format as JSON Schema (draft-07), for editors and validators."""
    from graspcli.spec.schema import schema_json

    out = _env().stdout.file
    out.write(schema_json())
    out.flush()


@cli.command()
@click.argument("result", type=click.Path(dir_okay=False, path_type=Path), metavar="RESULT.h5")
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True,
              help="text report or the JSON tree.")
@click.option("--detail", is_flag=True, help="Report every matrix, not just the verdicts and grasp matrices.")
def report(result: Path, fmt: str, detail: bool) -> None:
    """Re-render a result file written by `graspcli analyze -o`."""
    from graspcli.io.hdf5 import read_result

    _emit(read_result(result), fmt, _env(), detail)


@cli.command()
@click.argument("spec", metavar="SPEC")
@click.option("--vary", "ranges", multiple=True, metavar="PATH=START:STOP:N",
              help="Vary a spec field over a range; N points, or Nlog for log spacing (repeatable: a grid).")
@click.option("--values", "lists", multiple=True, metavar="PATH=v1,v2,...", help="Vary a field over listed values.")
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path),
              help="Write the grid, the figures at every point and the boundaries to this HDF5 file.")
@click.option("--analyzer", "analyzers", multiple=True, metavar="NAME", help=ANALYZER_HELP)
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True,
              help="text: stable fraction and boundaries; json: the whole result tree.")
@click.option("--jobs", type=click.IntRange(1), default=1, show_default=True,
              help="Worker processes for fields that cannot be evaluated as stacked arrays.")
@click.option("--no-boundary", is_flag=True, help="Skip locating the stability boundary by bisection.")
def sweep(spec: str, ranges: tuple[str, ...], lists: tuple[str, ...], output: Path | None,
          analyzers: tuple[str, ...], fmt: str, jobs: int, no_boundary: bool) -> None:
    """Run the spec's analyzers over a grid of field values and locate the stability boundary.

    \b
    PATH is a field path as in error messages, [*] for every index, the section prefix optional:
      graspcli sweep specs/example1.yaml --vary 'fingers[*].contact.kappa_object=-100:200:61'
      graspcli sweep specs/example1.yaml --vary 'fingers[*].joints[*].stiffness=0.1:100:40log' \\
          --vary 'fingers[*].contact.normal_force=1:100:40' -o map.h5
    Curvatures, contact forces and joint stiffnesses of planar grasps are evaluated as stacked
    arrays (fast); other fields point by point (--jobs to spread them over processes).
    """
    import yaml

    from graspcli import pipeline
    from graspcli import sweep as sw
    from graspcli.spec import load_spec

    env = _env()
    if not ranges and not lists:
        raise SpecError("give at least one --vary PATH=START:STOP:N or --values PATH=v1,v2")
    if output is not None:
        _check_writable(output)
    model = load_spec(spec)
    data = yaml.safe_load(model.text)
    try:
        axes = [sw.make_axis(data, r, "range") for r in ranges] + [sw.make_axis(data, v, "values") for v in lists]
    except SpecError as exc:
        raise exc.with_file(model.source) from None
    root = sw.run_sweep(model, axes, analyzers, jobs=jobs, locate_boundary=not no_boundary)
    root.children["provenance"] = pipeline.provenance(model)
    if output is not None:
        from graspcli.io.hdf5 import write_result

        write_result(root, output)
    _emit(root, fmt, env)
    if output is not None and fmt == "text":
        env.stderr.print(f"wrote {output}")


@cli.command()
@click.argument("result", type=click.Path(dir_okay=False, path_type=Path), metavar="RESULT.h5")
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path),
              help="Figure file: .png, .svg or .pdf. Default: RESULT with .png.")
@click.option("--plot", "which", metavar="NAME", help="Which picture (default the first; --list shows them).")
@click.option("--list", "list_only", is_flag=True, help="List the pictures this result supports.")
def plot(result: Path, output: Path | None, which: str | None, list_only: bool) -> None:
    """Draw a result: the grasp with its stiffness, a sweep map, eigenvalues, a response.

    \b
    Needs matplotlib (pip install 'graspcli[plot]').
      graspcli plot ex1.h5 --list
      graspcli plot ex1.h5 --plot grasp-rolling -o ex1-rolling.svg
      graspcli plot map.h5 -o map.png
    """
    from graspcli import plot as plotting
    from graspcli.io.hdf5 import read_result

    env = _env()
    root = read_result(result)
    if list_only:
        for name in plotting.available_plots(root):
            env.stdout.print(name, markup=False)
        return
    output = output or result.with_suffix(".png")
    _check_writable(output)
    fig = plotting.make_figure(root, which)
    plotting.save_figure(fig, output)
    env.stderr.print(f"wrote {output}")


def _emit(root, fmt: str, env: Environment, detail: bool = False) -> None:
    if fmt == "json":
        from graspcli.io.jsonio import result_to_json

        env.stdout.file.write(result_to_json(root) + "\n")
        env.stdout.file.flush()
    else:
        from graspcli.report import render_report, render_summary

        (render_report if detail else render_summary)(root, env.stdout)


def _check_writable(output: Path) -> None:
    parent = output.parent if str(output.parent) else Path(".")
    if not parent.is_dir():
        raise SpecError(f"cannot write the result: folder {str(parent)!r} does not exist", file=str(output))
    if output.is_dir():
        raise SpecError("cannot write the result: is a directory", file=str(output))


def main(argv: list[str] | None = None, env: Environment | None = None) -> None:
    """Entry point: run the CLI and exit with the status of :class:`ExitStatus`."""
    sys.exit(run(argv, env))


def run(argv: list[str] | None = None, env: Environment | None = None) -> int:
    """Run the CLI and return the exit status instead of exiting (for tests and embedding)."""
    env = env or Environment()
    try:
        cli.main(args=argv, prog_name="graspcli", standalone_mode=False, obj=env)
    except GraspcliError as exc:
        env.stderr.print(f"error: {exc}", markup=False, highlight=False, soft_wrap=True)
        return int(exc.exit_status)
    except click.exceptions.Abort:
        env.stderr.print("aborted")
        return 130
    except click.ClickException as exc:
        exc.show(file=env.stderr.file)
        return int(ExitStatus.INVALID_INPUT) if exc.exit_code == 2 else exc.exit_code
    except KeyboardInterrupt:
        env.stderr.print("interrupted")
        return 130
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 0
    except Exception as exc:  # a bug: say so in one line; the traceback only on request
        if os.environ.get("GRASPCLI_DEBUG"):
            raise
        env.stderr.print(f"internal error: {type(exc).__name__}: {exc} (set GRASPCLI_DEBUG=1 for the traceback)",
                         markup=False)
        return int(ExitStatus.ERROR)
    return int(ExitStatus.OK)

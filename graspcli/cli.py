"""The ``graspcli`` command line: parse options, call the stages, map errors to exit codes.

Nothing here computes. Output goes through an injected :class:`Environment` (two rich
consoles), so tests drive the real commands and read what a terminal or a script would see.
Exit codes (:class:`graspcli.errors.ExitStatus`): 0 success — an unstable verdict is a result —,
2 invalid input, 3 numerical failure, 1 anything else.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import click

from graspcli import ANALYZER_NAMES, __version__
from graspcli.errors import ExitStatus, GraspcliError, SpecError

if TYPE_CHECKING:
    from rich.console import Console

    from graspcli.layout import PlainConsole

# Start-up: importing this module loads click and graspcli's foundations only. Everything a
# command needs (the spec layer, the analyzers, numpy, h5py, rich's consoles and tables) is
# imported inside the command's function, so `graspcli --help` and each command pay only for
# their own work (bench/startup.py; tests/cli/test_cli_startup.py keeps it so). Reports and
# messages for a pipe or a file go through graspcli.layout's PlainConsole, which writes rich's
# text without loading rich (Environment.plain_stdout).

EPILOG = """\b
Examples:
  graspcli analyze specs/example1.yaml               report in the terminal
  graspcli analyze specs/example1.yaml -o ex1.h5     also write every matrix to HDF5
  graspcli analyze specs/example1.yaml --analyzer rolling --format json | jq .rolling.attrs.verdict
  cat grasp.yaml | graspcli analyze -                read the spec from stdin
  graspcli validate specs/*.yaml                     check specs without analyzing
  graspcli report ex1.h5                             re-render a stored result
  graspcli schema > grasp-spec.schema.json           the spec format (JSON Schema)

Exit status: 0 done (whatever the verdict), 2 invalid input, 3 numerical failure, 1 other
(for diff: 1 means the results differ).
Units: SI throughout (m, rad, N, N·m, kg).
"""


class Environment:
    """Where the commands write: standard output and standard error as rich consoles.

    A console not given is made on first use (rich costs start-up time that ``--help``,
    ``--version`` and JSON output need not pay).
    """

    def __init__(self, stdout: Console | None = None, stderr: Console | None = None):
        self._stdout, self._stderr = stdout, stderr
        self._plain: dict[bool, PlainConsole | bool] = {}  # False: rich's console would write styles

    def plain_stdout(self) -> Console | PlainConsole:
        """Standard output for reports and lines of text: the console when one was made or given,
        else, where rich's console would write no styles (not a terminal), a PlainConsole that
        writes what it can without loading rich and hands the rest to :attr:`stdout`."""
        return self._plain_console(stderr=False)

    def plain_stderr(self) -> Console | PlainConsole:
        """Standard error as :meth:`plain_stdout` is standard output (messages, "wrote OUT")."""
        return self._plain_console(stderr=True)

    def _plain_console(self, stderr: bool) -> Console | PlainConsole:
        made = self._stderr if stderr else self._stdout
        if made is None and stderr not in self._plain:
            from graspcli.layout import PlainConsole

            self._plain[stderr] = PlainConsole.detect(
                stderr=stderr, make_rich=(lambda: self.stderr) if stderr else (lambda: self.stdout)) or False
        if made is None and self._plain[stderr]:
            return self._plain[stderr]
        return self.stderr if stderr else self.stdout

    @property
    def stderr_file(self):
        """The file standard error's console writes to, without making a console for it."""
        file = sys.stderr
        if self._stderr is None and file is not None and not hasattr(file, "rich_proxied_file"):
            return file
        return self.stderr.file

    @property
    def stdout(self) -> Console:
        if self._stdout is None:
            self._stdout = _console(stderr=False)
        return self._stdout

    @stdout.setter
    def stdout(self, console: Console) -> None:
        self._stdout = console

    @property
    def stderr(self) -> Console:
        if self._stderr is None:
            self._stderr = _console(stderr=True)
        return self._stderr

    @stderr.setter
    def stderr(self, console: Console) -> None:
        self._stderr = console

    @property
    def stdout_file(self):
        """The file standard output's console writes to, for text written as it is (JSON, CSV),
        without making a console for it (a closed stdout is left to the console's null file)."""
        if self._stdout is None and sys.stdout is not None:
            return sys.stdout
        return self.stdout.file


def _console(stderr: bool) -> Console:
    from rich.console import Console

    return Console(stderr=stderr, highlight=False, emoji=False)


def _env() -> Environment:
    ctx = click.get_current_context()
    if ctx.obj is None:
        ctx.obj = Environment()
    return ctx.obj


def _terminal_columns() -> int:
    """``shutil.get_terminal_size().columns``, computed as shutil computes it: COLUMNS when it is
    a positive integer, else the columns of standard output's terminal, else 80."""
    try:
        columns = int(os.environ["COLUMNS"])
    except (KeyError, ValueError):
        columns = 0
    if columns <= 0:
        try:
            columns = os.get_terminal_size(sys.__stdout__.fileno()).columns or 80
        except (AttributeError, ValueError, OSError):
            columns = 80
    return columns


class _Context(click.Context):
    """click's Context, the help formatter as wide as click makes it (click's FORCED_WIDTH, else
    the terminal's columns less 2, from 50 to max_content_width) without importing shutil for the
    terminal's size as click does: shutil loads zlib, bz2 and lzma, ~3 ms of `graspcli --help`."""

    def make_formatter(self) -> click.HelpFormatter:
        width = self.terminal_width
        if width is None:
            from click import formatting

            width = formatting.FORCED_WIDTH
            if width is None:
                max_width = self.max_content_width if self.max_content_width is not None else 80
                width = max(min(_terminal_columns(), max_width) - 2, 50)
        return self.formatter_class(width=width, max_width=self.max_content_width)


class _Command(click.Command):
    context_class = _Context


class _Group(click.Group):
    context_class = _Context
    command_class = _Command


@click.group(cls=_Group, epilog=EPILOG,
             context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, "--version", prog_name="graspcli")
def cli() -> None:
    """Grasp-stability analysis of YAML grasp specifications.

    A spec describes a grasp (fingers as chains of revolute/prismatic joints, contacts with
    local curvatures, joint springs, forces, masses); the analyzers decide whether it is
    stable and say why: grasp wrench, stiffness matrix, eigenvalues, per-finger conditions
    and the effect of each parameter.
    """


BRIEF_HELP = ("One tab-separated line per analyzer, for scripts: spec, analyzer, verdict, margin, "
              "margin units, reason.")

ANALYZER_HELP = (f"Run only this analyzer (repeatable): {', '.join(ANALYZER_NAMES)}. Default: those the spec "
                 "names under analyses, or every one its model sections support.")


@cli.command()
@click.argument("spec", metavar="SPEC")
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path),
              help="Write the full result to this HDF5 file (atomically: no partial file on failure).")
@click.option("--analyzer", "analyzers", multiple=True, metavar="NAME", help=ANALYZER_HELP)
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True,
              help="text: a report for people; json: the whole result tree on stdout, full precision.")
@click.option("--detail", is_flag=True, help="Report every matrix (per finger: J, E_q, C, D, Q, conditions, "
              "parameter effects), not just the verdicts and the grasp matrices.")
@click.option("--brief", is_flag=True, help=BRIEF_HELP)
def analyze(spec: str, output: Path | None, analyzers: tuple[str, ...], fmt: str, detail: bool, brief: bool) -> None:
    """Analyze the grasp in SPEC (a YAML file, or - for stdin) and report the verdicts.

    \b
    Every matrix is written to -o OUT.h5 with its units; see README "Output" for the layout.
    """
    from graspcli import pipeline
    from graspcli.spec import load_spec

    env = _env()
    style = _text_style(fmt, detail, brief)
    if output is not None:
        _check_writable(output, spec)
    model = load_spec(spec)
    root = pipeline.analyze(model, analyzers)
    root.children["provenance"] = pipeline.provenance(model)
    _write_and_emit(root, output, fmt, env, style, source=spec if spec != "-" else "")


@cli.command()
@click.argument("specs", nargs=-1, required=True, metavar="SPEC...")
def validate(specs: tuple[str, ...]) -> None:
    """Check spec files: schema, semantic checks, and the checks each analyzer makes of its
    input (e.g. wrench equilibrium), without writing anything.

    Prints one line per file and goes on after a bad one; exits 2 when any is invalid,
    3 when the only failures are numerical.
    """
    from graspcli import pipeline
    from graspcli.errors import NumericalError
    from graspcli.spec import load_spec

    env = _env()
    invalid = numerical = 0
    for s in specs:
        try:
            model = load_spec(s)
            pipeline.analyze(model)
            _plain(env.plain_stdout(), f"ok         {s}")
            for note in model.notes:
                _plain(env.plain_stdout(), f"  note: {note}")
        except SpecError as exc:
            invalid += 1
            _plain(env.plain_stdout(), f"invalid    {exc.with_file(s)}")
        except NumericalError as exc:
            numerical += 1
            _plain(env.plain_stdout(), f"numerical  {s}: {exc}")
    if invalid:
        raise SystemExit(int(ExitStatus.INVALID_INPUT))
    if numerical:
        raise SystemExit(int(ExitStatus.NUMERICAL))


@cli.command()
def schema() -> None:
    """Print the spec format as JSON Schema (draft-07), for editors and validators."""
    from graspcli.spec.schema import schema_json

    out = _env().stdout_file
    out.write(schema_json())
    out.flush()


@cli.command()
@click.argument("result", type=click.Path(dir_okay=False, path_type=Path), metavar="RESULT.h5")
@click.option("--format", "fmt", type=click.Choice(["text", "json", "csv"]), default="text", show_default=True,
              help="text report, the JSON tree, or (for a sweep or a batch summary.h5) the CSV table.")
@click.option("--detail", is_flag=True, help="Report every matrix, not just the verdicts and grasp matrices.")
@click.option("--brief", is_flag=True, help=BRIEF_HELP)
@click.option("--spec", "spec_name", metavar="NAME",
              help="In a batch's results.h5: the spec to report, by result name (its path relative to the "
                   "batch's PATH, without suffix: a/b for specs/a/b.yaml). Without it: one row per spec.")
def report(result: Path, fmt: str, detail: bool, brief: bool, spec_name: str | None) -> None:
    """Re-render a result file: from `analyze -o`, `sweep -o`, or a batch's results.h5 and summary.h5.

    \b
      graspcli report ex1.h5
      graspcli report runs/results.h5                  the batch's index: status, verdicts, margins
      graspcli report runs/results.h5 --spec example1  one spec of the batch, as `analyze` shows it
    """
    from graspcli.io import batchfile
    from graspcli.io.hdf5 import read_result

    style = _text_style(fmt, detail, brief)
    if batchfile.is_batch_file(result):
        from graspcli import batch as batching

        bf = batchfile.BatchFile(result)
        root = bf.tree(bf.find(spec_name)) if spec_name else batching.overview(bf)
        source = f"{result} --spec {spec_name}" if spec_name else str(result)
        if not spec_name and style == "brief":
            raise click.UsageError("--brief gives a line per analyzer of one spec: add --spec NAME")
        _emit(root, fmt, _env(), style, source=source)
        return
    if spec_name:
        raise click.UsageError(f"--spec chooses a spec of a batch's results.h5; {result} is not one")
    _emit(read_result(result), fmt, _env(), style, source=str(result))


@cli.command()
@click.argument("spec", metavar="SPEC")
@click.option("--vary", "ranges", multiple=True, metavar="PATH=START:STOP:N",
              help="Vary a spec field over a range; N points, or Nlog for log spacing (repeatable: a grid).")
@click.option("--values", "lists", multiple=True, metavar="PATH=v1,v2,...", help="Vary a field over listed values.")
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path),
              help="Write the grid, the figures at every point and the boundaries to this HDF5 file "
                   "(opens in xarray: group sweep/<analyzer>); a name ending in .csv writes the tidy CSV "
                   "table instead (one row per point and analyzer).")
@click.option("--analyzer", "analyzers", multiple=True, metavar="NAME", help=ANALYZER_HELP)
@click.option("--format", "fmt", type=click.Choice(["text", "json", "csv"]), default="text", show_default=True,
              help="text: stable fraction and boundaries; json: the whole result tree; csv: one row per point "
                   "and analyzer on stdout.")
@click.option("--jobs", type=click.IntRange(1), default=1, show_default=True,
              help="Worker processes for fields that cannot be evaluated as stacked arrays.")
@click.option("--scheduler", metavar="ADDRESS",
              help="Evaluate point-by-point fields on the Dask cluster of this scheduler (pip install "
                   "'graspcli[distributed]'; the workers need graspcli installed).")
@click.option("--no-boundary", is_flag=True, help="Skip locating the stability boundary by bisection.")
@click.option("--sample", "samples", multiple=True, metavar="PATH=normal(MEAN,SD)",
              help="Sample a field instead of a grid: normal(MEAN,SD), uniform(A,B) or lognormal(MU,SIGMA) "
                   "(repeatable); reports P(stable) with its 95 % Wilson interval, margin quantiles and each "
                   "field's rank correlation with the margin.")
@click.option("-n", "n_samples", type=click.IntRange(1), default=1000, show_default=True,
              help="Points drawn with --sample.")
@click.option("--seed", type=int, default=None, help="Seed of the --sample generator (default: fresh entropy).")
def sweep(spec: str, ranges: tuple[str, ...], lists: tuple[str, ...], output: Path | None,
          analyzers: tuple[str, ...], fmt: str, jobs: int, scheduler: str | None, no_boundary: bool,
          samples: tuple[str, ...] = (), n_samples: int = 1000, seed: int | None = None) -> None:
    """Run the spec's analyzers over a grid of field values and locate the stability boundary.

    \b
    PATH is a field path as in error messages, [*] for every index, the section prefix optional:
      graspcli sweep specs/example1.yaml --vary 'fingers[*].contact.kappa_object=-100:200:61'
      graspcli sweep specs/example1.yaml --vary 'fingers[*].joints[*].stiffness=0.1:100:40log' \\
          --vary 'fingers[*].contact.normal_force=1:100:40' -o map.h5
    Physical parameters (curvatures, forces, stiffnesses, damping, masses, the centre of gravity)
    are evaluated as stacked arrays, ~10⁵ points per second; geometry point by point (--jobs or
    --scheduler to spread those). The margin at each point is the analyzer's key figure (> 0
    where stable); the boundary along each axis is located by bisection.
    """
    from graspcli import pipeline
    from graspcli import sweep as sw
    from graspcli.spec import load_spec

    env = _env()
    if samples:  # robustness by sampling (graspcli.sampling), not a grid
        if ranges or lists or scheduler:
            raise click.UsageError("--sample draws random points: not with --vary, --values or --scheduler")
        _sampled_sweep(spec, samples, n_samples, seed, analyzers, jobs, output, fmt, env)
        return
    if not ranges and not lists:
        raise click.UsageError("give at least one --vary PATH=START:STOP:N or --values PATH=v1,v2")
    if scheduler and jobs != 1:
        raise click.UsageError("--jobs sets local workers; with --scheduler the cluster's workers run the points")
    if output is not None:
        _check_writable(output, spec)
    model = load_spec(spec)
    axes = sw.make_axes(model, ranges, lists)
    if scheduler:
        from graspcli.batch import DaskBackend

        backend = DaskBackend(scheduler)
        try:
            executor = backend.start()
            root = sw.run_sweep(model, axes, analyzers, jobs=max(1, backend.capacity()), executor=executor,
                                locate_boundary=not no_boundary)
        finally:
            backend.close()
    else:
        root = sw.run_sweep(model, axes, analyzers, jobs=jobs, locate_boundary=not no_boundary)
    root.children["provenance"] = pipeline.provenance(model)
    csv_output = output if output is not None and output.suffix.lower() == ".csv" else None
    if csv_output is not None:
        _write_csv(root, csv_output)
        output = None
    _write_and_emit(root, output, fmt, env)
    if csv_output is not None:
        env.stderr.print(f"wrote {csv_output}")


def _sampled_sweep(spec, samples, n, seed, analyzers, jobs, output, fmt, env) -> None:
    from graspcli import pipeline
    from graspcli.sampling import run_sampled
    from graspcli.spec import load_spec

    if output is not None:
        _check_writable(output, spec)
    model = load_spec(spec)
    root = run_sampled(model, samples, n, seed, analyzers, jobs=jobs)
    root.children["provenance"] = pipeline.provenance(model)
    _write_and_emit(root, output, fmt, env)


@cli.command()
@click.argument("spec", metavar="SPEC")
@click.option("--objective", required=True, metavar="ANALYZER.FIGURE",
              help="The figure to improve: an analyzer's margin (rolling.margin), modal.F, closure.epsilon_l1, "
                   "… (any number of the analyzer's result attributes).")
@click.option("--vary", "ranges", multiple=True, metavar="PATH=LO:HI",
              help="Vary a spec field within bounds (repeatable; [*] makes one variable of several fields).")
@click.option("--move", type=click.Choice(["contacts"]), help="Move the contacts over the object's surface "
              "(modal, D–H fingers; the paper's Sec. 11 planning).")
@click.option("--surface", type=click.Choice(["cylinder", "sphere", "ellipsoid", "box", "plane", "implicit"]),
              help="The object's surface for --move contacts, centred at the centroid, along the object axes.")
@click.option("--extent", metavar="X,Y,Z", help="--surface ellipsoid: its semi-axes; box: its half side lengths (m).")
@click.option("--normal", metavar="X,Y,Z", help="--surface plane: its outward normal (the plane passes through the contacts).")
@click.option("--equation", metavar="S(x,y,z)", help="--surface implicit: S with S = 0 on the surface and S > 0 "
              "outside, e.g. 'x^2 + z^2 - 0.03^2' (m; eq. 60 then an equality constraint).")
@click.option("--axis", type=click.Choice(["x", "y", "z"]), help="The cylinder's axis through the centroid "
              "(default: the one every contact is equally far from); a sphere's or ellipsoid's pole axis "
              "(default: the one the contacts are farthest from).")
@click.option("--max-move", default="10 mm", show_default=True, metavar="LENGTH",
              help="--move contacts: how far each contact may move along the surface, per surface coordinate.")
@click.option("--friction", type=click.FloatRange(min=0), metavar="MU",
              help="--move contacts: static friction coefficient f of eqs. (65)–(66).")
@click.option("--grip", default="1", show_default=True, metavar="N",
              help="--move contacts: the squeeze each finger adds along its inward normal, N (the bias force of eq. 63).")
@click.option("--sense", type=click.Choice(["max", "min"]), help="Maximise or minimise (default: max; min for "
              "modal.F = −Σ ρ_p s_p, which falls as the modes decay faster).")
@click.option("--method", type=click.Choice(["SLSQP", "trust-constr"]), default="SLSQP", show_default=True)
@click.option("--multi-start", type=click.IntRange(1), default=1, show_default=True,
              help="Starts: the spec's values and N−1 seeded random points within the bounds.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the random starts.")
@click.option("--max-iter", type=click.IntRange(1), default=200, show_default=True, help="Iterations per start.")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, path_type=Path), metavar="OUT.yaml",
              help="The optimised spec (the input's text with the changed fields replaced).")
@click.option("--result", type=click.Path(dir_okay=False, path_type=Path), metavar="OUT.h5",
              help="The result file: iterates, constraints, the analysis before and after (default OUT.h5 beside OUT.yaml).")
@click.option("--report", "full_report", is_flag=True, help="Also print the analyzer's summary before and after.")
def optimize(spec: str, objective: str, ranges: tuple[str, ...], move: str | None, surface: str | None,
             axis: str | None, extent: str | None, normal: str | None, equation: str | None, max_move: str, friction: float | None, grip: str, sense: str | None, method: str,
             multi_start: int, seed: int, max_iter: int, output: Path, result: Path | None, full_report: bool) -> None:
    """Improve an analyzer's figure over spec fields within bounds, or by moving the contacts.

    \b
      graspcli optimize specs/example1.yaml --objective rolling.margin \\
          --vary 'fingers[*].joints[*].stiffness=1:50' -o stiffer.yaml
      graspcli optimize specs/modal_three_finger_cylinder.yaml --objective modal.F \\
          --move contacts --surface cylinder --friction 0.5 -o better.yaml --report
    Gradients by forward differences, one stacked evaluation per iterate; SLSQP or trust-constr.
    The optimum is written into OUT.yaml and re-analyzed; the reported figure is the re-analysis's.
    No valid, stable point within the bounds: exit 3, nothing written. See docs/optimize.md.
    """
    from graspcli import optimize as op
    from graspcli import pipeline
    from graspcli.io.atomic import replacing_all
    from graspcli.io.hdf5 import write_result
    from graspcli.optimize_report import render_optimization
    from graspcli.spec import load_spec

    env = _env()
    result = result if result is not None else output.with_suffix(".h5")
    for out in (output, result):
        _check_writable(out, spec)
    if output == result:
        raise click.UsageError("--result must differ from -o")
    model = load_spec(spec)
    if move:
        if ranges:
            raise click.UsageError("--move contacts plans the contacts: not with --vary")
        if surface is None or friction is None:
            raise click.UsageError("--move contacts needs --surface and --friction")
        from graspcli.contact_planning import contact_problem

        problem = contact_problem(model, objective, surface, axis=axis, max_move=max_move, friction=friction,
                                  grip=grip, sense=sense, extent=extent, normal=normal, equation=equation)
    else:
        if surface or axis or extent or normal or equation or friction is not None:
            raise click.UsageError("--surface, --axis, --extent, --normal, --equation and --friction belong to "
                                   "--move contacts")
        problem = op.design_problem(model, objective, ranges, sense)
    root, text = op.run_optimize(model, problem, method, multi_start, seed, max_iter)
    root.children["provenance"] = pipeline.provenance(model)
    def write_both():  # together: both files change, or neither does
        with replacing_all([output, result]) as (spec_tmp, result_tmp):
            spec_tmp.write_bytes(text.encode("utf-8"))
            write_result(root, result_tmp)

    _writing(output, write_both)
    render_optimization(root, env.stdout, analyses=full_report)
    _plain(env.stderr, f"wrote {output} and {result}")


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
            _plain(env.stdout, name)
        return
    output = output or result.with_suffix(".png")
    _check_writable(output, str(result))
    plotting.check_figure_path(output)
    fig = plotting.make_figure(root, which)
    _writing(output, lambda: plotting.save_figure(fig, output))
    _plain(env.stderr, f"wrote {output}")


@cli.command()
@click.argument("paths", nargs=-1, required=True, metavar="PATH...")
@click.option("-o", "--output-dir", "outdir", required=True, metavar="OUTDIR",
              type=click.Path(file_okay=False, path_type=Path),
              help="Folder of the results (created when missing).")
@click.option("-j", "--jobs", type=click.IntRange(min=1), metavar="N",
              help="Local worker processes.  [default: the number of cores]")
@click.option("--scheduler", metavar="ADDRESS",
              help="Run on the Dask cluster of this scheduler (e.g. tcp://10.0.0.5:8786) instead of local "
                   "processes. Needs pip install 'graspcli[distributed]'; the workers need graspcli (same "
                   "version) but no access to the specs or OUTDIR.")
@click.option("--resume", is_flag=True,
              help="Skip each spec whose result in OUTDIR has the same spec sha256 and graspcli version.")
@click.option("--fail-fast", is_flag=True, help="Stop at the first failing spec (the specs in progress finish).")
@click.option("--per-spec", is_flag=True,
              help="Write one HDF5 result file per spec (specs/a/b.yaml -> OUTDIR/a/b.h5) instead of "
                   "OUTDIR/results.h5; slower: a file costs ~100 HDF5 objects.")
def batch(paths: tuple[str, ...], outdir: Path, jobs: int | None, scheduler: str | None, resume: bool,
          fail_fast: bool, per_spec: bool) -> None:
    """Analyze every spec under PATH... (folders recursively, files, globs) into OUTDIR.

    \b
    OUTDIR/results.h5 holds every spec's results, the arrays of specs alike stacked along a
    'result' axis (named by relative path: specs/a/b.yaml -> a/b), with an index of status,
    sha256 and error per spec; plus summary.csv and summary.h5: spec, sha256, analyzer, verdict,
    key figure (the stability margin, > 0 where stable), wall time, error. All are written
    together and atomically. A failing spec does not stop the others.
      graspcli report OUTDIR/results.h5 --spec a/b     one spec's report
      graspcli diff OUTDIR baseline/                   compare with an earlier batch
    Ctrl-C or SIGTERM stops cleanly: finished results are kept, no partial file is left, and
    the same command with --resume finishes the batch. See docs/batch.md.
      graspcli batch specs -o runs
      graspcli batch 'sweeps/**/*.yaml' -o runs --resume --jobs 8
      graspcli batch specs -o runs --scheduler tcp://10.0.0.5:8786
    \b
    Exit status: 0 all done, 2 a spec was invalid, 3 only numerical failures, 1 other
    failures, 130 / 143 stopped by SIGINT / SIGTERM.
    """
    from graspcli import batch as batching

    env = _env()
    if jobs is not None and scheduler:
        raise click.UsageError("--jobs sets local workers; with --scheduler the cluster's workers run the specs")
    specs = batching.discover(paths)
    backend = batching.DaskBackend(scheduler) if scheduler else batching.LocalBackend(jobs, len(specs))
    display = _BatchDisplay(env)
    try:
        report = batching.run_batch(specs, outdir, backend, resume=resume, fail_fast=fail_fast,
                                    command=" ".join(sys.argv), per_spec=per_spec, on_start=display.start,
                                    on_outcome=display.outcome, on_notice=display.notice)
    finally:
        display.stop()
    _batch_report(env, report)
    if report.exit_status:
        raise SystemExit(report.exit_status)


class _BatchDisplay:
    """Progress of a batch on stderr: a rich progress bar on a terminal, else a plain line per spec."""

    def __init__(self, env: Environment):
        # a line per spec costs rich ~0.4 ms in the coordinator, which shares the cores with the
        # workers: where it is not a terminal the same lines go out without rich
        self.console = env.plain_stderr()
        self.progress = None
        self.total = self.ok = self.failed = 0
        self.t0 = 0.0

    def start(self, total: int) -> None:
        import time

        self.total, self.t0 = total, time.monotonic()
        if getattr(self.console, "is_terminal", False):  # a PlainConsole is never one
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

            self.progress = Progress(
                TextColumn("batch"), BarColumn(), MofNCompleteColumn(),
                TextColumn("[green]{task.fields[ok]} done[/] [red]{task.fields[failed]} failed[/]"),
                TextColumn("{task.fields[rate]}"), TextColumn("ETA"), TimeRemainingColumn(),
                console=self.console)
            self.task = self.progress.add_task("batch", total=total, ok=0, failed=0, rate="")
            self.progress.start()

    def outcome(self, spec, outcome, done: int) -> None:
        import time

        self.failed += outcome.failed
        self.ok += outcome.status == "ok"
        elapsed = time.monotonic() - self.t0
        rate = f"{done / elapsed:.1f} specs/s" if elapsed > 0 else ""
        status = "skipped" if outcome.resumed else outcome.status
        if outcome.status == "ok":
            detail = "up to date (--resume)" if outcome.resumed else "; ".join(
                _row_text(r) for r in outcome.rows) + f"  {outcome.wall_time_s:.3f} s"
        else:
            detail = outcome.error
        if self.progress is not None:
            self.progress.update(self.task, completed=done, ok=self.ok, failed=self.failed, rate=rate)
            if outcome.failed:
                _plain(self.progress.console, f"{status:<9} {detail}")
            return
        width = len(str(self.total))
        _plain(self.console, f"[{done:>{width}}/{self.total}] {status:<9} {spec.source}  {detail}")

    def notice(self, text: str) -> None:
        _plain(self.progress.console if self.progress is not None else self.console, f"note: {text}")

    def stop(self) -> None:
        if self.progress is not None:
            self.progress.stop()
            self.progress = None


def _plain(console, text: str, soft_wrap: bool = True) -> None:
    """Print ``text`` as it is: a rich Text is never read as markup (``[red]``) nor emoji
    (``:100:``), whatever the console's settings — paths, names and messages are the user's."""
    if hasattr(console, "print_as_is"):  # a graspcli.layout.PlainConsole
        if soft_wrap:
            console.print_as_is(text)
            return
        console = console.rich()
    from rich.text import Text

    console.print(Text(text), soft_wrap=soft_wrap)


def _print_wide(console, table) -> None:
    # a terminal's width is the limit; a log (CI, a pipe) has none, so long paths stay whole
    if console.is_terminal:
        console.print(table)
        return
    saved = console.width
    console.width = max(saved, 160)
    try:
        console.print(table)
    finally:
        console.width = saved


def _row_text(row) -> str:
    import math

    if math.isnan(row.key_figure):
        return f"{row.analyzer} {row.verdict}"
    path = row.key_figure_path
    name = "margin" if path == "@margin" else ("λmin" if path.endswith("eigenvalues") else path.rsplit("/", 1)[-1])
    return f"{row.analyzer} {row.verdict} ({name} {row.key_figure:.6g})"


def _batch_report(env: Environment, report) -> None:
    from rich.table import Table
    from rich.text import Text

    failures = report.failures
    if failures:
        table = Table(title=f"{len(failures)} failed", title_justify="left")
        table.add_column("spec", overflow="fold")
        table.add_column("status", no_wrap=True)
        table.add_column("error", overflow="fold")
        for spec, outcome in failures:
            table.add_row(Text(spec.source), Text(outcome.status), Text(outcome.error))
        _print_wide(env.stdout, table)
    counts = ", ".join(f"{report.count(s)} {s}" for s in ("ok", "invalid", "numerical", "error", "not run")
                       if report.count(s) or s == "ok")
    resumed = f" ({report.resumed} up to date)" if report.resumed else ""
    computed = sum(o.status != "not run" and not o.resumed for o in report.outcomes)
    rate = f", {computed / report.elapsed_s:.1f} specs/s" if report.elapsed_s > 0 and computed else ""
    _plain(env.stdout, f"{len(report.specs)} specs: {counts}{resumed} in {report.elapsed_s:.1f} s{rate} "
                       f"on {report.backend}; summary in {report.outdir / 'summary.csv'} and summary.h5")
    if report.signal is not None:
        import signal as _signal

        done = len(report.specs) - report.count("not run")
        _plain(env.stderr, f"interrupted by {_signal.Signals(report.signal).name}: {done} of {len(report.specs)} "
                           f"specs done; run the same command with --resume to finish")
    elif report.stopped == "fail-fast":
        _plain(env.stderr, f"stopped at the first failure (--fail-fast): {report.count('not run')} specs not run")


@cli.command()
@click.argument("a", metavar="A")
@click.argument("b", metavar="B")
@click.option("--rtol", type=float, default=1e-7, show_default=True,
              help="Relative tolerance: numbers pass when |a - b| <= atol + rtol*|b| (B is the reference).")
@click.option("--atol", type=float, default=1e-9, show_default=True,
              help="Absolute tolerance in SI units (what makes values near zero comparable).")
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True,
              help="text: a table of the differences; json: the same for scripts.")
def diff(a: str, b: str, rtol: float, atol: float, fmt: str) -> None:
    """Compare results A and B: two result files, or two folders of them.

    \b
    Folders are paired by relative path (only *.h5 files; one on one side only is a
    difference). Every dataset and attribute is compared except /provenance: numbers with
    --rtol and --atol at once (like numpy.isclose), strings (verdicts, units) exactly,
    eigenvalues as sets, eigenvectors up to sign (by subspace for repeated eigenvalues).
      graspcli diff new.h5 old.h5
      graspcli diff runs sample_runs --format json
    \b
    Exit status: 0 same, 1 different, 2 error (unreadable, not a graspcli result, another
    format version).
    """
    import json

    from graspcli.diff import diff_paths

    env = _env()
    result = diff_paths(a, b, rtol=rtol, atol=atol)
    if fmt == "json":
        env.stdout.file.write(json.dumps(result.to_json(), indent=2, ensure_ascii=False) + "\n")
        env.stdout.file.flush()
    else:
        _diff_table(env, result)
    if not result.same:
        raise SystemExit(int(ExitStatus.ERROR))


def _diff_table(env: Environment, result) -> None:
    from rich.table import Table
    from rich.text import Text

    tol = f"rtol={result.rtol:g}, atol={result.atol:g}"
    if result.same:
        _plain(env.stdout, f"same: {len(result.files)} file(s) compared ({tol})")
        return
    with_file = any(d.file for d in result.differences)
    table = Table()
    if with_file:
        table.add_column("file", overflow="fold")
    table.add_column("path", overflow="fold")
    table.add_column("what")
    table.add_column("max abs", justify="right", no_wrap=True)
    table.add_column("max rel", justify="right", no_wrap=True)
    table.add_column("A", max_width=40)
    table.add_column("B", max_width=40)

    def number(x) -> Text:
        return Text("" if x is None else f"{x:.3g}", justify="right")

    for d in result.differences:
        what = d.kind if d.kind != "value" or d.compared in ("exactly", "elementwise") else f"value ({d.compared})"
        if d.count is not None and d.size not in (None, 1):
            what += f", {d.count} of {d.size}"
        cells = [Text(d.path or "(whole file)"), Text(what), number(d.max_abs), number(d.max_rel), Text(d.a), Text(d.b)]
        table.add_row(*([Text(d.file)] if with_file else []), *cells)
    _print_wide(env.stdout, table)
    files = len({d.file for d in result.differences})
    total = len(result.files) + sum(d.path == "" for d in result.differences)  # + files on one side only
    _plain(env.stdout, f"{len(result.differences)} difference(s) in {files} of {total} file(s) ({tol})")


def _text_style(fmt: str, detail: bool, brief: bool) -> str:
    """"summary", "detail" or "brief"; the flags exclude each other and JSON."""
    if detail and brief:
        raise click.UsageError("--detail and --brief exclude each other")
    if fmt != "text" and (detail or brief):
        raise click.UsageError(f"--detail and --brief shape the text report, not --format {fmt}")
    return "detail" if detail else ("brief" if brief else "summary")


def _csv_text(root) -> str:
    from graspcli.io.csvio import NotATable, result_to_csv

    try:
        return result_to_csv(root)
    except NotATable as exc:
        raise click.UsageError(str(exc)) from None


def _write_csv(root, output: Path) -> None:
    from graspcli.io.atomic import write_bytes

    text = _csv_text(root)
    _writing(output, lambda: write_bytes(output, text.encode("utf-8")))


def _emit(root, fmt: str, env: Environment, style: str = "summary", source: str = "") -> None:
    if fmt == "csv":
        env.stdout_file.write(_csv_text(root))
        env.stdout_file.flush()
        return
    if fmt == "json":
        from graspcli.io.jsonio import result_to_json

        env.stdout_file.write(result_to_json(root) + "\n")
        env.stdout_file.flush()
    else:
        from graspcli.report import render_brief, render_report, render_summary

        if style == "brief":
            if root.attrs.get("kind") in ("sweep", "batch-summary"):
                raise click.UsageError("--brief gives a line per analyzer of an analysis; a sweep or a batch "
                                       "summary is a table: use --format csv")
            render_brief(root, env.plain_stdout(), source)
        else:
            (render_report if style == "detail" else render_summary)(root, env.plain_stdout())


def _write_and_emit(root, output: Path | None, fmt: str, env: Environment, style: str = "summary",
                    source: str = "") -> None:
    """Write the result file (if asked) and print the report or JSON. JSON is encoded first, so
    a tree that cannot be encoded fails before any file is written."""
    text = None
    if fmt == "json":
        from graspcli.io.jsonio import result_to_json

        text = result_to_json(root) + "\n"
    elif fmt == "csv":
        text = _csv_text(root)
    if output is not None:
        from graspcli.io.hdf5 import write_result

        _writing(output, lambda: write_result(root, output))
    if text is not None:
        env.stdout_file.write(text)
        env.stdout_file.flush()
    else:
        _emit(root, fmt, env, style, source)
        if output is not None:
            _plain(env.plain_stderr(), f"wrote {output}")


def _writing(output: Path, write) -> None:
    """Run ``write``; an operating-system refusal names the file and the reason: exit 2 when
    the path is at fault (permission, read-only), 1 when the machine is (a full disk)."""
    from graspcli.errors import WriteError
    from graspcli.io.atomic import os_error

    try:
        write()
    except (OSError, RuntimeError) as exc:
        failed = os_error(exc, output)
        if failed is None:
            if isinstance(exc, RuntimeError):
                raise
            failed = exc
        raise WriteError(str(output), failed) from None


def _check_writable(output: Path, *inputs: str) -> None:
    """Refuse an output that cannot be written or that would replace one of the inputs."""
    parent = output.parent if str(output.parent) else Path(".")
    if not parent.is_dir():
        raise SpecError(f"cannot write the result: folder {str(parent)!r} does not exist", file=str(output))
    if output.is_dir():
        raise SpecError("cannot write the result: is a directory", file=str(output))
    for given in inputs:
        if given != "-" and output.exists() and Path(given).exists() and os.path.samefile(output, given):
            raise SpecError("the output would replace the input file; choose another -o", file=str(output))


#: BLAS thread pools of one thread unless the user says otherwise: graspcli's matrices are small
#: (≤ 100 × 100, in stacks), where a pool's threads only wait on each other — on 2 cores a 12 × 12
#: triangular solve took 0.87 ms with OpenBLAS's pool and 0.16 ms without — and batch and sweep
#: workers are one process per core already.
SINGLE_THREADED_BLAS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def main(argv: list[str] | None = None, env: Environment | None = None) -> None:
    """Entry point: run the CLI and exit with the status of :class:`ExitStatus`."""
    if "numpy" not in sys.modules:  # read when numpy loads its BLAS: too late once it has
        for name in SINGLE_THREADED_BLAS:
            os.environ.setdefault(name, "1")
    sys.exit(run(argv, env))


def run(argv: list[str] | None = None, env: Environment | None = None) -> int:
    """Run the CLI and return the exit status instead of exiting (for tests and embedding)."""
    import warnings

    env = env or Environment()
    previous = _terminate_as_exception()
    try:
        with warnings.catch_warnings():
            # overflow/invalid-value warnings of absurd inputs: the analysis reports the failure itself
            warnings.filterwarnings("ignore", category=RuntimeWarning, module=r"graspcli\..*")
            cli.main(args=argv, prog_name="graspcli", standalone_mode=False, obj=env)
    except Terminated:
        env.stderr.print("terminated")
        return 143
    except GraspcliError as exc:
        _plain(env.plain_stderr(), f"error: {exc}")
        return int(exc.exit_status)
    except click.exceptions.Abort:
        env.stderr.print("aborted")
        return 130
    except click.ClickException as exc:
        exc.show(file=env.stderr_file)
        return int(ExitStatus.INVALID_INPUT) if exc.exit_code == 2 else exc.exit_code
    except KeyboardInterrupt:
        env.stderr.print("interrupted")
        return 130
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 0
    except Exception as exc:  # a bug: say so in one line; the traceback only on request
        if os.environ.get("GRASPCLI_DEBUG"):
            raise
        _plain(env.plain_stderr(), f"internal error: {type(exc).__name__}: {exc} (set GRASPCLI_DEBUG=1 for the traceback)")
        return int(ExitStatus.ERROR)
    finally:
        _restore_sigterm(previous)
    return int(ExitStatus.OK)


class Terminated(BaseException):
    """SIGTERM, raised where the process is so that temporary files are cleaned up."""


def _terminate_as_exception():
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None

    def raise_terminated(signum, frame):
        raise Terminated()

    try:
        return signal.signal(signal.SIGTERM, raise_terminated)
    except (ValueError, OSError):
        return None


def _restore_sigterm(previous) -> None:
    import signal

    if previous is not None:
        try:
            signal.signal(signal.SIGTERM, previous)
        except (ValueError, OSError):
            pass

"""graspcli from Python: load a spec, analyze it, sweep it, read a result file.

The same code path as the command line (spec → validated model → analyzers → result tree), for
notebooks and scripts. Errors are the CLI's: :class:`graspcli.errors.SpecError` (invalid input,
with file and field path) and :class:`graspcli.errors.NumericalError`.

>>> from graspcli import api
>>> spec = api.load("specs/example1.yaml")
>>> result = api.analyze(spec)
>>> {name: v.verdict for name, v in api.verdicts(result).items()}
{'sliding': 'unstable', 'rolling': 'stable'}
>>> print(api.verdicts(result)["sliding"].reason)
unstable: stiffness -1.41e3 N/m along y (translation)
>>> round(float(result["rolling/grasp/stiffness"].data[1, 1]), 1)   # N/m
18117.6
>>> api.to_dict(result)["rolling"]["attrs"]["stable"]
True

A sweep over a field path (as in error messages; ``[*]`` for every index):

>>> grid = api.sweep(spec, vary=["fingers[*].contact.normal_force=5:50:10"], analyzers=("rolling",))
>>> grid["sweep/rolling/stable"].data.all(), grid["sweep/rolling/margin"].units
(np.True_, 'mixed (N/m, N/rad, N·m/rad)')

Many specs at once — specs of one structure go to each analyzer as one stack (as ``graspcli
batch`` analyzes a folder); a spec's error comes back in its place instead of being raised:

>>> from pathlib import Path
>>> text = Path("specs/example1.yaml").read_text()
>>> grips = [api.load(f"grip-{f}.yaml", text.replace("normal_force: 10", f"normal_force: {f}")) for f in (5, 10, 40)]
>>> [round(api.verdicts(r)["rolling"].margin, 3) for r in api.analyze_many(grips)]
[3.61, 3.349, 1.757]
>>> unbalanced = api.load("bad.yaml", text.replace("normal_force: 10", "normal_force: 12", 1))
>>> failed = api.analyze_many([grips[0], unbalanced])[1]
>>> type(failed).__name__, failed.path
('SpecError', 'planar.fingers')

An optimisation (``graspcli optimize``): the result tree and the optimised spec's text:

>>> best, text = api.optimize(spec, "rolling.margin", vary=["fingers[*].joints[*].stiffness=1:50"])
>>> best["optimize"].attrs["objective_after"] == api.analyze(api.load("x.yaml", text))["rolling"].attrs["margin"]
True
"""

from __future__ import annotations

from pathlib import Path
from typing import Union

from graspcli import pipeline
from graspcli import verdict as _verdict
from graspcli.results import Group
from graspcli.spec import load_spec
from graspcli.spec.model import GraspSpec

__all__ = ["load", "analyze", "analyze_many", "verdicts", "sweep", "optimize", "read", "write", "to_dict"]


def load(source: Union[str, Path], text: str | None = None) -> GraspSpec:
    """The validated model of a spec file (or of ``text``, named ``source`` in messages)."""
    return load_spec(str(source), text)


def analyze(spec: GraspSpec, analyzers: tuple[str, ...] = ()) -> Group:
    """Run the spec's analyzers (or the ones named) and return the result tree: one group per
    analyzer, every array with its units (``result["rolling/grasp/stiffness"].units``)."""
    return pipeline.analyze(spec, tuple(analyzers))


def analyze_many(specs, analyzers: tuple[str, ...] = ()) -> list:
    """:func:`analyze` of each spec, the specs of one structure analyzed as one stack per
    analyzer (array operations instead of a loop; the results are those of :func:`analyze`).
    Returns, in order, each spec's result tree or the exception analyzing it raised
    (SpecError, NumericalError), so one bad spec does not stop the rest."""
    return pipeline.analyze_many(list(specs), tuple(analyzers))


def verdicts(result: Group) -> dict[str, _verdict.Verdict]:
    """The verdict record of each analyzer in a result tree (from :func:`analyze` or :func:`read`)."""
    return {name: _verdict.read(g) for name, g in result.children.items()
            if isinstance(g, Group) and "verdict" in g.attrs and name not in ("spec", "provenance")}


def sweep(spec: GraspSpec, vary: tuple[str, ...] | list[str] = (), values: tuple[str, ...] | list[str] = (),
          analyzers: tuple[str, ...] = (), locate_boundary: bool = True) -> Group:
    """``graspcli sweep``: ``vary`` holds ``PATH=START:STOP:N`` ranges, ``values`` ``PATH=v1,v2``
    lists; the result holds the axes with units and, per analyzer, the verdict, stable flag,
    margin and eigenvalues at every grid point and the located boundary."""
    from graspcli import sweep as _sweep

    axes = _sweep.make_axes(spec, tuple(vary), tuple(values))
    return _sweep.run_sweep(spec, axes, tuple(analyzers), locate_boundary=locate_boundary)


def optimize(spec: GraspSpec, objective: str, vary: tuple[str, ...] | list[str] = (), move: str | None = None,
             method: str = "SLSQP", multi_start: int = 1, seed: int = 0, **contacts) -> tuple[Group, str]:
    """``graspcli optimize``: ``objective`` ``ANALYZER.FIGURE``; ``vary`` holds ``PATH=LO:HI``
    bounds, or ``move="contacts"`` with the keywords of
    :func:`graspcli.contact_planning.contact_problem` (``surface``, ``friction``, ``max_move``,
    ``grip``, ``axis``, ``extent``). Returns the result tree (docs/optimize.md) and the
    optimised spec's text; raises :class:`graspcli.optimize.InfeasibleError` when no valid,
    stable, feasible point is found."""
    from graspcli import optimize as _optimize

    if move == "contacts":
        from graspcli.contact_planning import contact_problem

        problem = contact_problem(spec, objective, **contacts)
    elif move is not None:
        raise ValueError(f"move must be None or 'contacts', got {move!r}")
    else:
        problem = _optimize.design_problem(spec, objective, tuple(vary))
    return _optimize.run_optimize(spec, problem, method, multi_start, seed)


def read(path: Union[str, Path], spec: str | None = None) -> Group:
    """A result file (HDF5 ``.h5`` or JSON) as a result tree; for a batch's ``results.h5`` the
    tree of the spec named ``spec`` (its result name: relative path without suffix), or without
    it the batch's index (a row per analyzer of each spec).

    >>> one = read("sample_runs/results.h5", spec="example1")
    >>> one["sliding"].attrs["verdict"], one.attrs["name"]
    ('unstable', 'example-1')
    >>> index = read("sample_runs/results.h5")["index"]
    >>> sorted(set(index["analyzer"].data.tolist()))[:3]
    ['closure', 'contact-dynamics', 'gravity-spring']
    """
    path = Path(path)
    if path.suffix.lower() == ".json":
        from graspcli.io.jsonio import result_from_json

        return result_from_json(path.read_text(), source=str(path))
    from graspcli.io import batchfile

    if batchfile.is_batch_file(path):
        from graspcli.batch import overview

        bf = batchfile.BatchFile(path)
        return bf.tree(bf.find(spec)) if spec else overview(bf)
    if spec is not None:
        from graspcli.errors import ResultFileError

        raise ResultFileError(f"{path}: not a batch file; spec= chooses a spec of a batch's results.h5")
    from graspcli.io.hdf5 import read_result

    return read_result(path)


def write(result: Group, path: Union[str, Path]) -> None:
    """Write a result tree to HDF5, atomically (a failed write leaves no partial file)."""
    from graspcli.io.hdf5 import write_result

    write_result(result, path)


def to_dict(result: Group) -> dict:
    """The result tree as plain Python data (what ``--format json`` prints, decoded)."""
    import json

    from graspcli.io.jsonio import result_to_json

    return json.loads(result_to_json(result))

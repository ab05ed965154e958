"""Compare graspcli result files, or folders of them, and say what differs and by how much.

Used by ``graspcli diff`` and by the CI regression baseline (``sample_runs/``). Nothing here
prints: :func:`diff_paths` returns a :class:`DiffResult` of :class:`Difference` records that the
CLI renders as a table or JSON.

Rules (B is the reference, as ``b`` in ``numpy.isclose``):

* every dataset and attribute is compared, except the root's ``provenance`` group (time, host,
  command line, wall times: the part that changes from run to run);
* numbers pass when ``|a - b| <= atol + rtol * |b|`` entry by entry (both tolerances at once,
  because a relative test alone fails on eigenvalues near zero); NaN equals NaN; ints and floats
  compare as numbers; strings (verdicts, units, labels, descriptions) and bools exactly;
* a dataset named ``eigenvalues`` or ``*_eigenvalues`` is compared as a set along its last axis
  (each value paired with its nearest on the other side: real and complex alike, so an order
  that LAPACK may change is no difference);
* the sibling ``eigenvectors`` / ``*_eigenvectors`` / ``mode_shapes`` (column k belongs to eigenvalue k) follows
  that pairing and is compared up to sign (phase, for complex vectors) per column; for
  eigenvalues equal within the tolerances on either side only the subspace the columns span is
  compared: B's columns are replaced by the projection of A's columns onto B's subspace, so the
  entries differ by the sine of the angle between the subspaces;
* with folders, files are paired by relative path; only ``*.h5`` files take part (hidden ones
  and other files such as ``summary.csv`` are ignored); a file on one side only is a difference;
* a batch file (``results.h5``) stands for the per-spec files it holds: each spec's tree is
  paired by the per-spec path it stands for (``a/b.h5``), so a batch folder compares with
  another or with a ``--per-spec`` one; a spec that failed compares by status and message.

An unreadable file, a file that is not a graspcli result or one of another format version
raises :class:`~graspcli.errors.ResultFileError` (exit status 2).
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Union

import numpy as np

from graspcli.errors import ResultFileError
from graspcli.results import Array, Group

__all__ = ["DEFAULT_RTOL", "DEFAULT_ATOL", "Difference", "DiffResult", "diff_paths", "diff_trees",
           "result_files"]

#: Default relative tolerance: far above the rounding noise of the analyzers (~1e-12 relative,
#: more through finite differences) and far below any change worth a baseline update.
DEFAULT_RTOL = 1e-7
#: Default absolute tolerance (SI units): rounding noise of entries that should be 0 next to
#: stiffnesses of 1e4 N/m is ~1e-11; eigenvalues cross zero at this scale too.
DEFAULT_ATOL = 1e-9

#: Root children left out of every comparison.
EXCLUDED = frozenset({"provenance"})

_VALUE_FORMAT = "{:.10g}"


@dataclass
class Difference:
    """One difference between A and B.

    ``file`` is the relative path of the file pair ("" when two files were given), ``path`` the
    node in the tree, with ``@name`` for an attribute. ``kind``: ``value`` (numbers or strings
    differ), ``shape``, ``type`` (group vs dataset, string vs number …), ``only in A``,
    ``only in B``. For numeric values ``max_abs`` / ``max_rel`` are over all entries
    (``max_rel`` = max |a - b| / |b|, inf where b = 0 ≠ a), ``count`` of ``size`` entries are
    outside the tolerances and ``a`` / ``b`` render the worst one (its index first).
    ``compared`` says how: ``elementwise``, ``as a set``, ``up to sign`` or ``exactly``.
    """

    file: str
    path: str
    kind: str
    a: str
    b: str
    max_abs: float | None = None
    max_rel: float | None = None
    count: int | None = None
    size: int | None = None
    compared: str = "exactly"

    def to_json(self) -> dict:
        """Plain JSON data; non-finite numbers as the strings "inf" / "nan"."""
        out = asdict(self)
        for key in ("max_abs", "max_rel"):
            v = out[key]
            if v is not None and not math.isfinite(v):
                out[key] = "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
        return out


@dataclass
class DiffResult:
    """What :func:`diff_paths` found: the files compared and the differences."""

    a: str
    b: str
    rtol: float
    atol: float
    files: list[str] = field(default_factory=list)
    differences: list[Difference] = field(default_factory=list)

    @property
    def same(self) -> bool:
        return not self.differences

    def to_json(self) -> dict:
        return {"same": self.same, "a": self.a, "b": self.b, "rtol": self.rtol, "atol": self.atol,
                "files_compared": len(self.files),
                "differences": [d.to_json() for d in self.differences]}


def diff_paths(a: Union[str, Path], b: Union[str, Path], *, rtol: float = DEFAULT_RTOL,
               atol: float = DEFAULT_ATOL) -> DiffResult:
    """Compare two result files, or two folders of result files paired by relative path.

    Raises ResultFileError for a missing path, a file against a folder, folders without any
    result file, or any file :func:`graspcli.io.hdf5.read_result` cannot read.
    """
    _check_tolerances(rtol, atol)
    pa, pb = Path(a), Path(b)
    for p in (pa, pb):
        if not p.exists():
            raise ResultFileError(f"{p}: no such file or folder")
    result = DiffResult(str(a), str(b), rtol, atol)
    if pa.is_dir() != pb.is_dir():
        folder, file = (pa, pb) if pa.is_dir() else (pb, pa)
        raise ResultFileError(f"cannot compare the folder {str(folder)!r} with the file {str(file)!r}")
    if not pa.is_dir():
        sources_a, sources_b = _sources(pa, ""), _sources(pb, "")
        if (list(sources_a) == [""]) != (list(sources_b) == [""]):
            batch, single = (pa, pb) if list(sources_b) == [""] else (pb, pa)
            raise ResultFileError(f"cannot compare the batch file {str(batch)!r} with the single result "
                                  f"{str(single)!r}: use graspcli report {batch} --spec NAME")
    else:
        sources_a, sources_b = {}, {}
        for rel in result_files(pa):
            sources_a.update(_sources(pa / rel, rel))
        for rel in result_files(pb):
            sources_b.update(_sources(pb / rel, rel))
        if not sources_a and not sources_b:
            raise ResultFileError(f"no result files (*.h5) under {str(pa)!r} or {str(pb)!r}")
    for rel in sorted(set(sources_a) | set(sources_b)):
        if rel not in sources_b:
            result.differences.append(Difference(rel, "", "only in A", "present", "missing"))
        elif rel not in sources_a:
            result.differences.append(Difference(rel, "", "only in B", "missing", "present"))
        else:
            result.files.append(rel)
            ta, tb = sources_a[rel](), sources_b[rel]()
            if isinstance(ta, Group) and isinstance(tb, Group):
                result.differences += diff_trees(ta, tb, rtol=rtol, atol=atol, file=rel)
            elif ta != tb:
                result.differences.append(Difference(rel, "", "status", _status_text(ta), _status_text(tb)))
    return result


def _sources(path: Path, rel: str) -> dict:
    """What a result file stands for: {its relative path: loader of its tree}; for a batch file
    {each spec's per-spec path: loader of its tree, or of (status, message) when it failed}."""
    from graspcli.io import batchfile
    from graspcli.io.hdf5 import read_result

    if not batchfile.is_batch_file(path):
        return {rel: lambda: read_result(path)}
    bf = batchfile.BatchFile(path)
    base = rel.rsplit("/", 1)[0] + "/" if "/" in rel else ""
    return {base + e.output: (lambda e=e: bf.tree(e) if e.status == "ok" else (e.status, e.message))
            for e in bf.entries}


def _status_text(outcome) -> str:
    if isinstance(outcome, Group):
        return "ok"
    status, message = outcome
    return f"{status}: {message}" if message else status


def result_files(folder: Union[str, Path]) -> list[str]:
    """Relative POSIX paths of the ``*.h5`` files under ``folder``, sorted; hidden entries skipped."""
    folder = Path(folder)
    out = []
    for dirpath, dirnames, filenames in os.walk(folder):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith("."))
        for name in filenames:
            if name.endswith(".h5") and not name.startswith("."):
                out.append((Path(dirpath) / name).relative_to(folder).as_posix())
    return sorted(out)


def diff_trees(a: Group, b: Group, *, rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL,
               file: str = "") -> list[Difference]:
    """The differences between two result trees (root groups), provenance left out."""
    _check_tolerances(rtol, atol)
    return _Comparer(rtol, atol, file).group(a, b, "", root=True)


# --- the walk --------------------------------------------------------------------------


class _Comparer:
    def __init__(self, rtol: float, atol: float, file: str):
        self.rtol, self.atol, self.file = rtol, atol, file
        self.out: list[Difference] = []

    def add(self, path: str, kind: str, a: str, b: str, **numbers) -> None:
        self.out.append(Difference(self.file, path or "/", kind, a, b, **numbers))

    def group(self, a: Group, b: Group, path: str, root: bool = False) -> list[Difference]:
        self.attrs(a.attrs, b.attrs, path)
        if a.description != b.description:
            self.add(f"{path}@description", "value", _render(a.description), _render(b.description))
        names_a = [n for n in a.children if not (root and n in EXCLUDED)]
        names_b = [n for n in b.children if not (root and n in EXCLUDED)]
        handled: set[str] = set()
        for name in names_a:
            if name in b.children and isinstance(a.children[name], Array):
                pair = next((p for p in _eigenvector_siblings(name)
                             if all(isinstance(t.children.get(p), Array) for t in (a, b))), None)
                if pair:
                    self.eigen(a.children[name], b.children[name], a.children[pair], b.children[pair],
                               f"{path}/{name}", f"{path}/{pair}")
                    handled.update((name, pair))
        for name in names_a:
            child_path = f"{path}/{name}"
            if name not in b.children:
                self.add(child_path, "only in A", _kind(a.children[name]), "missing")
                continue
            ca, cb = a.children[name], b.children[name]
            if isinstance(ca, Group) and isinstance(cb, Group):
                self.group(ca, cb, child_path)
            elif isinstance(ca, Array) and isinstance(cb, Array):
                self.array_meta(ca, cb, child_path)
                if name not in handled:
                    self.data(ca.data, cb.data, child_path,
                              "as a set" if _is_eigenvalues(name) else "elementwise")
            else:
                self.add(child_path, "type", _kind(ca), _kind(cb))
        for name in names_b:
            if name not in a.children:
                self.add(f"{path}/{name}", "only in B", "missing", _kind(b.children[name]))
        return self.out

    def attrs(self, a: dict, b: dict, path: str) -> None:
        for key in a:
            where = f"{path}@{key}"
            if key not in b:
                self.add(where, "only in A", _render(a[key]), "missing")
                continue
            va, vb = a[key], b[key]
            if _is_number(va) and _is_number(vb):
                self.data(np.asarray(va), np.asarray(vb), where, "elementwise")
            elif type(va) is not type(vb) and not (isinstance(va, str) and isinstance(vb, str)):
                self.add(where, "type", _render(va), _render(vb))
            elif va != vb:
                self.add(where, "value", _render(va), _render(vb))
        for key in b:
            if key not in a:
                self.add(f"{path}@{key}", "only in B", "missing", _render(b[key]))

    def array_meta(self, a: Array, b: Array, path: str) -> None:
        ua, ub = np.asarray(a.units, dtype=str), np.asarray(b.units, dtype=str)
        if ua.shape != ub.shape or not np.array_equal(ua, ub):
            self.add(f"{path}@units", "value", _render_units(a.units), _render_units(b.units))
        if a.description != b.description:
            self.add(f"{path}@description", "value", _render(a.description), _render(b.description))
        if a.labels != b.labels:
            self.add(f"{path}@labels", "value", _render(a.labels), _render(b.labels))

    def data(self, a: np.ndarray, b: np.ndarray, path: str, how: str) -> None:
        a, b = np.asarray(a), np.asarray(b)
        if a.shape != b.shape:
            self.add(path, "shape", f"shape {a.shape}", f"shape {b.shape}")
            return
        ka, kb = a.dtype.kind, b.dtype.kind
        numeric = "iufc"
        if ka in numeric and kb in numeric:
            if how == "as a set" and a.ndim >= 1:
                b = _pair_eigenvalues(a, b)[0]
            self.numbers(a, b, path, how)
        elif ka == kb and ka in "bU":
            bad = a != b
            if np.any(bad):
                idx = _first(bad)
                self.add(path, "value", _at(idx, a), _at(idx, b), count=int(np.sum(bad)), size=int(a.size))
        else:
            self.add(path, "type", f"{a.dtype} data", f"{b.dtype} data")

    def numbers(self, a: np.ndarray, b: np.ndarray, path: str, how: str) -> None:
        bad, absd, reld, excess = _compare(a, b, self.rtol, self.atol)
        if np.any(bad):
            idx = np.unravel_index(int(np.nanargmax(np.where(bad, excess, -1.0))), a.shape) if a.ndim else ()
            self.add(path, "value", _at(idx, a), _at(idx, b), max_abs=_max(absd), max_rel=_max(reld),
                     count=int(np.sum(bad)), size=int(a.size), compared=how)

    def eigen(self, la: Array, lb: Array, va: Array, vb: Array, path_l: str, path_v: str) -> None:
        """Eigenvalues as a set and their eigenvectors up to sign / by subspace."""
        L_a, L_b, V_a, V_b = (np.asarray(x.data) for x in (la, lb, va, vb))
        fits = (L_a.shape == L_b.shape and V_a.shape == V_b.shape and L_a.ndim >= 1 and V_a.ndim == L_a.ndim + 1
                and V_a.shape[:-2] == L_a.shape[:-1] and V_a.shape[-1] == L_a.shape[-1]
                and all(x.dtype.kind in "iufc" for x in (L_a, L_b, V_a, V_b)))
        if not fits:  # not an eigen-decomposition we understand: compare as plain data
            self.data(L_a, L_b, path_l, "as a set")
            self.data(V_a, V_b, path_v, "elementwise")
            return
        if np.array_equal(L_a, L_b, equal_nan=L_a.dtype.kind != "c") and np.array_equal(V_a, V_b):
            return  # identical: the subspace projection below would add rounding of its own
        L_b_paired, perm = _pair_eigenvalues(L_a, L_b)
        V_b_paired = np.take_along_axis(V_b, perm[..., None, :], axis=-1)
        self.numbers(L_a, L_b_paired, path_l, "as a set")
        aligned = _align_eigenvectors(L_a, L_b_paired, V_a, V_b_paired, self.rtol, self.atol)
        self.numbers(V_a, aligned, path_v, "up to sign")


# --- numerics --------------------------------------------------------------------------


def _compare(a: np.ndarray, b: np.ndarray, rtol: float, atol: float):
    """Entry-wise: outside the tolerances?, |a - b|, |a - b| / |b|, and |a - b| / (atol + rtol |b|)."""
    a = a.astype(np.result_type(a.dtype, np.float64))
    b = b.astype(np.result_type(b.dtype, np.float64))
    nan_a, nan_b = np.isnan(a), np.isnan(b)
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        equal = (a == b) | (nan_a & nan_b)
        absd = np.where(equal, 0.0, np.abs(a - b))
        absd = np.where(np.isnan(absd), np.inf, absd)  # NaN against a number, inf against -inf
        scale = np.abs(b)
        reld = np.where(absd == 0, 0.0, absd / scale)
        reld = np.where(np.isnan(reld), np.inf, reld)
        bad = ~equal & ~(absd <= atol + rtol * scale)
        excess = np.where(bad, absd / (atol + rtol * scale), 0.0)
        excess = np.where(np.isnan(excess), np.inf, excess)
    return bad, absd, reld, excess


def _pair_eigenvalues(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """B's values reordered along the last axis to pair each with its nearest in A (min total distance)."""
    from scipy.optimize import linear_sum_assignment

    n = a.shape[-1]
    flat_a, flat_b = a.reshape(-1, n), b.reshape(-1, n)
    perm = np.empty(flat_a.shape, dtype=np.intp)
    for k in range(flat_a.shape[0]):
        perm[k] = linear_sum_assignment(_pair_cost(flat_a[k], flat_b[k]))[1]
    perm = perm.reshape(a.shape)
    return np.take_along_axis(b, perm, axis=-1), perm


def _pair_cost(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = np.abs(a[:, None] - b[None, :]).astype(float)
    same = (a[:, None] == b[None, :]) | (np.isnan(a)[:, None] & np.isnan(b)[None, :])
    d = np.where(same, 0.0, d)
    # an unpairable entry (NaN, inf) costs more than any finite pairing, so it is paired last
    finite = d[np.isfinite(d)]
    big = 2.0 * (finite.max() if finite.size else 1.0) * len(a) + 1.0
    return np.where(np.isfinite(d), d, big)


def _align_eigenvectors(la: np.ndarray, lb: np.ndarray, va: np.ndarray, vb: np.ndarray,
                        rtol: float, atol: float) -> np.ndarray:
    """B's eigenvectors made comparable with A's, entry by entry.

    A column of a simple eigenvalue gets the sign (phase) that best matches A's column; the
    columns of a cluster of equal eigenvalues (equal within the tolerances in A or in B) are
    replaced by the projection of A's columns onto the subspace B's columns span.
    """
    n = la.shape[-1]
    m = va.shape[-2]
    flat_la, flat_lb = la.reshape(-1, n), lb.reshape(-1, n)
    flat_va, flat_vb = va.reshape(-1, m, n), vb.reshape(-1, m, n)
    dtype = np.result_type(va.dtype, vb.dtype, np.float64)
    out = np.array(flat_vb, dtype=dtype)
    for k in range(flat_la.shape[0]):
        for cluster in _clusters(flat_la[k], flat_lb[k], rtol, atol):
            A, B = flat_va[k][:, cluster].astype(dtype), flat_vb[k][:, cluster].astype(dtype)
            if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
                continue  # NaN vectors (a failed point of a sweep) compare entry by entry
            if len(cluster) == 1:
                c = np.vdot(B[:, 0], A[:, 0])
                out[k][:, cluster] = B * (c / abs(c) if abs(c) > 0 else 1.0)
            else:
                Q = _orthonormal_basis(B)
                out[k][:, cluster] = Q @ (Q.conj().T @ A)
    return out.reshape(vb.shape)


def _clusters(la: np.ndarray, lb: np.ndarray, rtol: float, atol: float) -> list[list[int]]:
    """Indices of eigenvalues grouped by near-equality (in A or in B), transitively."""
    n = len(la)
    parent = list(range(n))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for lam in (la, lb):
        close = np.isclose(lam[:, None], lam[None, :], rtol=rtol, atol=atol)
        for i in range(n):
            for j in range(i + 1, n):
                if close[i, j]:
                    parent[root(j)] = root(i)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(root(i), []).append(i)
    return list(groups.values())


def _orthonormal_basis(B: np.ndarray) -> np.ndarray:
    U, s, _ = np.linalg.svd(B, full_matrices=False)
    rank = int(np.sum(s > s[0] * max(B.shape) * np.finfo(float).eps)) if s.size and s[0] > 0 else 0
    return U[:, :max(rank, 1)]


# --- helpers ---------------------------------------------------------------------------


def _eigenvector_siblings(name: str) -> tuple[str, ...]:
    """The datasets that may hold the eigenvectors of eigenvalues ``name`` (column k belongs to
    eigenvalue k): ``eigenvectors``, or a modal analysis's ``mode_shapes``."""
    if name == "eigenvalues":
        return ("eigenvectors", "mode_shapes")
    if name.endswith("_eigenvalues"):
        return (name[: -len("eigenvalues")] + "eigenvectors",)
    return ()


def _is_eigenvalues(name: str) -> bool:
    return name == "eigenvalues" or name.endswith("_eigenvalues")


def _is_number(v) -> bool:
    return isinstance(v, (int, float, complex, np.number)) and not isinstance(v, (bool, np.bool_))


def _check_tolerances(rtol: float, atol: float) -> None:
    from graspcli.errors import SpecError

    for name, v in (("rtol", rtol), ("atol", atol)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
            raise SpecError(f"--{name} must be a finite number >= 0, got {v!r}")


def _kind(node) -> str:
    if isinstance(node, Group):
        return "group"
    return f"dataset {np.asarray(node.data).dtype} {np.asarray(node.data).shape}"


def _max(x: np.ndarray) -> float:
    return float(np.max(x)) if x.size else 0.0


def _first(mask: np.ndarray) -> tuple:
    return tuple(int(i) for i in np.argwhere(mask)[0]) if mask.ndim else ()


def _at(idx: tuple, x: np.ndarray) -> str:
    value = _render(x[idx].item() if isinstance(x[idx], np.generic) else x[idx])
    return f"[{', '.join(map(str, idx))}] {value}" if idx else value


def _render(v) -> str:
    if isinstance(v, np.ndarray):
        v = v.item() if v.ndim == 0 else v.tolist()
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, complex) or isinstance(v, np.complexfloating):
        return f"{_VALUE_FORMAT.format(v.real)}{v.imag:+.10g}j"
    if isinstance(v, (float, np.floating)):
        return _VALUE_FORMAT.format(v)
    text = repr(v)
    return text if len(text) <= 80 else text[:77] + "..."


def _render_units(u) -> str:
    if isinstance(u, str):
        return repr(u)
    return _render(np.asarray(u).tolist())

"""Benchmark: `graspcli batch` over N generated specs, every example spec with numbers varied.

Prints specs per second for `graspcli batch --jobs 1`, `--jobs 2` and through a local Dask
cluster (2 worker processes of 1 thread; the first batch on a fresh cluster pays the workers'
imports, so a second one is timed too), the same with `--per-spec`, the rate of running
`graspcli analyze -o` once per file (on a sample), the ratios, and the start-up time of
`graspcli --help`. Every command runs as a real process, timed from the outside (start-up,
summary and results.h5 included); the results of the batch runs are checked equal with
`graspcli diff`.

    python bench/batch.py [N]          (default 2000; needs dask[distributed] for the Dask line)
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE1 = (ROOT / "specs" / "example1.yaml").read_text()
ANALYZE_SAMPLE = 30  # `graspcli analyze` runs timed (the rate is per file, so a sample will do)


#: Fields scaled in each variant, by their own name: one factor per variant for all of them, so
#: forces stay balanced (every normal force alike) and springs stay springs.
SCALED = {"stiffness", "damping", "kappa_object", "kappa_finger", "normal_force", "mu", "rolling_resistance"}


def _scale(node, factor: float):
    if isinstance(node, dict):
        return {k: (_times(v, factor) if k in SCALED else _scale(v, factor)) for k, v in node.items()}
    if isinstance(node, list):
        return [_scale(v, factor) for v in node]
    return node


def _times(value, factor: float):
    if isinstance(value, bool):
        return value
    if isinstance(value, (int, float)):
        return value * factor
    if isinstance(value, list):
        return [_times(v, factor) for v in value]
    if isinstance(value, dict):
        return _scale(value, factor)
    return value  # a string with units ("20 deg"): kept as written


def variants(n: int) -> list[tuple[str, str]]:
    """n specs: every example spec in turn, its springs, dampers, curvatures, grip forces and
    friction scaled by a factor in [0.8, 1.2) (the same factor for all of them in one spec; the
    object's mass too where virtual springs carry it)."""
    import yaml

    examples = sorted((ROOT / "specs").glob("*.yaml"))
    docs = [(p.stem, yaml.safe_load(p.read_text())) for p in examples]
    out = []
    for k in range(n):
        stem, doc = docs[k % len(docs)]
        factor = 0.8 + 0.4 * ((k * 0.6180339887) % 1.0)
        varied = _scale(doc, factor)
        if "gravity_spring" in varied and isinstance(varied.get("object", {}).get("mass"), (int, float)):
            varied["object"]["mass"] *= factor  # weight scaled with the springs: still in equilibrium
        varied["name"] = f"{doc.get('name', stem)}-variant-{k}"
        out.append((f"{stem}-{k:05d}.yaml", yaml.safe_dump(varied, sort_keys=False, allow_unicode=True)))
    return out


def stage_profile(texts: list[tuple[str, str]]) -> dict[str, float]:
    """Seconds per spec of each stage a worker goes through, in this process (one core): each
    spec read, validated and built, then chunks of ``MAX_CHUNK`` specs (in the batch's order)
    analyzed together as the workers do (:func:`graspcli.pipeline.analyze_many`)."""
    sys.path.insert(0, str(ROOT))
    from graspcli import pipeline
    from graspcli.batch import MAX_CHUNK, summary_rows
    from graspcli.io import batchfile
    from graspcli.spec.build import Builder
    from graspcli.spec.load import parse_yaml
    from graspcli.spec.schema import validate_document

    texts = sorted(texts)  # the batch's discovery order: specs of one kind side by side
    stages = dict.fromkeys(["YAML with positions", "schema", "model", "analyzers (stacked by chunk)",
                            "provenance + summary row", "stacking", "results.h5 (write)"], 0.0)
    named = []
    for k in range(2):  # the first pass pays the imports and the schema compilation
        stages = dict.fromkeys(stages, 0.0)
        named = []
        for c in range(0, len(texts), MAX_CHUNK):
            specs = []
            for name, text in texts[c:c + MAX_CHUNK]:
                t0 = time.perf_counter()
                doc = parse_yaml(text, name)
                t1 = time.perf_counter()
                validate_document(doc, name)
                t2 = time.perf_counter()
                specs.append(Builder(doc, name).spec(text))
                t3 = time.perf_counter()
                for stage, dt in zip(stages, (t1 - t0, t2 - t1, t3 - t2)):
                    stages[stage] += dt
            t3 = time.perf_counter()
            roots = pipeline.analyze_many(specs)
            t4 = time.perf_counter()
            for spec, root in zip(specs, roots):
                root.children["provenance"] = pipeline.provenance(spec, ["bench"])
                summary_rows(root)
                named.append((spec.source, root))
            t5 = time.perf_counter()
            stages["analyzers (stacked by chunk)"] += t4 - t3
            stages["provenance + summary row"] += t5 - t4
    t0 = time.perf_counter()
    stacks = batchfile.stacks_of(named)
    t1 = time.perf_counter()
    batchfile.batch_image([], stacks, {})
    t2 = time.perf_counter()
    stages["stacking"] += t1 - t0
    stages["results.h5 (write)"] += t2 - t1
    # the file's cost is mostly per structure (one HDF5 object per array): say how many there were
    stages[f"results.h5 (write; {len(stacks)} structures)"] = stages.pop("results.h5 (write)")
    return {stage: total / len(texts) for stage, total in stages.items()}


def timed(cmd: list[str], env: dict) -> float:
    start = time.perf_counter()
    proc = subprocess.run(cmd, env=env, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    elapsed = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    return elapsed


def main(n: int = 200) -> None:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    # as an installed graspcli runs: with its compiled modules cached, not recompiled per process
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    graspcli = [sys.executable, "-m", "graspcli"]
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        specs = tmp / "specs"
        specs.mkdir()
        import shutil

        shutil.copytree(ROOT / "specs" / "hands", specs / "hands")  # the URDF specs' hands
        for name, text in variants(n):
            (specs / name).write_text(text)
        print(f"{n} specs: the {len(list((ROOT / 'specs').glob('*.yaml')))} example specs with numbers varied, "
              f"{os.cpu_count()} cores")

        help_times = [timed([*graspcli, "--help"], env) for _ in range(7)]
        print(f"graspcli --help start-up          {statistics.median(help_times) * 1e3:7.0f} ms (median of 7)")

        rates = {}
        for jobs in (1, 2):
            t = timed([*graspcli, "batch", str(specs), "-o", str(tmp / f"jobs{jobs}"), "--jobs", str(jobs)], env)
            rates[f"jobs {jobs}"] = n / t
            print(f"graspcli batch --jobs {jobs}           {n / t:7.1f} specs/s  ({t:.2f} s, start-up included)")
        t = timed([*graspcli, "batch", str(specs), "-o", str(tmp / "per-spec"), "--jobs", "2", "--per-spec"], env)
        rates["per-spec"] = n / t
        print(f"graspcli batch --jobs 2 --per-spec {n / t:7.1f} specs/s  ({t:.2f} s)")
        statuses = subprocess.run([*graspcli, "report", str(tmp / "jobs1" / "results.h5"), "--format", "json"],
                                  env=env, cwd=ROOT, capture_output=True, text=True).stdout
        import json

        counts = {k: v for k, v in json.loads(statuses)["attrs"].items() if k in ("ok", "invalid", "numerical", "error")}
        print(f"  statuses: {counts}")

        try:
            from distributed import LocalCluster
        except ImportError:
            print("graspcli batch --scheduler         skipped: pip install 'graspcli[distributed]'")
        else:
            # the scheduler (in this process) and the workers unpickle graspcli's tasks: they
            # import graspcli from this tree
            sys.path.insert(0, str(ROOT))
            os.environ["PYTHONPATH"] = env["PYTHONPATH"]
            with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                              host="127.0.0.1") as cluster:
                for run in ("cold", "warm"):
                    t = timed([*graspcli, "batch", str(specs), "-o", str(tmp / f"dask-{run}"), "--scheduler",
                               cluster.scheduler_address], env)
                    rates[f"dask {run}"] = n / t
                    print(f"graspcli batch --scheduler ({run})  {n / t:7.1f} specs/s  ({t:.2f} s; local cluster, "
                          f"2 workers x 1 thread)")

        files = sorted(p for p in specs.iterdir() if p.suffix == ".yaml")
        sample = files[::max(1, len(files) // ANALYZE_SAMPLE)][:ANALYZE_SAMPLE]  # every kind of spec
        (tmp / "single").mkdir()
        t = sum(timed([*graspcli, "analyze", str(p), "-o", str(tmp / "single" / f"{p.stem}.h5")], env) for p in sample)
        per_file = len(sample) / t
        print(f"graspcli analyze -o, once per file {per_file:7.1f} specs/s  ({t / len(sample) * 1e3:.0f} ms a file, "
              f"{len(sample)} files)")
        for name, rate in rates.items():
            print(f"  batch {name:<10} / analyze per file: {rate / per_file:5.1f}x")

        sample = [(str(specs / name), text) for name, text in variants(min(n, 440))]
        profile = stage_profile(sample)
        total = sum(profile.values())
        print(f"where a spec's time goes (one process, {len(sample)} of the specs; ms per spec):")
        for stage, seconds in profile.items():
            print(f"  {stage:<38} {seconds * 1e3:7.2f}  {seconds / total:5.1%}")
        print(f"  {'total':<38} {total * 1e3:7.2f}  -> at most {2 / total:.0f} specs/s on 2 cores; 500 specs/s needs "
              f"{2 / 500 * 1e3:.1f} ms a spec a core ({total / (2 / 500):.1f}x less)")
        print("  per spec: YAML, schema and model (each file is read and built on its own); per chunk: the analyzers "
              "(one stack per structure and analyzer); per structure: results.h5 (one HDF5 object per array and "
              "attribute, so its share falls as a batch grows)")

        for other in ["jobs2", "dask-warm", "per-spec"]:
            if (tmp / other).exists():
                proc = subprocess.run([*graspcli, "diff", str(tmp / other), str(tmp / "jobs1"), "--format", "json"],
                                      env=env, cwd=ROOT, capture_output=True, text=True)
                found = json.loads(proc.stdout)
                differences = [(d["file"], d["path"]) for d in found["differences"]]
                # per-spec files: the summary's output column names them instead of results.h5 entries
                expected = [("summary.h5", "/summary/output")] if other == "per-spec" else []
                print(f"results of {other} == jobs1 ({found['files_compared']} compared"
                      f"{', summary output column aside' if expected else ''}): {differences == expected}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2000)

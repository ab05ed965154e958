"""Benchmark: `graspcli batch` over N generated specs of the Example 1 kind.

Prints specs per second for `graspcli batch --jobs 1`, `--jobs 2` and through a local Dask
cluster (2 worker processes of 1 thread; the first batch on a fresh cluster pays the workers'
imports, so a second one is timed too), the ratio against running `graspcli analyze -o` once
per file, and the start-up time of `graspcli --help`. Every command runs as a real process,
timed from the outside; the results of the three batch runs are checked equal with
`graspcli diff`.

    python bench/batch.py [N]          (default 200; needs dask[distributed] for the Dask line)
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


def variant(k: int) -> str:
    """Example 1 with curvatures, grip force and joint stiffness varied (both fingers alike)."""
    text = EXAMPLE1.replace("name: example-1", f"name: example-1-variant-{k}", 1)
    for old, new in [("kappa_object: 100", f"kappa_object: {60 + 10 * (k % 7)}"),
                     ("kappa_finger: 200", f"kappa_finger: {150 + 25 * (k % 5)}"),
                     ("normal_force: 10", f"normal_force: {5 + k % 11}"),
                     ("joint_defaults: {stiffness: 10}", f"joint_defaults: {{stiffness: {5 + 2.5 * (k % 4)}}}")]:
        assert text.count(old) == 2, old
        text = text.replace(old, new)
    return text


def timed(cmd: list[str], env: dict) -> float:
    start = time.perf_counter()
    proc = subprocess.run(cmd, env=env, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    elapsed = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    return elapsed


def main(n: int = 200) -> None:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    graspcli = [sys.executable, "-m", "graspcli"]
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        specs = tmp / "specs"
        specs.mkdir()
        for k in range(n):
            (specs / f"v{k:04d}.yaml").write_text(variant(k))
        print(f"{n} specs of the Example 1 kind (sliding + rolling each), {os.cpu_count()} cores")

        help_times = [timed([*graspcli, "--help"], env) for _ in range(7)]
        print(f"graspcli --help start-up          {statistics.median(help_times) * 1e3:7.0f} ms (median of 7)")

        rates = {}
        for jobs in (1, 2):
            t = timed([*graspcli, "batch", str(specs), "-o", str(tmp / f"jobs{jobs}"), "--jobs", str(jobs)], env)
            rates[f"jobs {jobs}"] = n / t
            print(f"graspcli batch --jobs {jobs}           {n / t:7.1f} specs/s  ({t:.2f} s, start-up included)")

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

        sample = sorted(specs.iterdir())[:min(ANALYZE_SAMPLE, n)]
        (tmp / "single").mkdir()
        t = sum(timed([*graspcli, "analyze", str(p), "-o", str(tmp / "single" / f"{p.stem}.h5")], env) for p in sample)
        per_file = len(sample) / t
        print(f"graspcli analyze -o, once per file {per_file:7.1f} specs/s  ({t / len(sample) * 1e3:.0f} ms a file, "
              f"{len(sample)} files)")
        for name, rate in rates.items():
            print(f"  batch {name:<10} / analyze per file: {rate / per_file:5.1f}x")

        for other in ["jobs2", "dask-warm"]:
            if (tmp / other).exists():
                same = subprocess.run([*graspcli, "diff", str(tmp / other), str(tmp / "jobs1")], env=env, cwd=ROOT,
                                      stdout=subprocess.DEVNULL).returncode == 0
                print(f"results of {other} == jobs1: {same}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)

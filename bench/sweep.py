"""Benchmark: a 10⁵-point sweep over Example 1's curvatures, sliding and rolling.

Prints the time, the points per second, and the ratio against evaluating the same kind of
points one at a time through the single-spec path (load the spec variant, analyze it).

    python bench/sweep.py [N_POINTS]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from graspcli.pipeline import analyze  # noqa: E402
from graspcli.spec import load_spec  # noqa: E402
from graspcli.sweep import make_axis, run_sweep  # noqa: E402


def main(n_points: int = 100_000) -> None:
    spec = load_spec(str(ROOT / "specs" / "example1.yaml"))
    data = yaml.safe_load(spec.text)
    side = int(round(np.sqrt(n_points)))
    axes = [make_axis(data, f"fingers[*].contact.kappa_object=-150:300:{side}", "range"),
            make_axis(data, f"fingers[*].contact.kappa_finger=1:400:{side}", "range")]
    n = side * side
    print(f"grid {side} x {side} = {n} points over (kappa_object, kappa_finger)")
    for name in ("sliding", "rolling"):
        t = time.perf_counter()
        run_sweep(spec, axes, (name,), locate_boundary=False)
        grid = time.perf_counter() - t
        t = time.perf_counter()
        m = 100
        for kf in np.linspace(1, 400, m):
            analyze(load_spec("v.yaml", text=spec.text.replace("kappa_finger: 200", f"kappa_finger: {float(kf)!r}")), (name,))
        single = (time.perf_counter() - t) / m
        t = time.perf_counter()
        run_sweep(spec, axes, (name,), locate_boundary=True)
        with_boundary = time.perf_counter() - t
        print(f"{name:8s} grid {grid:7.3f} s  {n / grid:11.0f} points/s   single-spec path {single * 1e3:6.2f} ms/point "
              f"→ {single * n / grid:6.0f}× faster as a sweep;  with boundary bisection {with_boundary:6.2f} s")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)

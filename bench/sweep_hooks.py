"""Benchmark: the vectorized sweep hooks of gravity-spring, contact-dynamics, closure and modal.

Each case sweeps N points (default 10⁵) of one example spec over leaves the hook stacks and
prints the time and points per second of ``graspcli.sweep.evaluate`` (the hook path; the
script says so if a case fell back to point by point).

    python bench/sweep_hooks.py [N_POINTS]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from graspcli import sweep  # noqa: E402
from graspcli.spec import load_spec  # noqa: E402

CASES = [
    # spec, analyzer, two swept fields (start:stop each)
    ("gravity_spring_cone.yaml", "gravity-spring",
     ("gravity_spring.fingers[0].stiffness[0]=400:1200", "gravity_spring.cog.beta=0:3.1")),
    ("gravity_spring_always_stable.yaml", "gravity-spring",
     ("gravity_spring.fingers[*].stiffness[0]=300:900", "gravity_spring.cog.point[2]=0.01:0.1")),
    ("contact_dynamics_example5_ellipsoid.yaml", "contact-dynamics",
     ("contact_dynamics.contacts[*].normal_force=1:10", "contact_dynamics.contacts[0].rolling_resistance=0:0.01")),
    ("closure_three_finger_frictional.yaml", "closure",
     ("contacts.mu=0:1.5", "contacts.points[1].position[0]=-0.01:0.01")),
    ("modal_three_finger_cylinder.yaml", "modal",
     ("modal.contacts[*].finger.joint_defaults.stiffness=1:20", "object.mass=0.1:1")),
]


def main(n_points: int = 100_000) -> None:
    side = int(round(np.sqrt(n_points)))
    for name, analyzer, fields in CASES:
        spec = load_spec(str(ROOT / "specs" / name))
        doc = sweep.parse_yaml(spec.text, spec.source)
        axes = sweep.make_axes(spec, tuple(f"{f}:{side}" for f in fields))
        grid = np.stack(np.meshgrid(*[a.values for a in axes], indexing="ij"), axis=-1).reshape(-1, len(axes))
        best = np.inf
        for _ in range(2):
            t = time.perf_counter()
            figs, vectorized = sweep.evaluate(spec, doc, analyzer, axes, grid)
            best = min(best, time.perf_counter() - t)
        kinds = {str(v): int(np.sum(figs.verdict == v)) for v in np.unique(figs.verdict)}
        print(f"{analyzer:16s} {name:42s} {len(grid):7d} points {best:7.3f} s {len(grid) / best:10.0f} points/s"
              f"{'' if vectorized else '  (point by point!)'}  {kinds}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)

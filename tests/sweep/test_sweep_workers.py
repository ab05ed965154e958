"""`graspcli sweep --jobs N` worker processes: none outlives a sweep killed outright."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from proc_helpers import children, linux_only, running

ROOT = Path(__file__).resolve().parents[2]


@linux_only
def test_point_by_point_workers_exit_by_themselves_when_the_sweep_is_killed():
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    # a finger base position is geometry: evaluated point by point, in the worker processes
    proc = subprocess.Popen([sys.executable, "-m", "graspcli", "sweep", str(ROOT / "specs" / "example1.yaml"),
                             "--vary", "fingers[0].base[0].tx=0.024:0.026:4000", "--jobs", "2", "--no-boundary",
                             "--analyzer", "rolling"], cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 90
        while len(workers) < 2 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.1)
            workers = [w for w in children(proc.pid) if running(w)]
        assert len(workers) >= 2, f"no worker processes seen (sweep exit {proc.poll()})"
        time.sleep(0.5)  # the workers are computing
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        deadline = time.monotonic() + 3.0
        while any(running(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        left = [w for w in workers if running(w)]
        assert left == [], f"workers {left} outlived the sweep by 3 s"
    finally:
        for w in workers:
            if running(w):
                os.kill(w, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
            proc.wait()

"""Start-up benchmark: wall time of short graspcli commands, each as its own process.

Prints, for every command, the minimum over N runs (the minimum is the figure least disturbed
by other load on the machine) and the median, and the targets of issue 12: ``--help`` under
100 ms and ``analyze specs/example1.yaml`` under 250 ms. The interpreter's own start-up
(``python -c pass``, site and the installed packages' path hooks included) is printed first as
the floor no command can go below. Run from the repository with graspcli installed:

    python bench/startup.py [-n 15]

What a command imports is seen with ``python -X importtime -m graspcli COMMAND ...``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = "specs/example1.yaml"

#: command → target wall time in seconds (None: no target, printed for reference)
COMMANDS = {
    ("--help",): 0.100,
    ("--version",): None,
    ("analyze", EXAMPLE): 0.250,
    ("validate", EXAMPLE): None,
}


def graspcli_command() -> list[str]:
    """The ``graspcli`` script next to this interpreter, else ``python -m graspcli``."""
    script = Path(sys.executable).parent / "graspcli"
    if script.exists():
        return [str(script)]
    found = shutil.which("graspcli")
    return [found] if found else [sys.executable, "-m", "graspcli"]


def wall_times(argv: list[str], runs: int) -> list[float]:
    """Wall time of ``argv`` run ``runs`` times (after one untimed run that warms the file cache);
    a failing command stops the benchmark, as its time would mean nothing."""
    env = {**os.environ, "COLUMNS": "100"}
    out = []
    for k in range(runs + 1):
        t0 = time.perf_counter()
        done = subprocess.run(argv, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        elapsed = time.perf_counter() - t0
        if done.returncode != 0:
            raise SystemExit(f"{' '.join(argv)} exited {done.returncode}: {done.stderr.decode()[-500:]}")
        if k:
            out.append(elapsed)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("-n", "--runs", type=int, default=15, help="runs per command (default 15)")
    args = ap.parse_args()
    base = graspcli_command()
    try:
        load = "load average %.2f %.2f %.2f" % os.getloadavg()
    except OSError:
        load = "load average unknown"
    print(f"wall time of one process, min and median of {args.runs} runs ({os.cpu_count()} cores, {load})")
    print(f"{'command':<44} {'min ms':>8} {'median ms':>10} {'target ms':>10}  ")
    rows = [(["python", "-c", "pass"], [sys.executable, "-c", "pass"], None)]
    rows += [(["graspcli", *cmd], base + list(cmd), target) for cmd, target in COMMANDS.items()]
    missed = 0
    for shown, argv, target in rows:
        t = wall_times(argv, args.runs)
        best, median = min(t), statistics.median(t)
        verdict = ""
        if target is not None:
            ok = best < target
            missed += not ok
            verdict = "met" if ok else "MISSED"
        tgt = f"< {target * 1e3:.0f}" if target is not None else "–"
        print(f"{' '.join(shown):<44} {best * 1e3:8.1f} {median * 1e3:10.1f} {tgt:>10}  {verdict}")
    if missed:
        print(f"{missed} target(s) missed (a loaded machine inflates every figure; compare with python -c pass)")


if __name__ == "__main__":
    main()

"""Start-up benchmark: wall time of short graspcli commands, each as its own process.

Prints, for every command, the minimum over N runs (the minimum is the figure least disturbed
by other load on the machine) and the median, and the targets of issue 12: ``--help`` under
100 ms and ``analyze specs/example1.yaml`` under 250 ms. The interpreter's own start-up
(``python -c pass``, site and the installed packages' path hooks included) is printed first as
the floor no command can go below. Run from the repository with graspcli installed:

    python bench/startup.py [-n 15]

What a command imports is seen with ``python -X importtime -m graspcli COMMAND ...``.

The commands run with Python's bytecode caches, as an installed graspcli does:
``PYTHONDONTWRITEBYTECODE`` is dropped from their environment (the untimed first run of each
writes the caches), else every run would compile graspcli's sources again (~100 ms). The CPU
time (user + system) of each process is printed as well: on a machine shared with other work
it moves less than the wall time. ``--module`` runs ``python -m graspcli`` instead of the
``graspcli`` script (to time another checkout: ``PYTHONPATH=../other python bench/startup.py --module``).

``--against DIR`` times the checkout in DIR as well (on ``PYTHONPATH``, ahead of the installed
graspcli), run by run in turn with this one, so that both see the same load: the fair
before/after on a machine that other work shares (``git worktree add /tmp/before HEAD~3``).
"""

from __future__ import annotations

import argparse
import os
import resource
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
    ("analyze", EXAMPLE, "--format", "json"): None,
}


def graspcli_command() -> list[str]:
    """The ``graspcli`` script next to this interpreter, else ``python -m graspcli``."""
    script = Path(sys.executable).parent / "graspcli"
    if script.exists():
        return [str(script)]
    found = shutil.which("graspcli")
    return [found] if found else [sys.executable, "-m", "graspcli"]


def times(argv: list[str], runs: int, paths: tuple[str | None, ...] = (None,)) -> list[tuple[list[float], list[float]]]:
    """Wall and CPU times of ``argv`` run ``runs`` times (after one untimed run that warms the
    file and bytecode caches) for each entry of ``paths`` (a checkout put on PYTHONPATH, or None:
    the environment as it is), the entries in turn run by run; a failing command stops the
    benchmark, as its time would mean nothing."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["COLUMNS"] = "100"
    envs = [env if path is None else {**env, "PYTHONPATH": os.pathsep.join([path, *env.get("PYTHONPATH", "").split(
        os.pathsep)]).rstrip(os.pathsep)} for path in paths]
    # each checkout runs in its own folder: `python -m` puts the working folder ahead of PYTHONPATH
    cwds = [ROOT if path is None else Path(path) for path in paths]
    out = [([], []) for _ in paths]
    for k in range(runs + 1):
        for (wall, cpu), run_env, cwd in zip(out, envs, cwds):
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            done = subprocess.run(argv, cwd=cwd, env=run_env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            elapsed = time.perf_counter() - t0
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            if done.returncode != 0:
                raise SystemExit(f"{' '.join(argv)} exited {done.returncode}: {done.stderr.decode()[-500:]}")
            if k:
                wall.append(elapsed)
                cpu.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("-n", "--runs", type=int, default=15, help="runs per command (default 15)")
    ap.add_argument("--module", action="store_true", help="run python -m graspcli, not the graspcli script")
    ap.add_argument("--against", metavar="DIR", help="also time the checkout in DIR, in turn with this one")
    args = ap.parse_args()
    paths = (None,) if args.against is None else (str(ROOT), str(Path(args.against).resolve()))
    base = [sys.executable, "-m", "graspcli"] if args.module else graspcli_command()
    try:
        load = "load average %.2f %.2f %.2f" % os.getloadavg()
    except OSError:
        load = "load average unknown"
    print(f"one process per run, {args.runs} runs ({os.cpu_count()} cores, {load}); wall time min and median, "
          f"CPU time min")
    if args.against is not None:
        print(f"each line: this checkout ({ROOT}), then {paths[1]} (on PYTHONPATH), run by run in turn")
    print(f"{'command':<50} {'wall min ms':>11} {'median ms':>10} {'CPU min ms':>11} {'target ms':>10}")
    rows = [(["python", "-c", "pass"], [sys.executable, "-c", "pass"], None)]
    shown = "python -m graspcli" if args.module else "graspcli"
    rows += [([shown, *cmd], base + list(cmd), target) for cmd, target in COMMANDS.items()]
    missed = 0
    for name, argv, target in rows:
        for k, (t, cpu) in enumerate(times(argv, args.runs, paths if name[0] != "python" else (None,))):
            best, median = min(t), statistics.median(t)
            verdict = ""
            if target is not None:
                ok = best < target
                missed += not ok and k == 0
                verdict = "met" if ok else "MISSED"
            tgt = f"< {target * 1e3:.0f}" if target is not None else "–"
            label = " ".join(name) if k == 0 else "  " + Path(paths[k]).name
            print(f"{label:<50} {best * 1e3:11.1f} {median * 1e3:10.1f} {min(cpu) * 1e3:11.1f} {tgt:>10}  "
                  f"{verdict}", flush=True)
    if missed:
        print(f"{missed} target(s) missed (a loaded machine inflates every figure; compare with python -c pass)")


if __name__ == "__main__":
    main()

"""Helpers of the batch tests: Example 1 variants, bad specs, graspcli as a real process."""

from __future__ import annotations

import os
import queue
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE1 = (ROOT / "specs" / "example1.yaml").read_text()

from conftest import SINGULAR  # noqa: E402,F401  (re-exported for the batch tests)

# Invalid: the grip force is not a quantity.
INVALID = EXAMPLE1.replace("normal_force: 10", "normal_force: ten newton", 1)


def _replace_both(text: str, old: str, new: str) -> str:
    assert text.count(old) == 2, old  # once per finger: both fingers alike keep the grasp balanced
    return text.replace(old, new)


def example1_variant(k: int) -> str:
    """Example 1 with curvatures, grip force and joint stiffness varied by ``k`` (text substitution)."""
    text = EXAMPLE1.replace("name: example-1", f"name: example-1-variant-{k}", 1)
    text = _replace_both(text, "kappa_object: 100", f"kappa_object: {60 + 10 * (k % 7)}")
    text = _replace_both(text, "kappa_finger: 200", f"kappa_finger: {150 + 25 * (k % 5)}")
    text = _replace_both(text, "normal_force: 10", f"normal_force: {5 + k % 11}")
    text = _replace_both(text, "joint_defaults: {stiffness: 10}", f"joint_defaults: {{stiffness: {5 + 2.5 * (k % 4)}}}")
    return text


def write_variants(folder: Path, n: int, prefix: str = "v") -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for k in range(n):
        p = folder / f"{prefix}{k:03d}.yaml"
        p.write_text(example1_variant(k))
        paths.append(p)
    return paths


def process_env() -> dict:
    """Environment of a real graspcli / dask process: this source tree first on the path."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    env["PYTHONUNBUFFERED"] = "1"
    env.pop("GRASPCLI_DEBUG", None)
    return env


def graspcli_process(*args: str, **kwargs) -> subprocess.Popen:
    """``python -m graspcli ARGS`` as a real process, its output as text pipes."""
    return subprocess.Popen([sys.executable, "-m", "graspcli", *args], cwd=ROOT, env=process_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


class Lines:
    """Reads a text stream on a thread, so a test can wait for a line with a deadline."""

    def __init__(self, stream):
        self.lines: list[str] = []
        self._queue: queue.Queue = queue.Queue()
        self._thread = threading.Thread(target=self._read, args=(stream,), daemon=True)
        self._thread.start()

    def _read(self, stream) -> None:
        for line in stream:
            self._queue.put(line)
        self._queue.put(None)

    def wait_for(self, predicate, timeout: float) -> bool:
        """Read until ``predicate(all lines so far)`` holds (True) or the stream ends / time runs out."""
        deadline = time.monotonic() + timeout
        while not predicate(self.lines):
            try:
                line = self._queue.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                return False
            if line is None:
                self._queue.put(None)
                return predicate(self.lines)
            self.lines.append(line)
        return True

    def rest(self, timeout: float = 30) -> list[str]:
        """Every line until the stream ends."""
        self.wait_for(lambda _: False, timeout)
        return self.lines


def ok_lines(lines: list[str]) -> int:
    return sum("] ok " in line for line in lines)


def batch_results(outdir: Path) -> dict:
    """The result trees in OUTDIR/results.h5 by the per-spec file each stands for ("v000.h5")."""
    from graspcli.io.batchfile import BatchFile

    bf = BatchFile(Path(outdir) / "results.h5")
    return {e.output: bf.tree(e) for e in bf.entries if e.status == "ok"}

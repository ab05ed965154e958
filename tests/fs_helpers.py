"""File-system conditions for the robustness tests: a small real tmpfs (a disk that fills up)
and graspcli run without the privilege that lets root read and write every file."""

from __future__ import annotations

import contextlib
import ctypes
import os
import subprocess
import sys
from pathlib import Path
from typing import Iterator

import pytest

ROOT = Path(__file__).resolve().parents[1]

_PR_CAPBSET_DROP = 24
_CAP_DAC_OVERRIDE, _CAP_DAC_READ_SEARCH = 1, 2


@contextlib.contextmanager
def small_tmpfs(where: Path, size: str) -> Iterator[Path]:
    """A tmpfs of ``size`` mounted at ``where`` (needs root; the test is skipped otherwise)."""
    where.mkdir(parents=True, exist_ok=True)
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)],
                             capture_output=True, text=True)
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs to fill up ({mounted.stderr.strip() or 'not root'})")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], capture_output=True)


def fill(folder: Path, leave: int = 0) -> Path:
    """Fill the file system of ``folder`` with one file, then free ``leave`` bytes of it."""
    path = folder / "filler"
    with open(path, "wb", buffering=0) as fh:
        block = b"\0" * 4096
        try:
            while fh.write(block):
                pass
        except OSError:
            pass
    if leave:
        size = path.stat().st_size
        os.truncate(path, max(0, size - leave))
    return path


def _drop_file_privileges() -> None:
    # root keeps its uid but loses the capabilities that bypass file permissions: after the
    # exec, mode bits apply to it as to anyone (its inheritable set must be empty, see probe)
    libc = ctypes.CDLL(None, use_errno=True)
    for cap in (_CAP_DAC_OVERRIDE, _CAP_DAC_READ_SEARCH):
        if libc.prctl(_PR_CAPBSET_DROP, cap, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP)")


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    env.pop("GRASPCLI_DEBUG", None)
    return env


def as_unprivileged(args: list[str], timeout: float = 120) -> subprocess.CompletedProcess:
    """``python -m graspcli ARGS`` as a real process for which file permissions hold (root
    drops CAP_DAC_OVERRIDE and CAP_DAC_READ_SEARCH); skips the test when that cannot be had."""
    preexec = _drop_file_privileges if os.geteuid() == 0 else None
    probe = Path(os.environ.get("TMPDIR", "/tmp")) / f".graspcli-probe-{os.getpid()}"
    probe.write_text("x")
    probe.chmod(0)
    try:
        seen = subprocess.run([sys.executable, "-c", f"open({str(probe)!r}).read()"], preexec_fn=preexec,
                              capture_output=True, text=True)
    except (OSError, subprocess.SubprocessError) as exc:
        pytest.skip(f"cannot drop file privileges: {exc}")
    finally:
        probe.unlink()
    if seen.returncode == 0:
        pytest.skip("file permissions do not apply to this user (root with its capabilities)")
    return subprocess.run([sys.executable, "-m", "graspcli", *args], cwd=ROOT, env=_env(), preexec_fn=preexec,
                          capture_output=True, text=True, timeout=timeout)

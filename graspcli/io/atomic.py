"""Atomic file replacement: a path holds its old content or the whole new one, never a part.

Every output graspcli writes (result files, batch outputs, figures) goes through
:func:`replacing`: the new content is built under a temporary name in the target's folder,
flushed to disk, given the mode a plain ``open()`` would give it, and renamed onto the target;
on any exception — Ctrl-C included — the temporary file is removed and the target untouched.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import Iterator

@contextlib.contextmanager
def replacing(path: str | Path, suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path to write; on a clean exit it replaces ``path`` atomically."""
    path = Path(path)
    fd, name = tempfile.mkstemp(dir=path.parent, prefix="." + path.name + ".", suffix=suffix)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        with open(tmp, "r+b") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp creates 0600
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
    _fsync_dir(path.parent)


def write_bytes(path: str | Path, data: bytes) -> None:
    """Replace ``path`` with ``data`` atomically."""
    with replacing(path) as tmp:
        tmp.write_bytes(data)


def _umask() -> int:
    umask = os.umask(0)  # the umask can only be read by setting it; restored at once
    os.umask(umask)
    return umask


def _fsync_dir(folder: Path) -> None:
    # makes the rename itself durable; not possible (nor needed) on every platform
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)

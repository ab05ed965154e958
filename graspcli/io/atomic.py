"""Atomic file replacement: a path holds its old content or the whole new one, never a part.

Every output graspcli writes (result files, batch outputs, figures) goes through
:func:`replacing` (or :func:`replacing_all` for files that must change together): the new
content is built under a temporary name in the target's folder, flushed to disk, given the
mode a plain ``open()`` would give it, and renamed onto the target; on any exception — Ctrl-C
included — the temporary file is removed and the target untouched.

A process killed outright (SIGKILL, a power cut) cannot remove its temporary file. The name
says whose it is — ``.NAME.PID@HOST.XXXXXXXX.tmp`` (HOST an 8-digit hash of the host name) — so
the first write of a later run into the same folder removes the ones left behind: those of
this host whose process is gone, and those of any host untouched for :data:`STALE_AFTER_S`.
A temporary file of a run still writing is never removed.

Errors: h5py reports a failed write (a full disk) as an OSError or RuntimeError whose text
holds the errno; :func:`replacing` re-raises it as an OSError with that errno, its standard
message and the target's path, so callers can say "no space left on device" and name the file.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import platform
import re
import tempfile
import time
from pathlib import Path
from typing import Iterator, Sequence

#: A temporary file of another host is removed once untouched this long (seconds).
STALE_AFTER_S = 3600.0

_HOST = hashlib.sha1(platform.node().encode("utf-8", "replace")).hexdigest()[:8]
_TEMP = re.compile(r"^\..+\.(?P<pid>\d+)@(?P<host>[0-9a-f]{8})\.[a-z0-9_]{8}(\.[^.]*)?$")
_ERRNO = re.compile(r"errno = (\d+)")
_cleaned: set[str] = set()


@contextlib.contextmanager
def replacing(path: str | Path, suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path to write; on a clean exit it replaces ``path`` atomically."""
    with replacing_all([path], suffix) as (tmp,):
        yield tmp


@contextlib.contextmanager
def replacing_all(paths: Sequence[str | Path], suffix: str = ".tmp") -> Iterator[list[Path]]:
    """Yield a temporary path per target; on a clean exit all are flushed to disk first and
    then renamed onto their targets, so the targets change together (one rename apart), and
    on an error none of them changes."""
    paths = [Path(p) for p in paths]
    tmps: list[Path] = []
    target = paths[0] if len(paths) == 1 else paths[0].parent  # what an error names
    try:
        for path in paths:
            remove_stale_temporaries(path.parent)
            fd, name = tempfile.mkstemp(dir=path.parent, prefix=temporary_prefix(path.name), suffix=suffix)
            os.close(fd)
            tmps.append(Path(name))
        yield tmps
        for tmp in tmps:
            with open(tmp, "r+b") as fh:
                os.fsync(fh.fileno())
            os.chmod(tmp, 0o666 & ~_umask())  # mkstemp creates 0600
        for tmp, path in zip(tmps, paths):
            os.replace(tmp, path)
    except BaseException as exc:
        for tmp in tmps:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
        failed = os_error(exc, target)
        if failed is not None and failed is not exc:
            raise failed from exc
        raise
    for folder in {p.parent for p in paths}:
        _fsync_dir(folder)


def temporary_prefix(name: str) -> str:
    """The start of a temporary file's name for target ``name``: ``.NAME.PID@HOST.`` (the name
    cut so that the whole stays within the 255 bytes of a file name)."""
    return f".{name[:180]}.{os.getpid()}@{_HOST}."


def write_bytes(path: str | Path, data: bytes) -> None:
    """Replace ``path`` with ``data`` atomically."""
    with replacing(path) as tmp:
        tmp.write_bytes(data)


def os_error(exc: BaseException, path: str | Path) -> OSError | None:
    """``exc`` as an OSError with an errno (h5py's errors carry it in their text), or None."""
    if isinstance(exc, OSError) and exc.errno is not None and exc.strerror and "errno =" not in exc.strerror:
        return exc
    if isinstance(exc, (OSError, RuntimeError)):
        found = _ERRNO.search(str(exc))
        code = int(found.group(1)) if found else (exc.errno if isinstance(exc, OSError) else None)
        if code:
            return OSError(code, os.strerror(code), str(path))
    return None


def remove_stale_temporaries(folder: str | Path, *, force: bool = False) -> list[Path]:
    """Remove the temporary files killed writers left in ``folder`` (once per process and
    folder unless ``force``); returns what was removed. Errors are ignored: cleaning up is a
    courtesy, never a reason to fail a write."""
    key = os.path.abspath(folder)
    if key in _cleaned and not force:
        return []
    _cleaned.add(key)
    removed = []
    try:
        names = os.listdir(folder)
    except OSError:
        return []
    now = time.time()
    for name in names:
        m = _TEMP.match(name)
        if m is None:
            continue
        path = Path(folder) / name
        try:
            age = now - path.lstat().st_mtime
        except OSError:
            continue
        mine = m.group("host") == _HOST
        if (mine and not _alive(int(m.group("pid")))) or age > STALE_AFTER_S:
            with contextlib.suppress(OSError):
                path.unlink()
                removed.append(path)
    return removed


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):
        return True  # another user's process (or not ours to judge): keep its file
    return True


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

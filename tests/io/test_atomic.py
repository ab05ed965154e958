"""Atomic replacement: files that change together, errno recovered from h5py's text, and the
temporaries of killed writers removed by the next writer (never a live one's)."""

from __future__ import annotations

import errno
import os
import subprocess
import sys
import time

import pytest

from graspcli import errors
from graspcli.io import atomic


def dead_pid() -> int:
    done = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    return int(done.stdout)


def test_replacing_all_renames_every_target_only_when_all_were_written(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.h5"
    a.write_text("old a")
    b.write_text("old b")
    with pytest.raises(OSError):
        with atomic.replacing_all([a, b]) as (ta, tb):
            ta.write_text("new a")
            raise OSError(errno.ENOSPC, "No space left on device")
    assert (a.read_text(), b.read_text()) == ("old a", "old b")
    with atomic.replacing_all([a, b]) as (ta, tb):
        ta.write_text("new a")
        tb.write_text("new b")
    assert (a.read_text(), b.read_text()) == ("new a", "new b")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.h5"]


def test_an_h5py_failure_becomes_an_oserror_with_its_errno_and_the_target(tmp_path):
    text = ("Disable slist on flush dest failure failed (file write failed: time = now, filename = 'x', "
            "file descriptor = 3, errno = 28, error message = 'No space left on device', buf = 0x1)")
    with pytest.raises(OSError) as info:
        with atomic.replacing(tmp_path / "r.h5"):
            raise RuntimeError(text)
    assert info.value.errno == errno.ENOSPC and info.value.filename == str(tmp_path / "r.h5")
    assert errors.describe_os_error(info.value) == "no space left on device"
    assert list(tmp_path.iterdir()) == []
    assert atomic.os_error(ValueError("errno = 28"), "x") is None


def test_stale_temporaries_of_dead_writers_and_old_ones_of_other_hosts_are_removed(tmp_path):
    host = atomic._HOST
    names = {
        "dead": f".r.h5.{dead_pid()}@{host}.abcdefgh.tmp",
        "live": f".r.h5.{os.getpid()}@{host}.abcdefgh.tmp",
        "young elsewhere": f".r.h5.{dead_pid()}@00000000.abcdefgh.tmp",
        "old elsewhere": f".r.h5.{dead_pid()}@00000000.ijklmnop.tmp",
        "figure": f".f.png.{dead_pid()}@{host}.abcdefgh.png",
        "not ours": ".r.h5.abcdefgh.tmp",
        "a result": "r.h5",
    }
    for name in names.values():
        (tmp_path / name).write_text("x")
    old = time.time() - atomic.STALE_AFTER_S - 60
    os.utime(tmp_path / names["old elsewhere"], (old, old))
    removed = atomic.remove_stale_temporaries(tmp_path, force=True)
    assert sorted(p.name for p in removed) == sorted([names["dead"], names["old elsewhere"], names["figure"]])
    left = {p.name for p in tmp_path.iterdir()}
    assert left == {names[k] for k in ("live", "young elsewhere", "not ours", "a result")}


def test_a_temporary_is_named_by_its_writer(tmp_path):
    with atomic.replacing(tmp_path / "r.h5") as tmp:
        assert tmp.name.startswith(f".r.h5.{os.getpid()}@{atomic._HOST}.") and tmp.name.endswith(".tmp")
        assert atomic._TEMP.match(tmp.name)

"""Processes seen through /proc: the children of a process and whether one still runs, for the
tests that kill a coordinator outright and check its workers end by themselves."""

from __future__ import annotations

import os

import pytest

linux_only = pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="reads /proc to find the workers")


def children(pid: int) -> list[int]:
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as fh:
                    fields = fh.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(entry))
    return out


def running(pid: int) -> bool:
    """Alive and not a zombie (an orphan's zombie waits for whoever adopted it)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False

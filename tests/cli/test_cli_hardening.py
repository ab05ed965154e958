"""Hostile input and a flaky machine at the command line: endless or closed stdin, lists
nested a thousand deep, a spec of 300 000 keys, a full disk, user text that looks like rich
markup or emoji, temporary files of a killed run. Real processes and file systems."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from rich.console import Console

from conftest import SPECS
from fs_helpers import ROOT, fill, small_tmpfs
from graspcli import limits
from graspcli.cli import Environment, run

EX1 = (SPECS / "example1.yaml").read_text()


def process_env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    env.pop("GRASPCLI_DEBUG", None)
    return env


GRASPCLI = [sys.executable, "-m", "graspcli"]


def call(*argv: str, stdin=None, monkeypatch=None):
    """In process, with consoles that would read markup and emoji (rich's defaults)."""
    env = Environment(stdout=Console(file=io.StringIO(), width=200, color_system=None),
                      stderr=Console(file=io.StringIO(), width=200, color_system=None))
    if stdin is not None:
        monkeypatch.setattr(sys, "stdin", stdin)
    code = run(list(argv), env)
    return code, env.stdout.file.getvalue(), env.stderr.file.getvalue()


# --- 1: stdin without end --------------------------------------------------------------

def test_an_endless_stdin_is_refused_at_once_with_exit_2():
    t0 = time.monotonic()
    with open("/dev/zero", "rb") as zero:
        done = subprocess.run([*GRASPCLI, "analyze", "-"], stdin=zero, capture_output=True, text=True,
                              env=process_env(), timeout=60)
    assert done.returncode == 2, done.stderr
    assert f"<stdin>: spec is larger than {limits.MAX_SPEC_BYTES:,} bytes (the limit)" in done.stderr
    assert time.monotonic() - t0 < 30


def test_yes_piped_into_analyze_is_refused_with_exit_2():
    yes = subprocess.Popen(["yes", "a: 1"], stdout=subprocess.PIPE)
    try:
        done = subprocess.run([*GRASPCLI, "analyze", "-"], stdin=yes.stdout, capture_output=True, text=True,
                              env=process_env(), timeout=60)
    finally:
        yes.stdout.close()
        yes.kill()
        yes.wait()
    assert done.returncode == 2, done.stderr
    assert "larger than" in done.stderr and "internal error" not in done.stderr


class Endless(io.RawIOBase):
    """A stream that never ends, counting what was read from it."""

    def __init__(self):
        self.served = 0

    def readable(self):
        return True

    def readinto(self, buffer):
        buffer[:] = b"a" * len(buffer)
        self.served += len(buffer)
        return len(buffer)


def test_stdin_is_read_in_chunks_and_no_further_than_the_limit(monkeypatch):
    raw = Endless()
    code, _, err = call("analyze", "-", stdin=io.TextIOWrapper(io.BufferedReader(raw)), monkeypatch=monkeypatch)
    assert code == 2 and "larger than" in err
    assert raw.served <= limits.MAX_SPEC_BYTES + 2 * limits.READ_CHUNK + io.DEFAULT_BUFFER_SIZE


def test_a_device_that_never_ends_given_as_the_spec_file_is_refused_too():
    code, _, err = call("analyze", "/dev/zero")
    assert code == 2 and "/dev/zero: spec is larger than" in err


# --- 7: stdin closed --------------------------------------------------------------------

def test_analyze_with_stdin_closed_says_there_is_no_standard_input():
    done = subprocess.run(["sh", "-c", 'exec "$@" <&-', "sh", *GRASPCLI, "analyze", "-"], capture_output=True,
                          text=True, env=process_env(), timeout=60)
    assert done.returncode == 2, done.stderr
    assert "<stdin>: no standard input" in done.stderr and "internal error" not in done.stderr


# --- 3: nesting -------------------------------------------------------------------------

@pytest.mark.parametrize("depth", [limits.MAX_NESTING + 1, 500, 5000])
@pytest.mark.parametrize("style", ["flow list", "flow mapping", "block mapping"])
def test_deep_nesting_is_exit_2_naming_the_limit(tmp_path, depth, style):
    if style == "flow list":
        body = "[" * depth + "]" * depth
    elif style == "flow mapping":
        body = "{a: " * depth + "1" + "}" * depth
    else:  # indentation grows with depth: 1500 levels are 2 MB already
        body = "".join(f"\n{'  ' * (i + 1)}a:" for i in range(min(depth, 1500))) + " 1"
    spec = tmp_path / "deep.yaml"
    spec.write_text(f"format_version: 1\nname: x\nplanar: {body}\n")
    code, _, err = call("analyze", str(spec))
    assert code == 2, err
    assert f"nested more than {limits.MAX_NESTING} deep (the limit)" in err
    assert "RecursionError" not in err and "internal error" not in err


def test_nesting_within_the_limit_reaches_the_schema_check(tmp_path):
    spec = tmp_path / "deep.yaml"
    depth = limits.MAX_NESTING - 2
    spec.write_text("format_version: 1\nname: x\nplanar: " + "[" * depth + "]" * depth + "\n")
    code, _, err = call("analyze", str(spec))
    assert code == 2 and "nested" not in err and "planar" in err


# --- 9: a huge spec ---------------------------------------------------------------------

def test_a_spec_of_300k_keys_is_refused_in_well_under_a_second_with_the_real_reason(tmp_path):
    from graspcli.spec import load_spec
    from graspcli.errors import SpecError

    spec = tmp_path / "big.yaml"
    spec.write_text("format_version: 1\n" + "".join(f"k{i:06d}: {i}\n" for i in range(300_000)))
    assert 4_000_000 < spec.stat().st_size < limits.MAX_SPEC_BYTES
    t0 = time.process_time()  # CPU time: a loaded machine stretches the wall clock, not this
    with pytest.raises(SpecError, match=f"more than {limits.MAX_SPEC_VALUES:,} keys and values") as info:
        load_spec(str(spec))
    elapsed = time.process_time() - t0
    assert elapsed < 1.0, elapsed  # about 0.2 s; the pure Python composer took 75 s
    assert "alias" not in str(info.value) and info.value.line is not None
    code, _, err = call("analyze", str(spec))
    assert code == 2 and "keys and values (the limit)" in err


def test_positions_survive_the_c_loader(tmp_path):
    spec = tmp_path / "s.yaml"
    spec.write_text(EX1.replace("normal_force: 10", "normal_force: -3", 1))
    code, out, _ = call("validate", str(spec))
    line = next(i for i, t in enumerate(spec.read_text().splitlines(), 1) if "normal_force: -3" in t)
    assert code == 2 and f"s.yaml:{line}:" in out and "normal_force" in out


# --- 6: a full disk ---------------------------------------------------------------------

@pytest.mark.parametrize("command", ["analyze", "sweep"])
def test_output_on_a_full_disk_is_exit_1_naming_the_file_and_leaves_no_temporary(tmp_path, command):
    extra = ["--vary", "fingers[*].contact.kappa_object=50:150:400"] if command == "sweep" else []
    with small_tmpfs(tmp_path / "disk", "256k") as disk:
        fill(disk, leave=16384)
        out = disk / "r.h5"
        code, _, err = call(command, str(SPECS / "example1.yaml"), *extra, "-o", str(out))
        assert code == 1, err
        assert f"error: {out}: cannot write: no space left on device" in err
        assert "internal error" not in err and "errno" not in err
        assert sorted(p.name for p in disk.iterdir()) == ["filler"]


def test_an_unwritable_folder_stays_an_input_error(tmp_path):
    code, _, err = call("analyze", str(SPECS / "example1.yaml"), "-o", "/proc/graspcli-test.h5")
    assert code == 2 and "/proc/graspcli-test.h5: cannot write" in err


# --- 8: markup and emoji ----------------------------------------------------------------

@pytest.mark.parametrize("argv, fragment", [
    (["analyze", "a:100:b.yaml"], "a:100:b.yaml: no such file"),
    (["analyze", "[red]x[/].yaml"], "[red]x[/].yaml: no such file"),
    (["sweep", str(SPECS / "example1.yaml"), "--vary", "fingers[*].contact.kappa_object=-1:100:5log"],
     "got '-1:100:5log'"),
    (["validate", "a:smile:.yaml"], "a:smile:.yaml: no such file"),
])
def test_user_text_in_errors_is_never_markup_or_emoji(argv, fragment):
    code, out, err = call(*argv)
    assert code == 2
    assert fragment in out + err
    assert "💯" not in out + err and "😄" not in out + err


def test_names_paths_and_descriptions_are_printed_as_written_in_reports_and_batch_lines(tmp_path):
    text = EX1.replace("name: example-1", 'name: "x :100: [red]y[/] :smile:"', 1)
    text = text.replace("name: right", 'name: "r:100:"', 1)
    folder = tmp_path / "in:100:"
    folder.mkdir()
    spec = folder / "a:100:b.yaml"
    spec.write_text(text)
    out = tmp_path / "o:smile:.h5"
    code, stdout, err = call("analyze", str(spec), "--detail", "-o", str(out))
    assert code == 0, err
    assert "x :100: [red]y[/] :smile:" in stdout and "finger 'r:100:'" in stdout and f"wrote {out}" in err
    code, stdout, _ = call("report", str(out))
    assert code == 0 and "x :100: [red]y[/] :smile:" in stdout
    code, stdout, err = call("batch", str(folder), "-o", str(tmp_path / "runs:100:"), "--jobs", "1")
    assert code == 0, err
    assert f"] ok        {spec}" in err and "runs:100:" in stdout
    for text in (stdout, err):
        assert "💯" not in text and "😄" not in text


def test_a_real_process_prints_user_text_as_written():
    done = subprocess.run([*GRASPCLI, "analyze", "a:100:b.yaml"], capture_output=True, text=True,
                          env={**process_env(), "FORCE_COLOR": "1", "COLUMNS": "200"}, timeout=60)
    assert done.returncode == 2 and "a:100:b.yaml" in done.stderr and "💯" not in done.stderr


# --- 12: temporaries of a killed run ----------------------------------------------------

WRITER = """
import sys, time
from graspcli.io.atomic import replacing
with replacing(sys.argv[1]) as tmp:
    tmp.write_bytes(b"half a result")
    print(tmp, flush=True)
    time.sleep(600)
"""


def _writer(target: Path) -> tuple[subprocess.Popen, Path]:
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(target)], stdout=subprocess.PIPE, text=True,
                            env=process_env())
    return proc, Path(proc.stdout.readline().strip())


def test_the_next_analyze_into_the_folder_removes_a_killed_writers_temporary_and_keeps_a_live_ones(tmp_path):
    killed, killed_tmp = _writer(tmp_path / "r.h5")
    live, live_tmp = _writer(tmp_path / "other.h5")
    try:
        killed.send_signal(signal.SIGKILL)
        killed.wait(timeout=10)
        assert killed_tmp.exists() and killed_tmp.name.startswith(".r.h5.")  # what kill -9 leaves
        code, _, err = call("analyze", str(SPECS / "example1.yaml"), "-o", str(tmp_path / "r.h5"))
        assert code == 0, err
        assert not killed_tmp.exists()
        assert live_tmp.exists()  # another run still writing: never touched
    finally:
        live.kill()
        live.wait()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["r.h5", live_tmp.name])

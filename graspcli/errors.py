"""Exit statuses and the error types the CLI maps onto them.

Every user mistake is raised as a :class:`SpecError` (exit 2) carrying the file, the field
path and what was expected; numerical breakdowns are :class:`NumericalError` (exit 3). The
CLI turns these into one-line messages in one place (``graspcli.cli``); nothing else prints.
"""

from __future__ import annotations

import errno as errno_codes
import os
from enum import IntEnum


class ExitStatus(IntEnum):
    """Process exit codes of every graspcli command."""

    OK = 0
    ERROR = 1  # anything unexpected (a bug); also "different" for ``diff``
    INVALID_INPUT = 2  # file, YAML, schema or semantic check
    NUMERICAL = 3  # e.g. a singular coefficient matrix


class GraspcliError(Exception):
    """Base of the errors that carry their own exit status."""

    exit_status = ExitStatus.ERROR


class SpecError(GraspcliError):
    """Invalid input: names the file, the position (field path, line/column) and the fix.

    >>> str(SpecError("must be > 0, got -3", file="g.yaml", path="planar.fingers[1].joints[2].stiffness"))
    'g.yaml: planar.fingers[1].joints[2].stiffness: must be > 0, got -3'
    """

    exit_status = ExitStatus.INVALID_INPUT

    def __init__(self, message: str, *, file: str | None = None, path: str | None = None,
                 line: int | None = None, column: int | None = None):
        super().__init__(message)
        self.message = message
        self.file = file
        self.path = path
        self.line = line
        self.column = column

    def with_file(self, file: str) -> "SpecError":
        """The same error, attributed to ``file`` when it names none yet."""
        if self.file is None:
            self.file = file
        return self

    def __str__(self) -> str:
        if self.file is None and self.path is None and self.line is None:
            return self.message  # an error of the command line, not of a file
        where = self.file or "<spec>"
        if self.line is not None:
            where += f":{self.line}"
            if self.column is not None:
                where += f":{self.column}"
        if self.path:
            where += f": {self.path}"
        return f"{where}: {self.message}"


class NumericalError(GraspcliError):
    """The analysis broke down numerically (singular matrix, no convergence)."""

    exit_status = ExitStatus.NUMERICAL

    def __init__(self, message: str, *, path: str | None = None):
        super().__init__(message)
        self.message = message
        self.path = path

    def __str__(self) -> str:
        return f"{self.path}: {self.message}" if self.path else self.message


class ResultFileError(GraspcliError):
    """A file that is not a readable graspcli result (or of another format version)."""

    exit_status = ExitStatus.INVALID_INPUT


class WriteError(GraspcliError):
    """An output that could not be written: names the file and the reason.

    Exit status 2 when the path is at fault (no permission, a read-only file system, no such
    folder: the user's to fix like any input), 1 when the machine is (no space left on device,
    an I/O error).

    >>> str(WriteError("out/r.h5", OSError(28, "No space left on device")))
    'out/r.h5: cannot write: no space left on device'
    >>> int(WriteError("out/r.h5", OSError(13, "Permission denied")).exit_status)
    2
    """

    def __init__(self, file: str, exc: OSError, note: str = ""):
        self.file = str(file)
        self.reason = describe_os_error(exc)
        self.exit_status = ExitStatus.INVALID_INPUT if exc.errno in PATH_ERRNOS else ExitStatus.ERROR
        super().__init__(f"{self.file}: cannot write: {self.reason}" + (f"; {note}" if note else ""))


def describe_os_error(exc: OSError) -> str:
    """"no space left on device" — the errno's message, in lower case as in a sentence."""
    text = os.strerror(exc.errno) if exc.errno else (exc.strerror or str(exc))
    return text[:1].lower() + text[1:]


#: Errors of the output path itself (the user's to fix, exit 2) rather than of the machine.
PATH_ERRNOS = frozenset({errno_codes.EACCES, errno_codes.EPERM, errno_codes.EROFS, errno_codes.ENOENT,
                         errno_codes.ENOTDIR, errno_codes.EISDIR, errno_codes.ENAMETOOLONG, errno_codes.ELOOP})

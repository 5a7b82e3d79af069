"""The two kinds of failure the command line distinguishes (docs/outputs.md §1).

`InputError` is bad input — a scene file, a command-line option, a missing or incompatible
file: the CLI prints its one-line message and exits 2. `InternalError` is a failure of the
program itself (exit 1, with a report file).
"""
from __future__ import annotations

from collections.abc import Sequence
from os import PathLike


#: characters that steer a terminal or reorder text: C0 and C1 controls, DEL, and the
#: Unicode bidirectional overrides and isolates
STEERING = (*range(0x00, 0x20), *range(0x7f, 0xa0), 0x061c, 0x200e, 0x200f,
            *range(0x202a, 0x202f), *range(0x2066, 0x206a))
_STEERING = {c: f"\\x{c:02x}" if c < 0x100 else f"\\u{c:04x}" for c in STEERING}


def printable(text) -> str:
    """``text`` with every terminal control character escaped (``"\\x1b"``, ``"\\u202e"``):
    scene names, keys and values are the user's text and reach the terminal only so."""
    return str(text).translate(_STEERING)


def _one_line(text: str) -> str:
    """Collapse whitespace runs (newlines included) so a message never spans lines, and escape
    what would steer the terminal (`printable`)."""
    return printable(" ".join(str(text).split()))


class InputError(Exception):
    """Bad input, reported as one line ``FILE: KEY[, KEY...]: REASON``.

    Parameters
    ----------
    file
        The file (scene path) or the command-line option (``"--set"``, ``"--duration"``) the
        problem is in.
    keys
        The scene key, or every key involved when several clash; ``""`` or ``()`` when the
        problem is the file itself.
    reason
        What is wrong, e.g. ``expected a length, got "120 kg"``.
    """

    def __init__(self, file: str | PathLike | None, keys: str | Sequence[str] = (), reason: str = ""):
        self.file = "" if file is None else str(file)
        if isinstance(keys, str):
            keys = (keys,) if keys else ()
        self.keys: tuple[str, ...] = tuple(str(k) for k in keys)
        self.reason = str(reason)
        super().__init__(self.file, self.keys, self.reason)

    def __str__(self) -> str:
        parts = [p for p in (self.file, ", ".join(self.keys), self.reason) if p]
        return _one_line(": ".join(parts))


class InternalError(Exception):
    """A failure of lyodrum itself (a broken invariant), not of the user's input."""

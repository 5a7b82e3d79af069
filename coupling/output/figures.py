"""Figure files by suffix: ``.png`` (raster), ``.pdf`` and ``.svg`` (vector, for reports and
papers). Any other suffix is refused before any work (exit 2), as table suffixes are."""
from __future__ import annotations

import os
from pathlib import Path

from coupling.errors import InputError

FIGURE_FORMATS = {".png": "png", ".pdf": "pdf", ".svg": "svg"}


def figure_format(path: str | os.PathLike, option: str = "--plot") -> str:
    """The matplotlib format of ``path`` by its suffix; InputError for any other."""
    suffix = Path(path).suffix.lower()
    if suffix not in FIGURE_FORMATS:
        shown = f'"{suffix}"' if suffix else "no suffix"
        raise InputError(path, option, f"unknown figure format ({shown}): use .png, .pdf or .svg")
    return FIGURE_FORMATS[suffix]


def check_figure_path(path: str | os.PathLike, option: str = "--plot") -> Path:
    """`tables.check_output_path` and a known figure suffix."""
    from coupling.output.tables import check_output_path

    figure_format(path, option)
    return check_output_path(path, option)


def save_figure(fig, path: str | os.PathLike, dpi: int = 120) -> None:
    """Write ``fig`` to ``path`` in the format of its suffix, atomically."""
    from coupling.output.tables import atomic_output

    fmt = figure_format(path)
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format=fmt, dpi=dpi)

"""Writing result files: figures rendered in memory, the folder check, atomic writes.

Shared by ``pamleg reproduce`` and ``pamleg plan --out``: the folder is checked
before any work, every figure is rendered to bytes (deterministically) before
anything is written, and every file goes to a temporary name in the folder and
is renamed into place, so a failure never leaves a half-written file.
"""

from __future__ import annotations

import csv
import io
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .artifacts import FigureArtifact
from .errors import PamlegError

__all__ = ["OutputError", "check_output_dir", "csv_bytes", "render_artifact", "write_atomic"]

_TMP_PREFIX = ".pamleg-tmp-"


class OutputError(PamlegError):
    """The output folder cannot be created or written."""


def check_output_dir(path: str | os.PathLike) -> Path:
    """Create the output folder if needed and check that a file can be written in it.

    Parameters
    ----------
    path : str or path-like
        The folder.

    Returns
    -------
    Path

    Raises
    ------
    OutputError
        With one line saying which folder and why.
    """
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=_TMP_PREFIX, dir=out)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        why = exc.strerror or type(exc).__name__
        raise OutputError(f"cannot write to output folder {str(out)!r}: {why}") from None
    return out


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_atomic(out: Path, files: dict[str, bytes]) -> list[Path]:
    """Write each file to a temporary name in `out`, then rename it into place.

    Parameters
    ----------
    out : Path
        A folder checked with :func:`check_output_dir`.
    files : dict of str to bytes
        File names (in `out`) and their contents.

    Returns
    -------
    list of Path
        The files written, in the order given.
    """
    written = []
    mode = 0o666 & ~_umask()  # what open() would give; mkstemp makes 0600
    for name, content in files.items():
        fd, tmp = tempfile.mkstemp(prefix=_TMP_PREFIX, dir=out)
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(content)
            os.chmod(tmp, mode)
            os.replace(tmp, out / name)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        written.append(out / name)
    return written


def csv_bytes(columns: Sequence[str], data: np.ndarray) -> bytes:
    """A numeric table as CSV: header with units, ``%.10g`` numbers, NaN as an empty cell.

    Parameters
    ----------
    columns : sequence of str
    data : ndarray, shape ``(rows, len(columns))``

    Returns
    -------
    bytes
        UTF-8, ``\\n`` line ends.
    """
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for row in np.asarray(data, float):
        w.writerow("" if np.isnan(v) else f"{v:.10g}" for v in row)
    return buf.getvalue().encode("utf-8")


#: Resolution of every PNG pamleg writes (dots per inch; written into the PNG's
#: pHYs chunk).  The report shows a figure at 96 CSS px per inch of its size, so
#: a PNG carries two device pixels per CSS pixel: sharp on high-density screens.
PNG_DPI = 192


def render_artifact(art: FigureArtifact) -> dict[str, bytes]:
    """PNG, SVG and CSV of one artifact, deterministic (no dates, fixed SVG ids).

    The figure's layout is settled once, before either format is drawn, and
    frozen (layout engine ``'none'``, axes boxes rounded to 1e-9 of the
    figure), so PNG and SVG share one layout and the bytes depend neither on
    the run nor on how often the artifact is rendered.

    Parameters
    ----------
    art : FigureArtifact

    Returns
    -------
    dict of str to bytes
        ``{name.png, name.svg, name.csv}``.
    """
    out = {}
    fig = art.figure
    fig.set_dpi(PNG_DPI)  # lay out at the resolution it is drawn at
    if fig.get_layout_engine() is not None:
        # Settle the layout once and freeze it, rounding the axes boxes: the
        # layout solver's last digits vary from run to run (with Python's hash
        # seed, say), and the SVG's clip ids hash them.  Every rendering after
        # this gives the same bytes.
        fig.draw_without_rendering()
        fig.set_layout_engine("none")
        for ax in fig.axes:
            ax.set_position(np.round(ax.get_position().bounds, 9))
    for fmt in ("png", "svg"):
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=PNG_DPI, metadata={"Date": None})
        out[f"{art.name}.{fmt}"] = buf.getvalue()
    out[f"{art.name}.csv"] = csv_bytes(art.columns, art.data)
    return out

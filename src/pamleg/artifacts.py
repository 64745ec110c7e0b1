"""What the report layer writes: a figure with the data it was drawn from.

Producers (the reproduction of the paper, the stiffness planner) return
:class:`FigureArtifact` objects; the report writer saves each as PNG, SVG and
CSV and inlines it in ``report.html``.  Kept free of Matplotlib imports so the
numeric core never loads it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["CLAIM_VERDICTS", "Claim", "FigureArtifact"]


@dataclass(frozen=True)
class FigureArtifact:
    """A figure and the table of numbers it shows.

    Attributes
    ----------
    name : str
        File stem, e.g. ``'fig06_stiffness_pressure'``.
    title : str
        One-line title for the report.
    caption : str
        What the figure shows and how it was computed.
    figure : matplotlib.figure.Figure
        The drawn figure (built with a non-interactive backend).
    columns : tuple of str
        CSV header, each with its unit, e.g. ``'t (s)'``.
    data : ndarray, shape ``(rows, len(columns))``
        The plotted numbers, one row per CSV line.
    """

    name: str
    title: str
    caption: str
    figure: Any
    columns: tuple[str, ...]
    data: NDArray = field(repr=False)

    def __post_init__(self) -> None:
        data = np.asarray(self.data, dtype=float)
        if data.ndim != 2 or data.shape[1] != len(self.columns):
            raise ValueError(f"{self.name}: data shape {data.shape} does not match "
                             f"{len(self.columns)} columns")
        object.__setattr__(self, "data", data)


@dataclass(frozen=True)
class Claim:
    """One row of the report's "paper says / pamleg computes / agrees?" table.

    Attributes
    ----------
    topic : str
        Where the claim is made, e.g. ``'Conclusion 1'``.
    paper : str
        What the paper says (quoted or paraphrased).
    computed : str
        What pamleg computes, formatted from the data.
    agrees : bool or None
        None where pamleg cannot check the claim (``note`` says why).
    note : str
        How it was checked, or why it cannot be.
    by_construction : bool
        True where the leg was made to agree (calibrated to the claim, or the
        claim's number copied into the leg file): agreement there is
        "consistent by construction", not evidence (``note`` says how).
    """

    topic: str
    paper: str
    computed: str
    agrees: bool | None
    note: str = ""
    by_construction: bool = False

    @property
    def verdict(self) -> str:
        """One of :data:`CLAIM_VERDICTS`.

        ``'by_construction'`` only where the row agrees: a row the leg was
        made to agree with but that does not is a disagreement.
        """
        if self.agrees is None:
            return "cannot_check"
        if not self.agrees:
            return "disagree"
        return "by_construction" if self.by_construction else "agree"


#: The verdicts of a :class:`Claim`, in the order the report counts them.
CLAIM_VERDICTS = ("agree", "disagree", "cannot_check", "by_construction")

"""Tables as cells for the one table macro (templates/macros.html): :class:`Table` of
:class:`Cell` rows, and :func:`frame_table` for a DataFrame (numbers formatted by
``text.cell_text``, the fitted orders highlighted).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import pandas as pd

from analysis.report.text import cell_text


@dataclass(frozen=True)
class Cell:
    """A table cell: its text (escaped when rendered), the tag, class, style and colspan;
    ``code``: the text as code; ``link``: an anchor the text links to; ``note``: a small
    second line; ``breaks``: break opportunities after '_' and before '@' (long names);
    ``title``: a tooltip; ``anchor``: an id the cell carries (a link target)."""

    text: object = ""
    tag: str = "td"
    cls: str = ""
    style: str = ""
    colspan: int | None = None
    code: bool = False
    link: str = ""
    note: str = ""
    breaks: bool = False
    title: str = ""
    anchor: str = ""


@dataclass(frozen=True)
class Table:
    """A table in its own horizontally scrolling container; no head when ``head`` is
    empty."""

    rows: Sequence[Sequence[Cell]]
    head: Sequence[Cell] = field(default_factory=tuple)
    id: str = ""
    cls: str = ""


def frame_table(
    frame: pd.DataFrame,
    float_format: str = "{:.4g}",
    table_id: str = "",
    highlight: Sequence[str] = ("order",),
    first: Sequence[Cell] | None = None,
) -> Table:
    """``frame`` as a table: a column per frame column (names longer than 10 characters
    breakable), numbers right-aligned, columns whose names start with one of
    ``highlight`` (the fitted orders) standing out; ``first``: an extra first cell per row
    (row numbers) under '#'."""
    numeric = {
        c
        for c in frame.columns
        if pd.api.types.is_numeric_dtype(frame[c]) and not pd.api.types.is_bool_dtype(frame[c])
    }

    def cls(column, cell=False):
        names = ["order"] if str(column).startswith(tuple(highlight)) else []
        if cell and column in numeric:
            names.append("num")
        return " ".join(names)

    head = [Cell("#", "th")] if first is not None else []
    head += [Cell(c, "th", cls(c), breaks=len(str(c)) > 10) for c in frame.columns]
    rows = []
    for i, row in enumerate(frame.itertuples(index=False)):
        lead = [first[i]] if first is not None else []
        rows.append(
            lead
            + [
                Cell(cell_text(v, float_format), cls=cls(c, True))
                for c, v in zip(frame.columns, row)
            ]
        )
    return Table(rows, head, table_id)

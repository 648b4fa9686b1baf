"""Every table and number the package prints or writes is formatted here.

The numbers have one function per format, named after what it is for, because the outputs
that use them are fixed (the reproduction's ``report.md`` is hashed, the tests parse numbers
back): :func:`measured` (the paper report: 4 significant digits, ``–`` for none, ``yes``/``no``),
:func:`metric` (the benchmark: ``digits`` significant digits, ``∞``), :func:`rate` (the peers
comparison: ``1.23 M``, ``45.6 k``), :func:`count` (``12,345``) and :func:`significant` (the
terminal tables of ``quadsmc fly``). The tables: :func:`markdown_table` and
:func:`markdown_row` (GitHub Markdown) and :func:`text_table` (aligned columns for a terminal).
"""

from __future__ import annotations

import math
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence

__all__ = [
    "NONE",
    "count",
    "markdown_row",
    "markdown_table",
    "measured",
    "metric",
    "rate",
    "significant",
    "text_table",
]

NONE = "–"
"""What a missing number prints as (an en dash)."""


def measured(x: Any) -> str:
    """A measured value as the paper report prints it: 4 significant digits, ``–`` for
    ``None``, ``yes``/``no`` for a bool, ``nan``/``inf`` as Python spells them."""
    if x is None:
        return NONE
    if isinstance(x, bool):
        return "yes" if x else "no"
    v = float(x)
    if not math.isfinite(v):
        return str(v)
    return f"{v:.4g}"


def metric(x: Any, digits: int = 4) -> str:
    """A metric as the benchmark prints it: a float to ``digits`` significant digits (``∞`` for
    an infinite one), ``–`` for ``None``, anything else as ``str``."""
    if x is None:
        return NONE
    if isinstance(x, float):
        if math.isinf(x):
            return "∞"
        return f"{x:.{digits}g}"
    return str(x)


def rate(v: Optional[float]) -> str:
    """A rate (steps per second) as the peers comparison prints it: ``1.23 M``, ``45.6 k``,
    ``1,234``, ``12.3``; ``–`` for ``None``."""
    if v is None:
        return NONE
    if v >= 1e6:
        return f"{v / 1e6:.2f} M"
    if v >= 1e4:
        return f"{v / 1e3:.1f} k"
    if v >= 100:
        return f"{v:,.0f}"
    return f"{v:.3g}"


def count(v: float) -> str:
    """A large number rounded to a whole one, with thousands separators: ``1,234,567``."""
    return f"{v:,.0f}"


def significant(v: Any) -> str:
    """A float to 4 significant digits, anything else as ``str`` (the terminal tables)."""
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def markdown_row(cells: Iterable[str]) -> str:
    """One Markdown table row: ``| a | b |``."""
    return "| " + " | ".join(cells) + " |"


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[Any]],
                   number: Callable[[Any], str] = measured) -> str:
    """A Markdown table with a ``|---|`` rule, one line per row and a final newline; a cell
    that is not a string is formatted by ``number``."""
    lines = [markdown_row(header), "|" + "---|" * len(header)]
    lines += [markdown_row(c if isinstance(c, str) else number(c) for c in r) for r in rows]
    return "\n".join(lines) + "\n"


def text_table(rows: Sequence[Mapping[str, Any]], columns: Sequence[str],
               number: Callable[[Any], str] = significant) -> str:
    """Left-aligned columns two spaces apart under a dashed rule (a terminal table); each cell
    is ``number(row.get(column, ""))``."""
    cells = [[number(r.get(c, "")) for c in columns] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(columns)]
    out = ["  ".join(c.ljust(w) for c, w in zip(columns, widths))]
    out.append("  ".join("-" * w for w in widths))
    out += ["  ".join(v.ljust(w) for v, w in zip(row, widths)) for row in cells]
    return "\n".join(out)

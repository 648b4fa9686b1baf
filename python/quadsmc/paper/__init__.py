"""The paper's comparison: :mod:`quadsmc.paper.report` flies it and writes ``results.json``,
``series.npz``, the figures and ``report.md`` (``quadsmc reproduce``)."""

"""The paper's reported numbers as data (:mod:`dipe.report.paper`), the tables built from them and
the reproduced metrics (:mod:`dipe.report.tables`), and the figures (:mod:`dipe.report.figures`).

May import ``dipe.config``, ``dipe.io`` and ``dipe.evaluate``; nothing imports it but the CLI and
the notebooks.
"""

from dipe.report.paper import PaperNumbers, PaperRow, PaperTable, load_paper_numbers

__all__ = ["PaperNumbers", "PaperRow", "PaperTable", "load_paper_numbers"]

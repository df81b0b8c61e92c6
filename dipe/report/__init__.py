"""The paper's reported numbers as data (:mod:`dipe.report.paper`), the tables built from them and
the reproduced metrics (:mod:`dipe.report.tables`, rendered by :mod:`dipe.report.render`), the
variants no paper row maps (:mod:`dipe.report.variants`), the training check that flags a failed
run (:mod:`dipe.report.runs`), the figures (:mod:`dipe.report.figures`), and the headline numbers
that the README's generated blocks and ``python -m dipe summary`` quote
(:mod:`dipe.report.headline`, :mod:`dipe.report.readme`).

May import ``dipe.config``, ``dipe.io`` and ``dipe.evaluate``; nothing imports it but the CLI and
the notebooks.
"""

from dipe.report.paper import PaperNumbers, PaperRow, PaperTable, load_paper_numbers

__all__ = ["PaperNumbers", "PaperRow", "PaperTable", "load_paper_numbers"]

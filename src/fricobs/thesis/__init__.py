"""Reproducing the thesis chapter by chapter (issue 13).

* :mod:`.checks`: the declarative pieces: :class:`~.checks.Run` (a config to run and how),
  :class:`~.checks.Check` (a number or finding the thesis prints, fricobs's value, the tolerance and
  why they may differ), :class:`~.checks.Chapter`.
* :mod:`.ch2` ... :mod:`.ch6`: one chapter each; :mod:`.chapters` lists them.
* :mod:`.runner`: runs a chapter's configs through the fricobs API into ``results/chapterN/``,
  reusing results whose config has not changed, draws the figures and evaluates the checks.
* :mod:`.report`: the chapter's ``REPORT.md`` and the assembled ``REPORT.md`` / ``REPORT.html``.
"""

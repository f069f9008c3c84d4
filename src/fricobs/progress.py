"""Progress of the long calls (:mod:`fricobs.api`) shown where they run: ``progress=True``.

``fricobs.sweep``, ``continue_branch``, ``simulate``, ``design``, ``reproduce`` and :func:`fricobs.run` take
``progress``: a callable is a callback (each call documents its arguments), ``True`` shows a bar, ``None`` or
``False`` nothing. The bar is an HTML bar in the notebook cell when the call runs in Jupyter (an IPython
kernel; through ``IPython.display``, no widget library needed), else rich's bar on stderr. It updates at most
every :data:`INTERVAL` seconds and always shows the last state when the call ends (also when it fails).
"""

from __future__ import annotations

import contextlib
import html
import sys
import threading
import time
from collections.abc import Iterator

INTERVAL = 0.2
"""Seconds between two redraws of a notebook bar."""


def in_notebook() -> bool:
    """Whether this runs in a Jupyter kernel (IPython's ZMQ shell; a terminal IPython is not a notebook)."""
    ipython = sys.modules.get("IPython")
    if ipython is None:
        return False
    try:
        shell = ipython.get_ipython()
    except Exception:
        return False
    if shell is None:
        return False
    return type(shell).__name__ == "ZMQInteractiveShell" or "IPKernelApp" in getattr(shell, "config", {})


class Bar:
    """One bar: :meth:`update` with what is done (of ``total``) and a short text."""

    def __init__(self, label: str, total: float | None):
        self.label, self.total = label, total
        self.completed: float = 0.0
        self.text = ""
        self.start = time.perf_counter()
        self._lock = threading.Lock()

    def update(self, completed: float, total: float | None = None, text: str = "") -> None:
        with self._lock:
            self.completed = completed
            if total is not None:
                self.total = total
            self.text = text
            self._draw(final=False)

    def _draw(self, final: bool) -> None:
        raise NotImplementedError

    def close(self) -> None:
        with self._lock:
            self._draw(final=True)


class TerminalBar(Bar):
    """rich's bar on stderr."""

    def __init__(self, label: str, total: float | None):
        super().__init__(label, total)
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeElapsedColumn

        self._bar = Progress(TextColumn(label), BarColumn(), TaskProgressColumn(), TextColumn("{task.fields[text]}"),
                             TimeElapsedColumn(), console=Console(stderr=True))
        self._task = self._bar.add_task("", total=total, text="")
        self._bar.start()

    def _draw(self, final: bool) -> None:
        self._bar.update(self._task, completed=self.completed, total=self.total, text=self.text)
        if final:
            self._bar.stop()


class NotebookBar(Bar):
    """An HTML bar in the running cell (``IPython.display.display(..., display_id=True)``, then updated in place)."""

    def __init__(self, label: str, total: float | None):
        super().__init__(label, total)
        from IPython.display import HTML, display

        self._html = HTML
        self._handle = display(HTML(self.render()), display_id=True)
        self._drawn = time.perf_counter()

    def render(self) -> str:
        total = self.total or 0
        fraction = min(max(self.completed / total, 0.0), 1.0) if total else 0.0
        elapsed = time.perf_counter() - self.start
        count = f"{self.completed:g} / {total:g}" if total else f"{self.completed:g}"
        return (f'<div style="font-family: monospace">{html.escape(self.label)} '
                f'<progress value="{fraction:.4f}" max="1" style="width: 20em"></progress> '
                f"{100 * fraction:.0f}% ({html.escape(count)}) {html.escape(self.text)} {elapsed:.1f} s</div>")

    def _draw(self, final: bool) -> None:
        now = time.perf_counter()
        if final or now - self._drawn >= INTERVAL:
            self._handle.update(self._html(self.render()))
            self._drawn = now


@contextlib.contextmanager
def bar(label: str, total: float | None) -> Iterator[Bar]:
    """A bar for ``label`` (a notebook's in Jupyter, else rich's on stderr), closed on leaving the block."""
    shown = NotebookBar(label, total) if in_notebook() else TerminalBar(label, total)
    try:
        yield shown
    finally:
        shown.close()

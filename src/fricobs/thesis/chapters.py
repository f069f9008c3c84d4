"""The chapters, by number."""

from __future__ import annotations

from importlib import import_module

NUMBERS = (2, 3, 4, 5, 6)


def get(number: int):
    """The :class:`~fricobs.thesis.checks.Chapter` ``number`` (2 ... 6)."""
    if number not in NUMBERS:
        raise KeyError(number)
    return import_module(f"{__package__}.ch{number}").CHAPTER

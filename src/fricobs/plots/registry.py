"""The one registry of figure kinds.

Each kind is registered once, where its builder is defined, with the :func:`kind` decorator::

    @kind("states", "x1, x2 and x̂2, e, log10|e| against t (...)", files=("simulation",))
    def plot_states(data: dict) -> Figure: ...

Kinds are listed (``fricobs plot --list-kinds``) by result-file kind in the order of
:data:`fricobs.plots._common.FILES`, and within one result-file kind in the order they were
registered; the first kind of a result-file kind is its default.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from matplotlib.figure import Figure

from ..errors import UserError
from ._common import FILES, load


@dataclass(frozen=True)
class Kind:
    """A figure kind.

    Attributes
    ----------
    name : str
        The kind, as given to ``fricobs plot --kind``.
    builder : callable
        ``builder(data) -> Figure``: draws the figure from one result file read by :func:`~fricobs.plots.load`.
    description : str
        One line for ``--list-kinds``.
    files : tuple of str
        The result-file kinds (root attribute ``kind``) it applies to.
    several : callable or None
        ``several(datas) -> Figure``: draws several result files over each other, if the kind can.
    """

    name: str
    builder: Callable[[dict], Figure]
    description: str
    files: tuple[str, ...]
    several: Callable[[list[dict]], Figure] | None = None


_KINDS: dict[str, Kind] = {}


def kind(name: str, description: str, *, files: tuple[str, ...],
         several: Callable[[list[dict]], Figure] | None = None) -> Callable:
    """Register the decorated builder as figure kind ``name`` (see :class:`Kind`); the builder is returned as is."""
    if name in _KINDS:
        raise ValueError(f"figure kind {name!r} registered twice")
    if not files or any(f not in FILES for f in files):
        raise ValueError(f"figure kind {name!r}: result-file kinds {files} must be among {FILES}")

    def register(builder: Callable[[dict], Figure]) -> Callable[[dict], Figure]:
        _KINDS[name] = Kind(name, builder, description, tuple(files), several)
        return builder

    return register


def get(name: str) -> Kind:
    """The registered kind ``name``."""
    return _KINDS[name]


def by_file() -> dict[str, tuple[str, ...]]:
    """Figure kinds per result-file kind, in listing order, the default first."""
    return {f: tuple(k.name for k in _KINDS.values() if f in k.files) for f in FILES}


def all_kinds() -> tuple[str, ...]:
    """Every figure kind, in listing order."""
    return tuple(dict.fromkeys(name for names in by_file().values() for name in names))


def describe(kinds: list[str]) -> list[tuple[str, str]]:
    """``(kind, description)`` for each of ``kinds``."""
    return [(k, _KINDS[k].description) for k in kinds]


def kinds_for(path: str | Path | None = None) -> list[str]:
    """Figure kinds valid for the result file ``path`` (default first), or all kinds."""
    if path is None:
        return list(all_kinds())
    return list(by_file()[load(path)["kind"]])


def default_kind(data: dict) -> str:
    """The default figure kind of a result read by :func:`~fricobs.plots.load`."""
    return by_file()[data["kind"]][0]


def check_kind(data: dict, kind: str | None) -> str:
    """``kind`` (or the file's default), refused with the valid list when it does not fit.

    Parameters
    ----------
    data : dict
        A result read by :func:`~fricobs.plots.load`.
    kind : str or None
        The figure kind asked for; None for the file's default.

    Returns
    -------
    str
        The figure kind to draw.

    Raises
    ------
    UserError
        For an unknown kind, or one that does not apply to the file's kind.
    """
    valid = by_file()[data["kind"]]
    if kind is None:
        return valid[0]
    every = all_kinds()
    if kind not in every:
        raise UserError(f"--kind {kind}: unknown figure kind; expected one of {', '.join(every)}")
    if kind not in valid:
        raise UserError(f"{data['path']}: --kind {kind} does not apply to a {data['kind']} result; "
                        f"valid kinds for this file: {', '.join(valid)}")
    return kind

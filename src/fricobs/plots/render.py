"""Drawing and writing figures of any registered kind: :func:`figure`, :func:`plot`, :func:`plot_many`."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib as mpl
from matplotlib.figure import Figure

from ..errors import UserError
from . import registry
from ._common import STYLE, load, output_format, save


@dataclass
class Plot:
    """One rendered figure: the matplotlib figure, its kind and where it was written."""

    figure: Figure
    kind: str
    output: Path | None = None


def figure(source: str | Path | dict, kind: str | None = None) -> Plot:
    """Build (not save) the figure ``kind`` of a result file (or of data from :func:`load`).

    Parameters
    ----------
    source : str, Path or dict
        A result file, or what :func:`load` read from one.
    kind : str, optional
        The figure kind (:func:`kinds_for`); default: the file's default kind.

    Returns
    -------
    Plot
        The figure and its kind, not yet written (``output`` None).
    """
    data = source if isinstance(source, dict) else load(source)
    kind = registry.check_kind(data, kind)
    with mpl.rc_context(STYLE):
        fig = registry.get(kind).builder(data)
    return Plot(fig, kind)


def default_output(path: str | Path, kind: str, default: str) -> Path:
    """Beside the input with the same stem: ``X.png`` for the default kind, ``X-<kind>.png`` else."""
    path = Path(path)
    return path.with_name(path.stem + ("" if kind == default else f"-{kind}") + ".png")


def plot(path: str | Path, kind: str | None = None, output: str | Path | None = None) -> Plot:
    """Render figure ``kind`` (default: the file's default) of result ``path`` to ``output``.

    Parameters
    ----------
    path : str or Path
        The result file.
    kind : str, optional
        The figure kind; default: the file's default kind.
    output : str or Path, optional
        Where to write; its suffix picks the format (png, pdf, svg). Default: :func:`default_output`.

    Returns
    -------
    Plot
        The figure, its kind and the file written.
    """
    if output is not None:
        output_format(output)  # refuse a bad name before any work
    data = load(path)
    kind = registry.check_kind(data, kind)
    result = figure(data, kind)
    result.output = save(result.figure, output or default_output(path, kind, registry.default_kind(data)))
    return result


def plot_many(paths: list[str | Path], kind: str = "projection", output: str | Path | None = None) -> Plot:
    """Render one figure of several results over each other (a kind with a ``several`` builder: ``projection``).

    Parameters
    ----------
    paths : list of str or Path
        The result files; the first names the default output.
    kind : str
        The figure kind.
    output : str or Path, optional
        Where to write; default: beside the first file, ``<stem>-<kind>.png``.

    Returns
    -------
    Plot
        The figure, its kind and the file written.
    """
    several = [name for name in registry.all_kinds() if registry.get(name).several is not None]
    if kind not in several:
        raise UserError(f"--kind {kind}: several result files are drawn together only by --kind "
                        f"{', '.join(several)}")
    if output is not None:
        output_format(output)
    datas = [load(p) for p in paths]
    for data in datas:
        registry.check_kind(data, kind)
    with mpl.rc_context(STYLE):
        fig = registry.get(kind).several(datas)
    first = Path(paths[0])
    out = output or first.with_name(f"{first.stem}-{kind}.png")
    return Plot(fig, kind, save(fig, out))

"""fricobs: friction-compensated motion control experiments, reproducible from YAML.

A small flat API for notebooks and scripts (the command line is :mod:`fricobs.cli`)::

    import fricobs

    cfg = fricobs.load_config("configs/default.yaml", {"observer.L": 35, "simulation.t_end": 60})
    run = fricobs.run(cfg)                       # simulate and classify the steady state
    run.steady.classification, run.steady.x1_final
    run.trajectory.state("xh")                   # a state by name (run.trajectory.states lists them)
    fricobs.save(run, "results/L35.h5")          # the HDF5 file `fricobs simulate` writes
    data = fricobs.read("results/L35.h5")        # groups, datasets and attributes as dicts
    gain = fricobs.critical_gain(cfg)            # every command is a call too (fricobs.api)
    gain.L_c, gain.to_dict()                     # its numbers, and the object `--json` prints
    ds = fricobs.to_dataset(run)                 # an xarray.Dataset (pip install 'fricobs[notebook]')
    ds = fricobs.open("results/L35.h5")          # any result file as xarray / pandas types (fricobs.frames)

Every command of the command line is a call here with the same defaults and checks, returning a typed
result whose ``to_dict()`` is the command's ``--json`` object (:mod:`fricobs.api`; the list is in
docs/python.md). Each function imports what it needs when it is called, so ``import fricobs`` stays cheap.
"""

from __future__ import annotations

import functools
import importlib
import os
import sys
import types
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from . import api
from .api import (
    compare,
    continue_branch,
    critical_gain,
    design,
    equilibrium_set,
    fold_curve,
    gain_map,
    identify_virtual,
    lyapunov_regions,
    plot,
    reproduce,
    simulate,
    stability,
    thesis_report,
    validate,
)
from .errors import RunError, UserError

if TYPE_CHECKING:
    import pandas
    import xarray

    from .api import BranchResult, SimulationResult, SweepResult
    from .config import Config
    from .experiment import Experiment
    from .frames import ResultFile

__version__ = "0.1.0"

COMMANDS = ("validate", "critical_gain", "simulate", "equilibrium_set", "gain_map", "stability", "lyapunov_regions",
            "continue_branch", "fold_curve", "sweep", "identify", "identify_virtual", "design", "compare",
            "reproduce", "thesis_report", "plot")
"""The commands as calls (:mod:`fricobs.api`)."""

__all__ = ["__version__", "load_config", "override", "run", "save", "read", "open", "to_dataset", "to_frame",
           "UserError", "RunError", "validate", "plot",
           "critical_gain", "simulate", "equilibrium_set", "gain_map", "stability", "lyapunov_regions",
           "continue_branch", "fold_curve", "sweep", "identify", "identify_virtual", "design", "compare",
           "reproduce", "thesis_report"]


def load_config(path: str | os.PathLike[str] | None = None, values: Mapping[str, Any] | None = None) -> Config:
    """The validated config at ``path`` (None: the packaged default, thesis figure 4.13), with the dotted
    keys of ``values`` set as ``--set`` would (``{"compensation.r": 0.9}``). Bad input raises
    :class:`fricobs.errors.UserError` with the message the command line prints."""
    from . import config

    cfg = config.load(api._fs(path))
    return config.override(cfg, _values(values)) if values else cfg


def override(cfg: Config, values: Mapping[str, Any]) -> Config:
    """A copy of ``cfg`` with the dotted keys of ``values`` set, validated."""
    from . import config

    return config.override(cfg, _values(values))


def _values(values: Mapping[str, Any]) -> dict[str, Any]:
    """``values`` as :func:`fricobs.config.override` is annotated: it only reads the mapping, so any mapping is
    passed on as it is (a cast for the type checker only)."""
    return cast("dict[str, Any]", values)


def run(cfg: Config, tail: float | None = None,
        progress: Callable[[float], None] | bool | None = None) -> Experiment:
    """Simulate ``cfg`` and classify its last ``tail`` seconds (default: the second half).

    Returns a :class:`fricobs.experiment.Experiment`: ``trajectory`` (``t``, ``x`` with ``states``,
    ``e``, torques, modes, solver counters; ``state(name)``), ``steady`` (classification, final states,
    period) and ``summary``. A failed run raises :class:`fricobs.errors.RunError`. ``progress``: a
    callback ``progress(t)`` with the simulated time, or True for a bar (in the notebook in Jupyter, else
    on stderr; :mod:`fricobs.progress`).
    """
    from . import experiment
    from .api import _shown

    t_end = cfg.simulation.t_end
    with _shown(progress, "run", t_end, lambda bar: lambda t: bar.update(min(t, t_end), text=f"t = {t:.4g} s")) as cb:
        return experiment.run(cfg, tail=tail, progress=cb)


def save(run: Experiment, path: str | os.PathLike[str], command: str = "fricobs.save") -> Path:
    """Write a finished :func:`run` to ``path`` (HDF5, atomically), as ``fricobs simulate -o`` does."""
    from . import results

    return results.write_simulation(path, run.trajectory, run.config, run.summary, command)


def read(path: str | os.PathLike[str]) -> dict:
    """A result file as plain dicts: ``attrs`` (root attributes) and ``groups`` (each with ``attrs``,
    ``data`` and, where it holds states, ``layout``)."""
    from . import results

    return results.read(path)  # type: ignore[arg-type]  # h5py.File opens any os.PathLike


def open(path: str | os.PathLike[str], *, lazy: bool | None = None) -> xarray.Dataset | pandas.DataFrame | ResultFile:
    """Any result file as xarray / pandas types (:func:`fricobs.frames.open`; ``pip install 'fricobs[notebook]'``):
    a simulation as an ``xarray.Dataset``, a sweep as a ``pandas.DataFrame``, a branch as a
    :class:`~fricobs.frames.ResultFile` of its tables; large trajectories lazily (``lazy``)."""
    from . import frames

    return frames.open(path, lazy=lazy)


def to_dataset(obj: Experiment | SimulationResult | Any, *, lazy: bool | None = None) -> xarray.Dataset:
    """A run (:func:`run`), trajectory or :class:`~fricobs.api.SimulationResult` as an ``xarray.Dataset``
    (:func:`fricobs.frames.to_dataset`)."""
    from . import frames

    return frames.to_dataset(obj, lazy=lazy)


def to_frame(obj: SweepResult | BranchResult | Any) -> pandas.DataFrame:
    """A sweep or a branch as a ``pandas.DataFrame`` with typed columns (:func:`fricobs.frames.to_frame`)."""
    from . import frames

    return frames.to_frame(obj)


class _CallAndPackage:
    """``fricobs.sweep`` and ``fricobs.identify``: the call, which is also the subpackage of its name for
    attribute access (``fricobs.sweep(...)`` runs a sweep, ``fricobs.sweep.spec`` is the module
    ``fricobs.sweep.spec``; ``import fricobs.sweep.spec as spec`` works as usual)."""

    def __init__(self, call, package: str):
        functools.update_wrapper(self, call)
        self._package = package

    def __call__(self, *args, **kwargs):
        return self.__wrapped__(*args, **kwargs)

    def __getattr__(self, name: str):
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(importlib.import_module(self._package), name)

    def __repr__(self) -> str:
        return f"<fricobs call {self.__name__} (and package {self._package})>"


if TYPE_CHECKING:
    from .api import identify, sweep
else:
    sweep = _CallAndPackage(api.sweep, "fricobs.sweep")
    identify = _CallAndPackage(api.identify, "fricobs.identify")


class _Package(types.ModuleType):
    """Importing a subpackage binds its name on the package (``from fricobs.sweep import spec`` sets
    ``fricobs.sweep``), which would replace the call of that name; here it does not
    (``sys.modules["fricobs.sweep"]`` is the subpackage, and the call reaches it)."""

    def __setattr__(self, name: str, value) -> None:
        if name in COMMANDS and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package

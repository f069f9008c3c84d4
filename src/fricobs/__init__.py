"""fricobs: friction-compensated motion control experiments, reproducible from YAML.

A small flat API for notebooks and scripts (the command line is :mod:`fricobs.cli`)::

    import fricobs

    cfg = fricobs.load_config("configs/default.yaml", {"observer.L": 35, "simulation.t_end": 60})
    run = fricobs.run(cfg)                       # simulate and classify the steady state
    run.steady.classification, run.steady.x1_final
    run.trajectory.state("xh")                   # a state by name (run.trajectory.states lists them)
    fricobs.save(run, "results/L35.h5")          # the HDF5 file `fricobs simulate` writes
    data = fricobs.read("results/L35.h5")        # groups, datasets and attributes as dicts

Each function imports what it needs when it is called, so ``import fricobs`` stays cheap.
"""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__", "load_config", "override", "run", "save", "read"]


def load_config(path=None, values: dict | None = None):
    """The validated config at ``path`` (None: the packaged default, thesis figure 4.13), with the dotted
    keys of ``values`` set as ``--set`` would (``{"compensation.r": 0.9}``). Bad input raises
    :class:`fricobs.errors.UserError` with the message the command line prints."""
    from . import config

    cfg = config.load(path)
    return config.override(cfg, values) if values else cfg


def override(cfg, values: dict):
    """A copy of ``cfg`` with the dotted keys of ``values`` set, validated."""
    from . import config

    return config.override(cfg, values)


def run(cfg, tail: float | None = None):
    """Simulate ``cfg`` and classify its last ``tail`` seconds (default: the second half).

    Returns a :class:`fricobs.experiment.Experiment`: ``trajectory`` (``t``, ``x`` with ``states``,
    ``e``, torques, modes, solver counters; ``state(name)``), ``steady`` (classification, final states,
    period) and ``summary``. A failed run raises :class:`fricobs.errors.RunError`.
    """
    from . import experiment

    return experiment.run(cfg, tail=tail)


def save(run, path, command: str = "fricobs.save"):
    """Write a finished :func:`run` to ``path`` (HDF5, atomically), as ``fricobs simulate -o`` does."""
    from . import results

    return results.write_simulation(path, run.trajectory, run.config, run.summary, command)


def read(path) -> dict:
    """A result file as plain dicts: ``attrs`` (root attributes) and ``groups`` (each with ``attrs``,
    ``data`` and, where it holds states, ``layout``)."""
    from . import results

    return results.read(path)

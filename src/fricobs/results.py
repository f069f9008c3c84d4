"""HDF5 results: the one module that uses h5py (DESIGN.md section 5).

Files are written under a temporary name in the target folder and renamed
when complete, so a crash never leaves a truncated file under the final name.
"""

from __future__ import annotations

import hashlib
import json
from datetime import UTC, datetime
from pathlib import Path

import h5py
import numpy as np

from . import __version__, modes
from ._files import atomic_path

TRAJECTORY_DATASETS = ("t", "x", "e", "log10_abs_e", "u", "uc", "friction", "compensation", "mode")


def _root_attrs(f, cfg, command: str, kind: str) -> None:
    text = cfg.to_yaml()
    f.attrs["fricobs_version"] = __version__
    f.attrs["created"] = datetime.now(UTC).isoformat(timespec="seconds")
    f.attrs["command"] = command
    f.attrs["config_yaml"] = text
    f.attrs["config_sha256"] = hashlib.sha256(text.encode()).hexdigest()
    f.attrs["config_source"] = cfg.source
    f.attrs["kind"] = kind


def _set_attrs(group, values: dict) -> None:
    for key, value in values.items():
        if value is None:
            value = np.nan if key in ("period", "steady_state_error") else ""
        if isinstance(value, (dict, list, tuple)):
            value = json.dumps(value)
        group.attrs[key] = value


def atomic_write(path: str | Path, fill) -> Path:
    """Create ``path`` via a temporary file; ``fill(h5file)`` writes the content."""
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        fill(f)
    return Path(path)


def write_simulation(path, traj, cfg, summary: dict, command: str) -> Path:
    """Write one simulation: trajectory, solver counters and settings, summary."""

    def fill(f):
        _root_attrs(f, cfg, command, "simulation")
        g = f.create_group("trajectory")
        for name in TRAJECTORY_DATASETS:
            data = getattr(traj, name)
            g.create_dataset(name, data=data, compression="gzip", compression_opts=4, shuffle=True)
        g["x"].attrs["columns"] = json.dumps(["x1", "x2", "xh"])
        g["mode"].attrs["names"] = json.dumps({str(k): v for k, v in modes.NAMES.items()})
        units = {"t": "s", "x": "rad, rad/s, rad/s", "e": "rad/s", "u": "Nm", "uc": "Nm", "friction": "Nm",
                 "compensation": "Nm"}
        for name, unit in units.items():
            g[name].attrs["units"] = unit
        _set_attrs(f.create_group("solver"), traj.solver)
        _set_attrs(f.create_group("summary"), summary)
        if traj.samples is not None:
            _write_samples(f.create_group("samples"), traj.samples, traj.extra.get("sampling", {}))

    return atomic_write(path, fill)


SAMPLE_UNITS = {"t": "s", "x": "rad, rad/s, rad/s", "y": "rad", "u": "Nm", "u_applied": "Nm", "uc": "Nm",
                "compensation": "Nm"}


def _write_samples(g, samples: dict, settings: dict) -> None:
    """Group ``samples`` of a sampled-data run (DESIGN.md section 7): one row per t_k."""
    for name, unit in SAMPLE_UNITS.items():
        d = g.create_dataset(name, data=samples[name], compression="gzip", compression_opts=4, shuffle=True)
        d.attrs["units"] = unit
    g["x"].attrs["columns"] = json.dumps(["x1", "x2", "xh"])
    g["u"].attrs["meaning"] = "torque computed at t_k (applied from t_k, or from t_k+1 with delay: 1)"
    g["u_applied"].attrs["meaning"] = "torque acting on the plant on [t_k, t_k+1)"
    _set_attrs(g, settings)


def read_attrs(group) -> dict:
    out = {}
    for key, value in group.attrs.items():
        if isinstance(value, bytes):
            value = value.decode()
        if isinstance(value, np.generic):
            value = value.item()
        out[key] = value
    return out


def read(path: str | Path) -> dict:
    """Read a result file into plain dicts and arrays (for plots and reports)."""
    with h5py.File(path, "r") as f:
        data = {"attrs": read_attrs(f), "groups": {}}
        for name, item in f.items():
            if isinstance(item, h5py.Group):
                data["groups"][name] = {"attrs": read_attrs(item),
                                        "data": {k: v[()] for k, v in item.items() if isinstance(v, h5py.Dataset)}}
        return data


def write_gain_map(path, cfg, axes: list[tuple[str, np.ndarray]], x1_max: np.ndarray, extra: dict,
                   command: str) -> Path:
    """Equilibrium-set gain map (figure 5.6): max |x1*| over a 2-D grid of config keys.

    Group ``map``: dataset ``x1_max`` (rad, shape ``(len(axis0), len(axis1))``) with the
    axes ``axis0``, ``axis1`` attached as dimension scales (attribute ``key``: dotted name).
    """

    def fill(f):
        _root_attrs(f, cfg, command, "gain_map")
        g = f.create_group("map")
        data = g.create_dataset("x1_max", data=x1_max)
        data.attrs["units"] = "rad"
        for i, (key, values) in enumerate(axes):
            ax = g.create_dataset(f"axis{i}", data=np.asarray(values, float))
            ax.attrs["key"] = key
            ax.make_scale(key)
            data.dims[i].attach_scale(ax)
            data.dims[i].label = key
        _set_attrs(g, extra)

    return atomic_write(path, fill)


def write_lyapunov_regions(path, cfg, x2: np.ndarray, xh: np.ndarray, L: np.ndarray, vdot: np.ndarray,
                           extra: dict, command: str) -> Path:
    """Observer-error Lyapunov regions (figures 3.2, 4.5): dV/dt of V = e^2/2 on a grid.

    Group ``regions``: ``x2`` (nx), ``xh`` (ny), ``L`` (nL), ``vdot`` (nL, ny, nx) in
    (rad/s)^2/s, ``positive`` (bool, same shape), attrs e.g. ``L_empty``.
    """

    def fill(f):
        _root_attrs(f, cfg, command, "lyapunov_regions")
        g = f.create_group("regions")
        g.create_dataset("x2", data=x2).attrs["units"] = "rad/s"
        g.create_dataset("xh", data=xh).attrs["units"] = "rad/s"
        g.create_dataset("L", data=L).attrs["units"] = "1/s"
        g.create_dataset("vdot", data=vdot, compression="gzip").attrs["units"] = "(rad/s)^2/s"
        g.create_dataset("positive", data=vdot > 0, compression="gzip")
        _set_attrs(g, extra)

    return atomic_write(path, fill)


def read_dataset_attrs(path: str | Path, group: str) -> dict[str, dict]:
    """Attributes of each dataset in ``group`` by dataset name (units, axis keys); {} without the group."""
    with h5py.File(path, "r") as f:
        item = f.get(group)
        if not isinstance(item, h5py.Group):
            return {}
        return {k: read_attrs(v) for k, v in item.items() if isinstance(v, h5py.Dataset)}


def write_sweep(path, cfg, columns: list[str], arrays: dict[str, np.ndarray], wall_s, attrs: dict,
                command: str) -> Path:
    """A sweep (DESIGN.md section 5): one row per point, the base config and spec as provenance.

    Root attributes as every result (``config_yaml`` is the base config, without
    the ``sweep`` section); group ``sweep``: one dataset per column of the sweep
    table (text columns as UTF-8 strings), attributes ``columns`` and ``axes``
    (JSON lists) and ``spec`` (JSON: the expanded spec) among ``attrs``; group
    ``timing``: ``wall_s`` per point (integration only; not reproducible, so
    kept apart from the table).
    """

    def fill(f):
        _root_attrs(f, cfg, command, "sweep")
        g = f.create_group("sweep")
        for name in columns:
            data = arrays[name]
            if data.dtype == object:
                g.create_dataset(name, data=data.astype(str).tolist(), dtype=h5py.string_dtype())
            else:
                g.create_dataset(name, data=data)
        g.attrs["columns"] = json.dumps(list(columns))
        _set_attrs(g, attrs)
        t = f.create_group("timing")
        t.create_dataset("wall_s", data=np.asarray(wall_s, float)).attrs["units"] = "s"

    return atomic_write(path, fill)


def write_branch(path, cfg, groups: dict[str, dict[str, np.ndarray]], attrs: dict[str, dict], command: str) -> Path:
    """A branch of periodic orbits (``fricobs continue``; thesis figure 5.2, Table 5.2).

    ``groups`` maps group names to datasets, ``attrs`` group names to attributes
    (dicts and lists stored as JSON). Groups written by the continuation:
    ``branch`` (one row per point: ``value``, ``period``, ``x1_max``, ``x2_max``,
    ``norm``, ``multipliers`` (points x n x [re, im]), ``trivial_error``, ``stable``,
    ...), ``special`` (special points: ``kind``, ``value``, ``period``, ``x1_max``,
    ``index``, ``converged``), ``orbits`` (every k-th orbit sampled at ``tau``:
    ``x`` (orbits x samples x n), ``index``, ``period``) and ``origin`` (the
    equilibrium branch: ``values``, ``stable``).
    """

    def fill(f):
        _root_attrs(f, cfg, command, "branch")
        for name, datasets in groups.items():
            g = f.create_group(name)
            for key, data in datasets.items():
                data = np.asarray(data)
                if data.dtype.kind in ("U", "O"):
                    g.create_dataset(key, data=[str(x) for x in data.ravel()], dtype=h5py.string_dtype())
                else:
                    g.create_dataset(key, data=data, compression="gzip" if data.size > 1000 else None)
            _set_attrs(g, attrs.get(name, {}))

    return atomic_write(path, fill)

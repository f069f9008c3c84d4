"""HDF5 results: the one module that uses h5py (DESIGN.md section 5).

Files are written under a temporary name in the target folder and renamed
when complete, so a crash never leaves a truncated file under the final name.
"""

from __future__ import annotations

import hashlib
import json
import os
from datetime import UTC, datetime
from pathlib import Path

import h5py
import numpy as np

from . import __version__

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
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.tmp-{os.getpid()}"
    try:
        with h5py.File(tmp, "w") as f:
            fill(f)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def write_simulation(path, traj, cfg, summary: dict, command: str) -> Path:
    """Write one simulation: trajectory, solver counters and settings, summary."""

    def fill(f):
        _root_attrs(f, cfg, command, "simulation")
        g = f.create_group("trajectory")
        for name in TRAJECTORY_DATASETS:
            data = getattr(traj, name)
            g.create_dataset(name, data=data, compression="gzip", compression_opts=4, shuffle=True)
        g["x"].attrs["columns"] = json.dumps(["x1", "x2", "xh"])
        g["mode"].attrs["names"] = json.dumps({"0": "stick", "1": "slip+", "2": "slip-"})
        units = {"t": "s", "x": "rad, rad/s, rad/s", "e": "rad/s", "u": "Nm", "uc": "Nm", "friction": "Nm",
                 "compensation": "Nm"}
        for name, unit in units.items():
            g[name].attrs["units"] = unit
        _set_attrs(f.create_group("solver"), traj.solver)
        _set_attrs(f.create_group("summary"), summary)

    return atomic_write(path, fill)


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

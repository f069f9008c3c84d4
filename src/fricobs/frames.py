"""Results as the ecosystem's types (the optional extra ``fricobs[notebook]``: xarray and pandas).

* :func:`to_dataset`: a trajectory (a :func:`fricobs.run`, an :class:`~fricobs.engine.Trajectory`, a
  :class:`~fricobs.api.SimulationResult`) as an ``xarray.Dataset``: dimension ``t`` (an arm also ``joint``), one
  variable per state (``x1``, ``x2``, ``xh``, ... by the trajectory's layout; an arm's ``x1`` is ``t x joint``),
  the observer error ``e``, ``log10_abs_e``, the torques ``u``, ``uc``, ``friction``, ``compensation`` and the
  ``mode``, each with ``units``; a sampled run adds its samples on ``t_sample`` (``sample_x1``, ``sample_y``,
  ...), a drifting friction its levels (``Fs+``, ...). Attributes: the config (``config_yaml``, its
  ``config_sha256``, ``config_source``), ``kind``, ``fricobs_version``, the summary's entries as they are
  (``classification``, ``x1_final``, ``period``, ...) and the solver's as ``solver.<key>``.
* :func:`to_frame`: a sweep (a :class:`~fricobs.api.SweepResult` or its table) or a branch of limit cycles (a
  :class:`~fricobs.api.BranchResult`) as a ``pandas.DataFrame`` with typed columns: int64, float64, bool,
  complex128 (a branch's Floquet multipliers, ``multiplier_1 ..``), ``classification`` and ``status`` as
  Categoricals of their classes, other text as ``string``; the provenance in ``DataFrame.attrs``.
* :func:`open`: any fricobs result file as those types (docs/hdf5.md): a simulation as the Dataset, a sweep as
  the DataFrame, a gain map, Lyapunov regions or design grid as a Dataset, a branch, fold curve or
  identification as a :class:`ResultFile` holding one object per group. Large trajectories are read lazily.

Round trip: ``open(path)`` equals what the run returned (``xarray.testing.assert_identical(open(path),
to_dataset(run))``, ``open(path).equals(to_frame(sweep))`` and equal ``attrs``). Where the file came from
(``source``, ``created``, ``command``) is in a Dataset's ``encoding``, not its attributes.

The HDF5 reading is :func:`fricobs.results.open_groups` (h5py stays in :mod:`fricobs.results`); xarray and
pandas are imported when a function here is called, with :data:`INSTALL` as the message when they are missing.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Iterator, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import UserError

if TYPE_CHECKING:
    import pandas
    import xarray

INSTALL = "install fricobs[notebook]: pip install 'fricobs[notebook]'"
"""What to do when xarray or pandas is missing."""

CLASSES = ("rest_origin", "rest_set", "periodic", "unresolved", "failed")
"""The categories of a sweep's ``classification`` column (:data:`fricobs.sweep.worker.CLASSES`)."""

STATUSES = ("done", "failed")
"""The categories of a sweep's ``status`` column."""

PROVENANCE = ("created", "command")
"""Root attributes of a file that say when and how it was written: in a Dataset's ``encoding``, not its attrs."""

TRAJECTORY_UNITS = {"t": "s", "e": "rad/s", "u": "Nm", "uc": "Nm", "friction": "Nm", "compensation": "Nm"}
"""The ``units`` of a trajectory's datasets (as :mod:`fricobs.results` writes them; ``x``: per state)."""

SAMPLE_UNITS = {"t": "s", "y": "rad", "u": "Nm", "u_applied": "Nm", "uc": "Nm", "compensation": "Nm"}

LONG_NAMES = {
    "t": "time", "e": "observer error x2 - xh (as integrated)", "log10_abs_e": "log10 |e|",
    "u": "total torque uc + r fc", "uc": "PD torque", "friction": "the plant's friction torque",
    "compensation": "the compensation fc (before the scale r)", "mode": "0 stick, 1 slip+, 2 slip-",
    "y": "the measurement", "u_applied": "torque acting on the plant on [t_k, t_k+1)",
}
LEVELS = ("Fs+", "Fc+", "b+", "Fs-", "Fc-", "b-")
"""A drifting friction's levels (group ``friction_levels``), in the order the variables take."""
TORQUES = ("e", "log10_abs_e", "u", "uc", "friction", "compensation", "mode")
"""A trajectory's per-row columns besides ``t`` and the states (one column per joint for an arm)."""


# ------------------------------------------------------------------ the optional packages


def _xarray():
    try:
        import xarray
    except ImportError:
        raise UserError(f"results as xarray Datasets need xarray; {INSTALL}") from None
    return xarray


def _pandas():
    try:
        import pandas
    except ImportError:
        raise UserError(f"results as pandas DataFrames need pandas; {INSTALL}") from None
    return pandas


# ------------------------------------------------------------------ attributes as a file holds them


def _attr(key: str, value: Any) -> Any:
    """``value`` as an attribute reads back from a result file (:func:`fricobs.results._set_attrs`, then
    :func:`~fricobs.results.read_attrs`): None as NaN (``period``, ``steady_state_error``) or empty text,
    lists and mappings as JSON, numpy scalars as Python ones."""
    if value is None:
        return math.nan if key in ("period", "steady_state_error") else ""
    if isinstance(value, (dict, list, tuple)):
        return json.dumps(value)
    if isinstance(value, np.generic):
        return value.item()
    return value


def _attrs(values: Mapping) -> dict:
    return {k: _attr(k, v) for k, v in values.items()}


def _root_attrs(cfg, kind: str) -> dict:
    """The root attributes of ``cfg``'s result file of ``kind``, less :data:`PROVENANCE`."""
    from . import __version__

    text = cfg.to_yaml()
    return {"fricobs_version": __version__, "config_yaml": text,
            "config_sha256": hashlib.sha256(text.encode()).hexdigest(), "config_source": cfg.source, "kind": kind}


# ------------------------------------------------------------------ trajectories


def _state_variables(x, names: list[str], units: list[str], dim: str, joints: tuple[str, ...],
                     prefix: str = "") -> dict:
    """One variable per state of ``x`` (rows x states): ``prefix + name`` on ``(dim,)``, or for an arm's
    ``<state>.<joint>`` columns one ``prefix + state`` on ``(dim, joint)``."""
    from .model import layout as state_layout

    out: dict[str, tuple] = {}
    bases: dict[str, list[int]] = {}
    for i, n in enumerate(names):
        base = next((n[:-len(j) - 1] for j in joints if n.endswith("." + j)), None)
        if base is None:
            known = state_layout.KNOWN.get(n)
            out[prefix + n] = ((dim,), x[:, i], {"units": units[i] if i < len(units) else "",
                                                 "long_name": known.description if known else n})
        else:
            bases.setdefault(base, []).append(i)
    for base, cols in bases.items():
        by_joint = {names[c][len(base) + 1:]: c for c in cols}
        order = [by_joint[j] for j in joints if j in by_joint]
        cols_units = [units[c] if c < len(units) else "" for c in order]
        known = state_layout.KNOWN.get(base)
        unit = cols_units[0] if len(set(cols_units)) == 1 else ", ".join(cols_units)
        out[prefix + base] = ((dim, "joint"), x[:, order], {"units": unit,
                                                            "long_name": known.description if known else base})
    return out


def _var_attrs(name: str, dataset_attrs: Mapping) -> dict:
    attrs = {k: dataset_attrs[k] for k in ("units", "names") if k in dataset_attrs}
    if name in LONG_NAMES:
        attrs["long_name"] = LONG_NAMES[name]
    return attrs


def _simulation_dataset(root: dict, groups: dict) -> xarray.Dataset:
    """The Dataset of a simulation's groups (as :func:`fricobs.results.open_groups` reads them, or as
    :func:`_simulation_groups` builds them from a run)."""
    from .model import layout as state_layout

    xr = _xarray()
    g = groups["trajectory"]
    data, dattrs = g["data"], g["dataset_attrs"]
    xa = dattrs.get("x", {})
    names = json.loads(xa.get("states", xa.get("columns", '["x1", "x2", "xh"]')))
    units = [u.strip() for u in str(xa.get("units", "")).split(",")]
    joints = state_layout.joints_of(state_layout.from_names(names))
    per_row = ("t", "joint") if joints else ("t",)
    coords: dict[str, Any] = {"t": ("t", data["t"], _var_attrs("t", dattrs.get("t", {})))}
    if joints:
        coords["joint"] = ("joint", np.array(joints, dtype=object))
    variables = _state_variables(data["x"], names, units, "t", joints)
    for name in TORQUES:
        if name in data:
            variables[name] = (per_row if np.ndim(data[name]) == 2 else ("t",), data[name],
                               _var_attrs(name, dattrs.get(name, {})))
    attrs = dict(root)
    attrs.update(groups.get("summary", {}).get("attrs", {}))
    attrs.update({f"solver.{k}": v for k, v in groups.get("solver", {}).get("attrs", {}).items()})
    if "samples" in groups:
        s, sattrs = groups["samples"]["data"], groups["samples"]["dataset_attrs"]
        coords["t_sample"] = ("t_sample", s["t"], {"units": "s", "long_name": "sample times t_k"})
        sx = sattrs.get("x", {})
        snames = json.loads(sx.get("states", json.dumps(names)))
        sunits = [u.strip() for u in str(sx.get("units", "")).split(",")]
        variables.update(_state_variables(s["x"], snames, sunits, "t_sample", joints, prefix="sample_"))
        for name in SAMPLE_UNITS:
            if name != "t" and name in s:
                dims = ("t_sample", "joint") if np.ndim(s[name]) == 2 else ("t_sample",)
                variables[f"sample_{name}"] = (dims, s[name], _var_attrs(name, sattrs.get(name, {})))
        attrs.update({f"sampling.{k}": v for k, v in groups["samples"].get("attrs", {}).items()})
    if "friction_levels" in groups:
        lv, lattrs = groups["friction_levels"]["data"], groups["friction_levels"]["dataset_attrs"]
        for name in sorted(lv, key=lambda n: (LEVELS.index(n) if n in LEVELS else len(LEVELS), n)):
            values = lv[name]
            variables[name] = (per_row if np.ndim(values) == 2 else ("t",), values,
                               {**_var_attrs(name, lattrs.get(name, {})), "long_name": f"the plant's level {name}"})
    return xr.Dataset(variables, coords=coords, attrs=attrs)


def _simulation_groups(traj, cfg=None, summary: Mapping | None = None) -> tuple[dict, dict]:
    """``(root attrs, groups)`` of a trajectory in memory, as :func:`fricobs.results.open_groups` reads the file
    :func:`fricobs.results.write_simulation` writes of it."""
    from . import modes
    from .names import TRAJECTORY_COLUMNS

    layout = traj.layout
    names = json.dumps(list(layout.names))
    dattrs: dict[str, dict] = {n: {"units": u} for n, u in TRAJECTORY_UNITS.items()}
    dattrs["x"] = {"states": names, "columns": names, "units": layout.units}
    dattrs["mode"] = {"names": json.dumps({str(k): v for k, v in modes.NAMES.items()})}
    groups: dict[str, dict] = {
        "trajectory": {"attrs": {}, "data": {n: getattr(traj, n) for n in TRAJECTORY_COLUMNS}, "dataset_attrs": dattrs},
        "solver": {"attrs": _attrs(traj.solver), "data": {}, "dataset_attrs": {}},
    }
    if summary is not None:
        groups["summary"] = {"attrs": _attrs(summary), "data": {}, "dataset_attrs": {}}
    if traj.samples is not None:
        sattrs: dict[str, dict] = {n: {"units": u} for n, u in SAMPLE_UNITS.items()}
        sattrs["x"] = {"states": names, "columns": names, "units": layout.units}
        groups["samples"] = {"attrs": _attrs(traj.extra.get("sampling", {})), "data": dict(traj.samples),
                             "dataset_attrs": sattrs}
    root: dict = {}
    if cfg is not None:
        root = _root_attrs(cfg, "arm" if cfg.plant.arm else "simulation")
        levels = _levels(cfg, traj.t)
        if levels is not None:
            groups["friction_levels"] = {"attrs": {}, "data": levels, "dataset_attrs": {
                n: {"units": "Nms/rad" if n.startswith("b") else "Nm"} for n in levels}}
    return root, groups


def _levels(cfg, t) -> dict | None:
    """A drifting friction's levels at ``t`` (the file's ``friction_levels``), None without drift."""
    joints = getattr(cfg, "joint_names", ())
    sections = [cfg.joint(i) for i in range(len(joints))] if joints else [cfg]
    if all(c.friction.drift is None for c in sections):
        return None
    blocks = [c.friction.levels_at(t) for c in sections]
    return {n: np.column_stack([b[n] for b in blocks]) if joints else blocks[0][n] for n in blocks[0]}


def to_dataset(obj, *, lazy: bool | None = None) -> xarray.Dataset:
    """A trajectory as an ``xarray.Dataset`` (see the module's text): ``obj`` is what :func:`fricobs.run`
    returns (an ``Experiment``: trajectory, config and summary), a bare ``Trajectory`` (no config or summary
    attributes), a :class:`~fricobs.api.SimulationResult` (read from its ``output``, which holds every row;
    ``lazy`` as :func:`open`) or a simulation's result file."""
    if hasattr(obj, "output") and hasattr(obj, "to_dict"):  # a SimulationResult (duck-typed: the API imports this)
        return open(obj.output, lazy=lazy)
    if isinstance(obj, (str, os.PathLike)):
        return open(obj, lazy=lazy)
    if hasattr(obj, "trajectory") and hasattr(obj, "summary"):
        root, groups = _simulation_groups(obj.trajectory, obj.config, obj.summary)
    elif hasattr(obj, "layout") and hasattr(obj, "x"):
        root, groups = _simulation_groups(obj)
    else:
        raise UserError(f"to_dataset: expected a run (fricobs.run), a trajectory or a SimulationResult, "
                        f"got {type(obj).__name__}")
    return _simulation_dataset(root, groups)


# ------------------------------------------------------------------ tables


def _text(pd, name: str, values):
    values = [str(v) for v in np.asarray(values, dtype=object).ravel()]
    classes = {"classification": CLASSES, "status": STATUSES}.get(name)
    if classes is None:
        return pd.array(values, dtype="string")
    categories = list(classes) + [v for v in dict.fromkeys(values) if v not in classes]
    return pd.Categorical(values, categories=categories)


def _frame(root: dict, group: dict, order: list[str] | None = None) -> pandas.DataFrame:
    """A table group as a DataFrame: one column per 1-D dataset (numbers and bools as stored, text as
    ``string`` or Categorical), ``multipliers`` (rows x k x [re, im]) as complex columns ``multiplier_1 ..``,
    another 2-D dataset as columns ``<name>_1 ..``; ``attrs``: the file's and the group's attributes."""
    pd = _pandas()
    data = group["data"]
    columns: dict[str, Any] = {}
    for name in order or list(data):
        values = data[name]
        if hasattr(values, "compute"):  # a lazy (dask) array: tables are read whole
            values = values.compute()
        values = np.asarray(values)
        if values.dtype.kind in ("O", "U", "S"):
            columns[name] = _text(pd, name, values)
        elif name == "multipliers" and values.ndim == 3 and values.shape[2] == 2:
            for k in range(values.shape[1]):
                columns[f"multiplier_{k + 1}"] = values[:, k, 0] + 1j * values[:, k, 1]
        elif values.ndim == 2:
            for k in range(values.shape[1]):
                columns[f"{name}_{k + 1}"] = values[:, k]
        elif values.ndim == 1:
            columns[name] = values
    df = pd.DataFrame(columns)
    df.attrs = {**root, **group.get("attrs", {})}
    return df


def _sweep_frame(root: dict, group: dict) -> pandas.DataFrame:
    order = json.loads(group["attrs"]["columns"]) if "columns" in group["attrs"] else None
    return _frame(root, group, order)


def _sweep_group(table, spec=None, base=None) -> dict:
    """The ``sweep`` group of ``table`` as :func:`fricobs.results.write_sweep` writes it and
    :func:`fricobs.results.open_groups` reads it back."""
    arrays = table.arrays()
    attrs = _attrs(table.file_attrs(spec, base)) if spec is not None else {}
    attrs["columns"] = json.dumps(list(table.columns))
    data = {c: np.asarray([str(v) for v in a], dtype=object) if a.dtype == object else a for c, a in arrays.items()}
    return {"attrs": attrs, "data": data, "dataset_attrs": {}}


def _memory_groups(groups: Mapping, attrs: Mapping) -> dict:
    """Groups of datasets in memory (what :func:`fricobs.results.write_groups` writes) as
    :func:`fricobs.results.open_groups` reads them back."""
    out = {}
    for name, datasets in groups.items():
        data = {}
        for key, values in datasets.items():
            values = np.asarray(values)
            data[key] = np.asarray([str(v) for v in values.ravel()], dtype=object) if values.dtype.kind in "UO" \
                else values
        out[name] = {"attrs": _attrs(attrs.get(name, {})), "data": data, "dataset_attrs": {}}
    return out


def to_frame(obj) -> pandas.DataFrame:
    """A sweep or a branch as a ``pandas.DataFrame`` with typed columns (see the module's text): ``obj`` is a
    :class:`~fricobs.api.SweepResult`, a sweep table (:class:`fricobs.sweep.table.Table`), a
    :class:`~fricobs.api.BranchResult` (its ``branch`` table, one row per point) or a sweep's result file."""
    if isinstance(obj, (str, os.PathLike)):
        got = open(obj)
        if isinstance(got, ResultFile) and "branch" in got:
            return got["branch"]
        pd = _pandas()
        if not isinstance(got, pd.DataFrame):
            raise UserError(f"{obj}: a {got.attrs.get('kind')} file is not a table; use fricobs.open")
        return got
    # the API's results, duck-typed (fricobs.api imports this module): a SweepResult holds its table and
    # spec, a BranchResult its analysis
    if hasattr(obj, "table") and hasattr(obj, "spec") and hasattr(obj, "config"):
        return _sweep_frame(_root_attrs(obj.config, "sweep"), _sweep_group(obj.table, obj.spec, obj.config))
    if hasattr(obj, "analysis") and hasattr(obj.analysis, "tables"):
        groups, attrs = obj.analysis.tables()
        return _frame(_root_attrs(obj.config, "branch"), _memory_groups(groups, attrs)["branch"])
    if hasattr(obj, "columns") and hasattr(obj, "arrays"):
        return _sweep_frame({}, _sweep_group(obj))
    raise UserError(f"to_frame: expected a SweepResult, a sweep table or a BranchResult, got {type(obj).__name__}")


# ------------------------------------------------------------------ grids and orbits


def _orbit_variables(x, names: list[str], dim: str, prefix: str = "") -> dict:
    return {f"{prefix}{n}": ((dim, "tau"), x[:, :, i], {}) for i, n in enumerate(names)}


def _rows_dataset(root: dict, group: dict, dim: str, names: list[str]) -> xarray.Dataset:
    """A group of rows (``dim``) with orbits sampled at ``tau`` (``x``: rows x samples x states; ``fold_x``: the
    fold orbits, on ``fold``) as a Dataset."""
    xr = _xarray()
    data = group["data"]
    variables: dict[str, tuple] = {}
    coords: dict[str, Any] = {}
    if "tau" in data:
        coords["tau"] = ("tau", np.asarray(data["tau"]), {"long_name": "phase over one period"})
    for key, values in data.items():
        if key == "tau":
            continue
        if np.ndim(values) == 3:
            if key == "x":
                variables.update(_orbit_variables(values, names, dim))
            else:  # fold_x: the fold orbits, fold_x1 ..
                variables.update(_orbit_variables(values, names, "fold" if key == "fold_x" else key,
                                                  prefix=key[:-1] if key.endswith("x") else key + "_"))
        elif np.ndim(values) == 1:
            variables[key] = ((dim,), values, {})
    return xr.Dataset(variables, coords=coords, attrs={**root, **group["attrs"]})


def _grid_dataset(root: dict, group: dict, keys: list[str], axes: list[str], attrs: dict | None = None,
                  units: Mapping | None = None) -> xarray.Dataset:
    """A grid group as a Dataset: ``axes`` (the group's 1-D axis datasets) become coordinates named ``keys``,
    every other dataset a variable over them (its leading axes, in order)."""
    xr = _xarray()
    data, dattrs = group["data"], group.get("dataset_attrs", {})
    coords = {k: (k, np.asarray(data[a]), {"units": (units or {}).get(k, dattrs.get(a, {}).get("units", ""))})
              for k, a in zip(keys, axes, strict=True)}
    variables = {}
    for name, values in data.items():
        if name in axes:
            continue
        n = np.ndim(values)
        variables[name] = (tuple(keys[:n]) if n <= len(keys) else tuple(f"{name}_dim_{i}" for i in range(n)),
                           values, {k: v for k, v in dattrs.get(name, {}).items() if k == "units"})
    return xr.Dataset(variables, coords=coords, attrs={**root, **group["attrs"], **(attrs or {})})


def _generic_dataset(root: dict, name: str, group: dict) -> xarray.Dataset:
    xr = _xarray()
    variables = {k: (tuple(f"{k}_dim_{i}" for i in range(np.ndim(v))), v, group["dataset_attrs"].get(k, {}))
                 for k, v in group["data"].items()}
    return xr.Dataset(variables, attrs={**root, **group["attrs"]})


# ------------------------------------------------------------------ files


class ResultFile(Mapping):
    """A result file of several groups (a branch, a fold curve, an identification): one Dataset or DataFrame per
    group by name (``res["branch"]``, also ``res.branch``), the file's ``kind`` and root ``attrs``; ``close()``
    (or ``with``) closes the file where something was left lazy."""

    def __init__(self, kind: str, attrs: dict, items: dict, close=None):
        self.kind, self.attrs, self._items, self._close = kind, attrs, items, close or (lambda: None)

    def __getitem__(self, name: str):
        return self._items[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __getattr__(self, name: str):
        items = self.__dict__.get("_items", {})
        if name in items:
            return items[name]
        raise AttributeError(f"{name!r}: the file's groups are {', '.join(items)}")

    def close(self) -> None:
        self._close()

    def __enter__(self) -> ResultFile:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        shown = ", ".join(f"{k}: {type(v).__name__} {getattr(v, 'shape', None) or dict(getattr(v, 'sizes', {}))}"
                          for k, v in self._items.items())
        return f"<fricobs.ResultFile {self.kind}: {shown}>"


def _states_of(group: dict, default: int = 3) -> list[str]:
    if "states" in group["attrs"]:
        return json.loads(group["attrs"]["states"])
    return ["x1", "x2", "xh"][:default]


def open(path: str | os.PathLike[str], *, lazy: bool | None = None):
    """Read any fricobs result file (docs/hdf5.md) into xarray / pandas types.

    ``simulation`` and ``arm``: the trajectory's ``xarray.Dataset`` (:func:`to_dataset`); ``sweep``: the table's
    ``pandas.DataFrame`` (:func:`to_frame`); ``gain_map``, ``lyapunov_regions``, ``design``: a Dataset over the
    grid's axes; ``branch``, ``fold_curve``, ``identification``: a :class:`ResultFile` of one DataFrame (tables)
    or Dataset (orbits, curves) per group. ``lazy``: True keeps every numeric dataset in the file until used
    (dask arrays over the open file: ``.load()``, ``.compute()`` or ``.values`` read it; reductions read chunk
    by chunk), False reads everything, None (default) reads lazily the datasets of at least
    :data:`fricobs.results.LAZY_BYTES`. A Dataset left lazy holds the file open: ``ds.close()`` or ``with``.
    """
    from . import results

    path = os.fspath(path)
    if not os.path.isfile(path):
        raise UserError(f"{path}: no such result file")
    try:
        attrs, groups, close = results.open_groups(path, lazy)
    except OSError as exc:
        raise UserError(f"{path}: not a readable HDF5 result file ({exc})") from None
    try:
        got = _build(path, attrs, groups, close)
    except BaseException:
        close()
        raise
    return got


def _build(path: str, attrs: dict, groups: dict, close):
    kind = attrs.get("kind") or ("simulation" if "trajectory" in groups else "sweep" if "sweep" in groups else "")
    root = {k: v for k, v in attrs.items() if k not in PROVENANCE}
    encoding = {"source": path, **{k: attrs[k] for k in PROVENANCE if k in attrs}}

    def dataset(ds):
        ds.encoding.update(encoding)
        ds.set_close(close)
        return ds

    if kind in ("simulation", "arm"):
        return dataset(_simulation_dataset(root, groups))
    if kind == "sweep":
        close()
        return _sweep_frame(root, groups["sweep"])
    if kind == "gain_map":
        g = groups["map"]
        keys = [g["attrs"].get("key0", "axis0"), g["attrs"].get("key1", "axis1")]
        return dataset(_grid_dataset(root, g, keys, ["axis0", "axis1"]))
    if kind == "lyapunov_regions":
        return dataset(_grid_dataset(root, groups["regions"], ["L", "xh", "x2"], ["L", "xh", "x2"]))
    if kind == "design":
        g = groups["grid"]
        keys = json.loads(g["attrs"]["keys"])
        return dataset(_grid_dataset(root, g, keys, [f"axis{i}" for i in range(len(keys))]))
    items: dict[str, Any] = {}
    if kind == "branch":
        for name, g in groups.items():
            if name == "orbits":
                items[name] = _rows_dataset(root, g, "orbit", _states_of(g))
            else:
                order = json.loads(g["attrs"]["columns"]) if "columns" in g["attrs"] else None
                items[name] = _frame(root, g, order)
    elif kind == "fold_curve":
        for name, g in groups.items():
            items[name] = _rows_dataset(root, g, "second", _states_of(g)) if "x" in g["data"] else _frame(root, g)
    elif kind == "identification":
        for name, g in groups.items():
            if not g["data"]:
                continue
            xr = _xarray()
            d = g["data"]
            items[name] = xr.Dataset(
                {"velocity": ("point", d["velocity"], {"units": "rad/s"}), "torque": ("point", d["torque"],
                                                                                     {"units": "Nm"}),
                 "curve_velocity": ("curve", d["curve_velocity"], {"units": "rad/s"}),
                 "curve_torque": ("curve", d["curve_torque"], {"units": "Nm"})}, attrs={**root, **g["attrs"]})
        root = {**root, **{f"{n}.{k}": v for n, g in groups.items() if not g["data"] for k, v in g["attrs"].items()}}
    else:
        items = {name: _generic_dataset(root, name, g) for name, g in groups.items()}
    return ResultFile(kind, {**root, **{k: attrs[k] for k in PROVENANCE if k in attrs}}, items, close)


__all__ = ["CLASSES", "INSTALL", "ResultFile", "open", "to_dataset", "to_frame"]

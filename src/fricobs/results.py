"""HDF5 results: the one module that uses h5py (the layout: docs/hdf5.md).

Files are written under a temporary name in the target folder and renamed
when complete, so a crash never leaves a truncated file under the final name.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import threading
from datetime import UTC, datetime
from pathlib import Path

import h5py
import numpy as np

from . import __version__, modes
from ._files import atomic_path, deferred_signals, ensure_room, remove_stale, temporary_path
from .model import layout as state_layout
from .names import TRAJECTORY_COLUMNS

TRAJECTORY_DATASETS = TRAJECTORY_COLUMNS  # one dataset per per-row column of a trajectory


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


def atomic_write(path: str | Path, fill, nbytes: float = 0.0) -> Path:
    """Create ``path`` via a temporary file; ``fill(h5file)`` writes the content, about ``nbytes`` of data
    (checked against the free space and the file-size limit first, :func:`fricobs._files.ensure_room`)."""
    with atomic_path(path) as tmp:
        ensure_room(tmp, nbytes)
        with h5py.File(tmp, "w") as f:
            fill(f)
    return Path(path)


def _nbytes(*arrays) -> int:
    """Bytes of data the arrays take in a file, about (text: 64 bytes an entry)."""
    total = 0
    for a in arrays:
        if a is None:
            continue
        a = np.asarray(a)
        total += 64 * a.size if a.dtype == object or a.dtype.kind in "SU" else a.nbytes
    return total


def simulation_kind(cfg) -> str:
    """The root attribute ``kind`` of a simulation's file: ``simulation``, or ``arm`` for an arm of several
    joints (its trajectory columns have one column per joint)."""
    return "arm" if cfg.plant.arm else "simulation"


def write_simulation(path, traj, cfg, summary: dict, command: str) -> Path:
    """Write one simulation: trajectory, solver counters and settings, summary."""

    def fill(f):
        _root_attrs(f, cfg, command, simulation_kind(cfg))
        g = f.create_group("trajectory")
        for name in TRAJECTORY_DATASETS:
            data = getattr(traj, name)
            g.create_dataset(name, data=data, compression="gzip", compression_opts=4, shuffle=True)
        _trajectory_attrs(g, traj.layout)
        _finish_simulation(f, traj, summary, cfg=cfg)

    samples = list(traj.samples.values()) if traj.samples is not None else []
    return atomic_write(path, fill, _nbytes(*(getattr(traj, n) for n in TRAJECTORY_DATASETS), *samples))


def _state_attrs(d, layout) -> None:
    """The ``states`` of a state dataset (docs/model.md, 'State layout': the names, in order; ``columns`` is the
    older name of the same list) and its units."""
    d.attrs["states"] = json.dumps(list(layout.names))
    d.attrs["columns"] = d.attrs["states"]
    d.attrs["units"] = layout.units


def _trajectory_attrs(g, layout) -> None:
    g["mode"].attrs["names"] = json.dumps({str(k): v for k, v in modes.NAMES.items()})
    units = {"t": "s", "e": "rad/s", "u": "Nm", "uc": "Nm", "friction": "Nm", "compensation": "Nm"}
    for name, unit in units.items():
        g[name].attrs["units"] = unit
    _state_attrs(g["x"], layout)


def layout_of(group: dict) -> state_layout.Layout:
    """The state layout of a group read by :func:`read` (its ``x`` dataset's ``states``; files written
    before the attribute existed hold the thesis loop's ``[x1, x2, xh]``)."""
    return group.get("layout") or state_layout.from_names(["x1", "x2", "xh"])


LEVELS_CHUNK = 1 << 20
"""Rows of ``trajectory/t`` read at a time where the drifting levels are written."""


def _write_levels(f, cfg) -> None:
    """Group ``friction_levels`` of a drifting friction (``friction.drift``): the plant's levels ``Fs+``,
    ``Fc+``, ``b+``, ``Fs-``, ``Fc-``, ``b-`` at every row of the trajectory (computed from its ``t`` block by
    block, so a streamed run is not read into memory at once)."""
    if cfg is None:
        return
    joints = getattr(cfg, "joint_names", ())
    sections = [cfg.joint(i) for i in range(len(joints))] if joints else [cfg]
    if all(c.friction.drift is None for c in sections):
        return
    t = f["trajectory"]["t"]
    g = f.create_group("friction_levels")
    g.attrs["description"] = "the plant's friction levels at the trajectory's times (friction.drift)"
    if joints:
        g.attrs["joints"] = json.dumps(list(joints))
    names = tuple(sections[0].friction.levels_at(np.zeros(1)))
    shape = t.shape + ((len(joints),) if joints else ())
    out = {n: g.create_dataset(n, shape=shape, dtype=float, compression="gzip", compression_opts=4, shuffle=True)
           for n in names}
    for n in names:
        out[n].attrs["units"] = "Nms/rad" if n.startswith("b") else "Nm"
    for lo in range(0, t.shape[0], LEVELS_CHUNK):
        ts = t[lo:lo + LEVELS_CHUNK]
        blocks = [c.friction.levels_at(ts) for c in sections]  # (an arm's joints: their own levels and drift)
        for n in names:
            out[n][lo:lo + len(ts)] = np.column_stack([b[n] for b in blocks]) if joints else blocks[0][n]


def _finish_simulation(f, traj, summary: dict, samples_written: bool = False, cfg=None) -> None:
    """Groups ``solver``, ``summary``, (a sampled run) ``samples`` and (a drifting friction)
    ``friction_levels``; ``samples_written``: the samples' datasets are in the file already (streamed), only
    the attributes are added."""
    _write_levels(f, cfg)
    _set_attrs(f.create_group("solver"), traj.solver)
    _set_attrs(f.create_group("summary"), summary)
    if samples_written:
        _write_samples(f["samples"], None, traj.extra.get("sampling", {}), traj.layout)
    elif traj.samples is not None:
        _write_samples(f.create_group("samples"), traj.samples, traj.extra.get("sampling", {}), traj.layout)


class SimulationWriter:
    """Stream one simulation into its result file: the ``sink`` of :func:`fricobs.engine.simulate`.

    Use it as a context manager around the run, then call :meth:`finish`::

        with results.SimulationWriter(path, cfg, command) as sink:
            run = experiment.run(cfg, sink=sink)
            sink.finish(run.trajectory, run.summary)

    The trajectory goes block by block (:meth:`write`) into resizable chunked datasets of the
    temporary file beside ``path`` (the name :func:`fricobs._files.atomic_path` uses; signals act
    normally while solving); :meth:`finish` adds the root attributes, ``solver``, ``summary`` (and
    ``samples``) and renames the file into place, with SIGINT / SIGTERM held back meanwhile.
    Leaving the block without :meth:`finish` (an error, a signal) removes the temporary file; a
    previous file under ``path`` is untouched. Datasets, dtypes and values are those of
    :func:`write_simulation` for the same run.
    """

    ROWS_PER_CHUNK = 16384  # HDF5 chunk: 128 kB of a float column, 384 kB of x

    def __init__(self, path, cfg, command: str):
        self.path = Path(path)
        self.cfg, self.command = cfg, command
        self.tmp = temporary_path(self.path)  # the file atomic_path renames in finish()
        self.rows = 0  # rows received
        self.samples = 0  # sample rows received (write_samples)
        # per group (trajectory, samples): rows in the file, pending blocks, pending rows
        self._groups = {"trajectory": [0, [], 0], "samples": [0, [], 0]}
        self._file = None
        self._done = False
        self._lock = threading.Lock()  # write() runs in the engine's worker thread

    def __enter__(self) -> SimulationWriter:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        remove_stale(self.path.parent, self.path.name)
        ensure_room(self.tmp, 0)
        self._file = h5py.File(self.tmp, "w")
        self._file.create_group("trajectory")
        return self

    def write(self, block: dict) -> None:
        """Append rows: ``block`` maps each of :data:`TRAJECTORY_DATASETS` to an array of the same length.

        Rows are written in whole HDF5 chunks (each compressed once); fewer wait here until
        :meth:`finish`, so at most one chunk of rows (about 1.3 MB) is held beyond the block."""
        with self._lock:
            self._append("trajectory", TRAJECTORY_DATASETS, block)
            self.rows += len(block["t"])

    def write_samples(self, block: dict) -> None:
        """Append sample rows of a sampled-data run (group ``samples``: each of :data:`SAMPLE_UNITS`' names,
        arrays of the same length), as :meth:`write` the rows; :meth:`finish` then adds the group's
        attributes and does not write the trajectory's samples again."""
        with self._lock:
            if self._file is not None and "samples" not in self._file:
                self._file.create_group("samples")
            self._append("samples", tuple(SAMPLE_UNITS), block)
            self.samples += len(block["t"])

    READ_ROWS = ROWS_PER_CHUNK  # rows per block read back (blocks): one HDF5 chunk

    def blocks(self, t_from: float):
        """The trajectory's rows from ``t_from`` on as ``(t, x, e)`` blocks: those in the file, read
        :data:`READ_ROWS` at a time (the first found by bisection on ``t``), then those still pending. For the
        steady-state classification of a streamed run (:func:`fricobs.experiment.run`), which reads them twice."""
        with self._lock:
            g = self._file["trajectory"]
            written = self._groups["trajectory"][0]
            pending = list(self._groups["trajectory"][1])
            lo, hi = 0, written
            if written:
                t = g["t"]
                while lo < hi:  # the first row at or after t_from
                    mid = (lo + hi) // 2
                    if t[mid] < t_from:
                        lo = mid + 1
                    else:
                        hi = mid
            starts = range(lo, written, self.READ_ROWS)
        for start in starts:
            with self._lock:
                stop = min(start + self.READ_ROWS, written)
                block = tuple(g[name][start:stop] for name in ("t", "x", "e"))
            yield block
        for b in pending:
            yield b["t"], b["x"], b["e"]

    def _append(self, group: str, names, block: dict) -> None:
        """Queue ``block``'s columns ``names`` for ``group`` and write its whole chunks (the lock is held)."""
        if self._file is None:
            raise RuntimeError(f"{self.path}: the result file is closed")
        state = self._groups[group]
        state[1].append({name: np.asarray(block[name]) for name in names})
        state[2] += len(block["t"])
        if state[2] >= self.ROWS_PER_CHUNK:
            self._flush(group, state[2] // self.ROWS_PER_CHUNK * self.ROWS_PER_CHUNK)

    def _flush(self, group: str, n: int) -> None:
        """Write the first ``n`` pending rows of ``group`` (the lock is held)."""
        state = self._groups[group]
        written, pending, pending_rows = state
        cols = {name: np.concatenate([b[name] for b in pending]) if len(pending) > 1 else pending[0][name]
                for name in pending[0]}
        ensure_room(self.tmp, sum(data[:n].nbytes for data in cols.values()))  # before h5py writes any of it
        g = self._file[group]
        d = None
        for name, data in cols.items():
            if name not in g:  # created from the first rows: their dtype and row shape
                shape = data.shape[1:]
                g.create_dataset(name, shape=(0, *shape), maxshape=(None, *shape), dtype=data.dtype,
                                 chunks=(self.ROWS_PER_CHUNK, *shape), compression="gzip", compression_opts=4,
                                 shuffle=True)
            d = g[name]
            d.resize(written + n, axis=0)
            d[written:] = data[:n]
        rest = pending_rows - n
        state[0] = written + n
        state[1] = [{name: data[n:].copy() for name, data in cols.items()}] if rest else []
        state[2] = rest
        # drop the h5py handles while the lock is held: freeing one takes h5py's own lock, and a
        # worker thread that did so after an abort could be stopped by the exit holding it (a hang)
        del g, d

    def finish(self, traj, summary: dict) -> Path:
        """Complete the file (attributes, solver, summary; the samples if they were not streamed) and
        rename it to ``path``."""
        with atomic_path(self.path):
            with self._lock:
                for group, state in self._groups.items():
                    if state[2]:
                        self._flush(group, state[2])
                f = self._file
                streamed = self.samples > 0
                samples = list(traj.samples.values()) if traj.samples is not None and not streamed else []
                ensure_room(self.tmp, _nbytes(*samples))
                _trajectory_attrs(f["trajectory"], traj.layout)
                _root_attrs(f, self.cfg, self.command, simulation_kind(self.cfg))
                _finish_simulation(f, traj, summary, samples_written=streamed, cfg=self.cfg)
                f.close()
                self._file = None
        self._done = True
        return self.path

    def abort(self) -> None:
        """Close and remove the temporary file (the previous file under ``path`` stays)."""
        with deferred_signals():
            with self._lock:
                if self._file is not None:
                    with contextlib.suppress(Exception):
                        self._file.close()
                    self._file = None
            with contextlib.suppress(FileNotFoundError):
                self.tmp.unlink()

    def __exit__(self, *exc) -> bool:
        if not self._done:
            self.abort()
        return False


SAMPLE_UNITS = {"t": "s", "x": None, "y": "rad", "u": "Nm", "u_applied": "Nm", "uc": "Nm", "compensation": "Nm"}


def _write_samples(g, samples: dict | None, settings: dict, layout) -> None:
    """Group ``samples`` of a sampled-data run (docs/model.md, 'The sampled-data loop'; docs/hdf5.md): one row
    per t_k (``samples`` None: the datasets are there already, streamed by
    :meth:`SimulationWriter.write_samples`; only attributes)."""
    for name, unit in SAMPLE_UNITS.items():
        if samples is None:
            d = g[name]
        else:
            d = g.create_dataset(name, data=samples[name], compression="gzip", compression_opts=4, shuffle=True)
        if unit is not None:
            d.attrs["units"] = unit
    _state_attrs(g["x"], layout)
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
                x = item.get("x")
                if isinstance(x, h5py.Dataset):
                    names = x.attrs.get("states", x.attrs.get("columns", item.attrs.get("states")))
                    if names is not None:
                        data["groups"][name]["layout"] = state_layout.from_names(json.loads(names))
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

    return atomic_write(path, fill, _nbytes(x1_max))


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

    return atomic_write(path, fill, _nbytes(x2, xh, L, vdot))


def read_dataset_attrs(path: str | Path, group: str) -> dict[str, dict]:
    """Attributes of each dataset in ``group`` by dataset name (units, axis keys); {} without the group."""
    with h5py.File(path, "r") as f:
        item = f.get(group)
        if not isinstance(item, h5py.Group):
            return {}
        return {k: read_attrs(v) for k, v in item.items() if isinstance(v, h5py.Dataset)}


def write_sweep(path, cfg, columns: list[str], arrays: dict[str, np.ndarray], wall_s, attrs: dict,
                command: str) -> Path:
    """A sweep (docs/hdf5.md, 'Sweep'; docs/sweeps.md): one row per point, the base config and spec as provenance.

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

    return atomic_write(path, fill, _nbytes(*arrays.values()))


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

    return write_groups(path, cfg, "branch", groups, attrs, command)


def write_groups(path, cfg, kind: str, groups: dict[str, dict[str, np.ndarray]], attrs: dict[str, dict],
                 command: str) -> Path:
    """A result of named groups of datasets, of result-file kind ``kind`` (root attribute ``kind``): the
    writer of branches (:func:`write_branch`), fold curves (:func:`write_fold_curve`) and of

    ``fricobs identify`` (kind ``identification``: groups ``positive`` and ``negative`` with
    the measured ``velocity`` and ``torque``, the fitted ``curve_velocity`` and ``curve_torque``, the
    fitted parameters as attributes) and ``fricobs design`` (kind ``design``: group ``grid`` with one
    axis dataset per swept key and the worst-case ``error``, ``error_nominal``, ``limit_cycle_possible``,
    ``observer_unstable_possible`` over the grid; the recommendation as attributes). ``attrs`` maps group
    names to attributes (dicts and lists stored as JSON).
    """

    def fill(f):
        _root_attrs(f, cfg, command, kind)
        for name, datasets in groups.items():
            g = f.create_group(name)
            for key, data in datasets.items():
                data = np.asarray(data)
                if data.dtype.kind in ("U", "O"):
                    g.create_dataset(key, data=[str(x) for x in data.ravel()], dtype=h5py.string_dtype())
                else:
                    g.create_dataset(key, data=data, compression="gzip" if data.size > 1000 else None)
            _set_attrs(g, attrs.get(name, {}))

    return atomic_write(path, fill, _nbytes(*(v for g in groups.values() for v in g.values())))


def write_fold_curve(path, cfg, groups: dict[str, dict[str, np.ndarray]], attrs: dict[str, dict],
                     command: str) -> Path:
    """Two-parameter curves of ``fricobs continue --fold-curve KEY`` (root attribute ``kind`` = ``fold_curve``).

    Groups: ``fold`` (one row per value of the second parameter: ``second`` (its values), ``r`` (r_Fold),
    ``x1_max``, ``period``, ``x`` (the fold's orbit sampled at ``tau``), ``tau``) and ``hopf`` (``second``,
    ``r`` (r_b, (5.6)), ``period``); attributes name the second parameter (``second``, its dotted key) and the
    config's value of it (``start``).
    """

    return write_groups(path, cfg, "fold_curve", groups, attrs, command)


LAZY_BYTES = 64 << 20
"""Datasets at least this large (uncompressed) are read lazily by :func:`open_groups` when ``lazy`` is None."""


def open_groups(path: str | Path, lazy: bool | None = None):
    """A result file's content for :func:`fricobs.open` (:mod:`fricobs.frames`): ``(attrs, groups, close)``.

    ``attrs`` are the root attributes (:func:`read_attrs`); ``groups`` maps each group to ``{"attrs": ...,
    "data": {name: array}, "dataset_attrs": {name: attrs}}`` with text datasets as ``str`` object arrays. A
    numeric dataset is a ``dask.array`` over the open file (nothing read yet; chunks as stored) when ``lazy``
    is True, or None and it holds at least :data:`LAZY_BYTES`; otherwise it is read. ``close()`` closes the
    file (a no-op when nothing was left lazy)."""
    f = h5py.File(path, "r")
    kept = False
    try:
        attrs = read_attrs(f)
        groups = {}
        for name, item in f.items():
            if not isinstance(item, h5py.Group):
                continue
            data, dattrs = {}, {}
            for key, d in item.items():
                if not isinstance(d, h5py.Dataset):
                    continue
                dattrs[key] = read_attrs(d)
                if d.dtype.kind in ("O", "S", "U"):
                    data[key] = np.asarray(d.asstr()[()], dtype=object) if d.shape else d.asstr()[()]
                elif d.shape and (lazy or (lazy is None and d.size * d.dtype.itemsize >= LAZY_BYTES)):
                    import dask.array as da

                    data[key] = da.from_array(d, chunks=d.chunks or "auto", lock=True, name=f"{name}/{key}-{id(f)}")
                    kept = True
                else:
                    data[key] = d[()]
            groups[name] = {"attrs": read_attrs(item), "data": data, "dataset_attrs": dattrs}
    except BaseException:
        f.close()
        raise
    if not kept:
        f.close()
        return attrs, groups, lambda: None
    return attrs, groups, f.close

"""The Python boundary of the compiled engine: one call runs one config.

``simulate(cfg)`` chooses the integrator (``simulation.method``), runs the
compiled kernels, and returns a :class:`Trajectory` with the state in
``[x1, x2, xh]``, the observer error ``e`` as integrated (not recomputed by
subtraction), torques, the stick/slip mode and every solver counter. Kernels
return status codes; only this module raises.
"""

from __future__ import annotations

import importlib
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import config as config_mod
from . import modes
from . import params as P
from .errors import RunError, UserError
from .integrate import common as C
from .model import assemble, kernels, specialised
from .model import layout as layout_mod
from .model import loop as system
from .model import plant as plant_block
from .model.layout import Layout
from .names import METHODS, TRAJECTORY_COLUMNS


def integrator(method: str):
    """The compiled integrator ``method`` (:data:`fricobs.names.METHODS`), its module imported on first
    use (a command imports the integrators it runs only)."""
    if method not in METHODS:
        raise ValueError(f"unknown integration method {method!r}")
    module = importlib.import_module(f"{__package__}.integrate.{method}")
    return module.integrate


def specialise(model: tuple, method: str) -> tuple:
    """The kernel model a run of ``method`` integrates: a composed loop with its field (and, where the method
    has one, its stage loop) compiled for its composition (:mod:`fricobs.model.specialised`); the same
    arithmetic, so the same bits. Other models as they are."""
    model = specialised.model(model)
    module = importlib.import_module(f"{__package__}.integrate.{method}")
    return module.specialise(model) if hasattr(module, "specialise") else model

MAX_RESTARTS = 100_000  # e = 0 restarts of the estimate-coordinate strategy (section 3.6)
NO_OUTPUT = 1e300  # an output grid step beyond any run: no rows
CHUNK_SPAN = 128.0
"""Seconds of time per kernel call. Each call integrates in local time from its chunk's start,
so the step size keeps the resolution of a small t: at t = 1e5 s the spacing of doubles (1.5e-11 s)
is larger than the steps the switch band needs (about 1e-12 s when crossing eta = 1e-9). Runs up to
this span are one call (unchanged results)."""


@dataclass
class Trajectory:
    """One simulated experiment. Arrays have one row per output time."""

    t: np.ndarray
    x: np.ndarray  # (N, n): the states of ``layout``, by name (:meth:`state`)
    e: np.ndarray  # observer error x2 - xh as integrated
    log10_abs_e: np.ndarray  # log10|e|, finite below the float range in log-error coordinates
    u: np.ndarray
    uc: np.ndarray
    friction: np.ndarray
    compensation: np.ndarray
    mode: np.ndarray  # int8, recorded codes of fricobs.modes
    method: str
    coordinates: str
    treatment: str
    rtol: float
    atol: float
    output_dt: float | None
    stats: dict
    status: int
    message: str
    wall_s: float
    compile_s: float
    restarts: int = 0
    extra: dict = field(default_factory=dict)
    samples: dict | None = None  # sampled-data runs: t, x, y, u, uc, compensation at the samples
    layout: Layout = system.LAYOUT  # the states of x (and samples["x"]), in order

    def state(self, name: str) -> np.ndarray:
        """The column of state ``name`` (``x1``, ``x2``, ``xh``, ...) of ``x``."""
        return self.layout.column(self.x, name)

    @property
    def states(self) -> tuple[str, ...]:
        return self.layout.names

    @property
    def final_state(self) -> np.ndarray:
        """The state at the end, in :attr:`layout`; for a sampled run the last sample (the estimate
        computed there)."""
        return self.samples["x"][-1] if self.samples is not None else self.x[-1]

    @property
    def final_error(self) -> float | list[float]:
        """``e`` at the end: a number, or (an arm) one per joint."""
        return float(self.e[-1]) if np.ndim(self.e) == 1 else [float(v) for v in self.e[-1]]

    @property
    def transitions(self) -> int:
        """Number of stick/slip mode changes along the whole output (a streamed run, which keeps only
        its tail here, counted them as its rows passed)."""
        if "transitions" in self.extra:
            return int(self.extra["transitions"])
        return int(np.count_nonzero(np.diff(self.mode.astype(np.int64), axis=0)))

    @property
    def solver(self) -> dict:
        return {
            "method": self.method,
            "coordinates": self.coordinates,
            "internal_coordinates": self.extra.get("internal_coordinates", self.coordinates),
            "treatment": self.treatment,
            "rtol": self.rtol,
            "atol": self.atol,
            "output_dt": self.output_dt if self.output_dt is not None else 0.0,
            "error_accuracy": self.extra.get("error_accuracy", ""),
            "status": self.status,
            "message": self.message,
            "wall_s": self.wall_s,
            "compile_s": self.compile_s,
            "restarts": self.restarts,
            **self.stats,
        }


TIGHT_RTOL = 1e-9
"""``method: auto`` takes the 8th-order pair (DOP853) at ``rtol`` up to this, the 5th-order one (DOPRI5)
above it, for the switch model and in log-error coordinates: at the thesis's tolerances (1e-10 to
1e-12) DOP853 takes 3-5 times fewer steps there and is more accurate (``make bench``)."""


def choose_method(cfg) -> str:
    """``simulation.method``, with ``auto`` resolved by model and coordinates.

    Smooth model: Radau IIA (stiff atan layer), except in log-error
    coordinates, where the layer drops out of the equations once ``|e|`` is
    small and an explicit pair needs several times fewer right-hand sides.
    Non-smooth model, switch treatment, and log-error coordinates: DOP853 at tight tolerances
    (``rtol <= TIGHT_RTOL``), else Dormand-Prince 5(4). On the switch model DOP853 is faster and more
    accurate at the bench cases' tolerances (r = 0.9: 1.7e-12 against DOPRI5's 9.2e-12, in 350 steps
    against 929) and gives the same cycles near r = 1 (figure 5.9) and the same attractors of
    figure 4.7 (its irregular orbits pass the periodicity test over the tail in 3 of 24 states with
    DOP853 and in none with DOPRI5: :func:`fricobs.thesis.measures.same_oscillation` groups them by
    side and amplitude). The event treatment and sampled-data runs step with Dormand-Prince 5(4)
    between switches and samples.
    """
    method = cfg.simulation.method
    if method != "auto":
        return method
    explicit = "dop853" if cfg.simulation.rtol <= TIGHT_RTOL else "dopri5"
    if cfg.plant.arm:  # every joint's atan layer is stiff as in the one-link loop; the switch model is not
        if cfg.sampling is not None:
            return "dopri5"  # between samples, as the one-link loop's
        return "radau5" if cfg.friction.model == "smooth" else explicit
    if cfg.friction.model == "lugre":  # also between samples
        return "radau5"  # the bristle state relaxes at sigma0 |x2| / g, up to 1e6 and more times faster than the link
    if cfg.sampling is not None:
        return "dopri5"
    if cfg.friction.model != "smooth":
        return explicit if cfg.friction.treatment == "switch" else "dopri5"
    return explicit if assemble.coordinates(cfg, P.from_config(cfg)) == system.LOGERR else "radau5"


DEFAULT_MAX_OUTPUT_MB = 1024.0
BYTES_PER_ROW = 8 * 10 + 1  # t, x (3), e, log10|e|, u, uc, friction, compensation; mode


def bytes_per_row(cfg) -> tuple[int, int]:
    """``(dense row, sample row)`` bytes of a run: the one-link loop's :data:`BYTES_PER_ROW` and
    :data:`BYTES_PER_SAMPLE`; an arm of n joints has n times the columns (x 3n; e, log10|e|, u, uc, friction,
    compensation, mode n each; samples: x 3n, y, u, u_applied, uc, compensation n each)."""
    n = len(getattr(cfg, "joint_names", ()) or ())
    if not n:
        return BYTES_PER_ROW, BYTES_PER_SAMPLE
    return 8 * (1 + 9 * n) + n, 8 * (1 + 8 * n)
BYTES_PER_SAMPLE = 8 * 8  # t, x (3), y, u, u_applied, uc, compensation (less x's overlap)


def output_rows(cfg) -> tuple[float | None, float]:
    """``(dense rows, sample rows)`` a run will write: dense rows only when known in advance
    (``simulation.output_dt``; None: every accepted step), sample rows of a sampled run (else 0)."""
    sim = cfg.simulation
    dense = None if not sim.output_dt else sim.t_end / sim.output_dt + 2.0
    samples = 0.0 if cfg.sampling is None else sim.t_end * cfg.sampling.rate + 1.0
    return dense, samples


def max_rows(cfg) -> int:
    """Dense output rows a run may keep (``simulation.max_output_mb``), checked while it runs."""
    limit = (cfg.simulation.max_output_mb or DEFAULT_MAX_OUTPUT_MB) * 1e6
    _, samples = output_rows(cfg)
    row, sample = bytes_per_row(cfg)
    return int(max(limit - samples * sample, 0.0) / row) + 2


def check_output_size(cfg) -> None:
    """Refuse, before the run, an output larger than ``simulation.max_output_mb`` (exit 2)."""
    limit = cfg.simulation.max_output_mb or DEFAULT_MAX_OUTPUT_MB
    dense, samples = output_rows(cfg)
    row, sample = bytes_per_row(cfg)
    size = ((dense or 0) * row + samples * sample) / 1e6
    if size > limit:
        what = []
        if dense:
            what.append(f"{dense:.3g} output rows (t_end / output_dt)")
        if samples:
            what.append(f"{samples:.3g} samples (t_end * sampling.rate)")
        raise UserError(f"{cfg.source}: simulation.max_output_mb: the output would take about {size:.4g} MB "
                        f"({' and '.join(what)}), above the limit of {limit:g} MB; raise output_dt or "
                        "set simulation.max_output_mb")


def check(cfg) -> None:
    """Refuse settings the engine cannot run faithfully, with one clear message each."""
    check_output_size(cfg)
    fr = cfg.friction
    sim = cfg.simulation
    if fr.model == "nonsmooth" and cfg.plant.arm:
        eta, name = min((cfg.joint(i).friction.eta, j) for i, j in enumerate(cfg.joint_names))
        if sim.atol > 0.1 * eta:
            raise UserError(f"{cfg.source}: simulation.atol: the switch model (4.50) needs tolerances well below the "
                            f"band: atol = {sim.atol:g} is not <= eta/10 = {eta / 10:g} (joint {name}; thesis "
                            "section 4.6: TOL << eta); loose tolerances make the band chatter")
    elif fr.model == "nonsmooth" and fr.treatment == "switch" and sim.atol > 0.1 * fr.eta:
        raise UserError(
            f"{cfg.source}: simulation.atol: the switch model (4.50) needs tolerances well below the band: "
            f"atol = {sim.atol:g} is not <= eta/10 = {fr.eta / 10:g} (thesis section 4.6: TOL << eta); "
            "loose tolerances make the band chatter"
        )
    method = choose_method(cfg)
    if method != "dopri5" and fr.model == "nonsmooth" and fr.treatment == "event":
        raise UserError(f"{cfg.source}: simulation.method: the event treatment runs with dopri5 (or auto)")
    if method == "dop853" and cfg.sampling is not None:
        raise UserError(f"{cfg.source}: simulation.method: sampled-data runs step the plant with dopri5 or radau5 "
                        "(or auto)")


def _empty_buffers(n: int):
    return np.empty(256), np.empty((256, n))


def _warm_up(kernel, p, model, ev_kinds, dt_out) -> float:
    """Compile (or load from cache) before timing; returns the seconds it took. ``model``, ``ev_kinds``,
    ``dt_out``: as the run will pass them (None: the specialisation without events, or with every step as
    output)."""
    t0 = time.perf_counter()
    ts, ys = _empty_buffers(kernels.nstates(model))
    stats = np.zeros(C.NSTATS, np.int64)
    y0 = np.full(kernels.nstates(model), 1e-3)
    kernel(y0, 0.0, 1e-6, 0.0, p, model, 0.0, 1e-6, 1e-9, 10, dt_out, 0.0,
           ev_kinds, None if ev_kinds is None else np.ones(ev_kinds.shape[0]), ts, ys, 0, stats, np.zeros(1), 0.0)
    return time.perf_counter() - t0


def run_timed(work: Callable[[], object], prog: np.ndarray, progress: Callable[[float], None] | None,
              threaded: bool = True):
    """Run ``work`` (a compiled call that releases the GIL and writes the current
    time to ``prog[0]``) in a worker thread, reporting ``prog[0]`` to ``progress``
    from this one, which stays free to take signals (a compiled call in the main
    thread would hold a Ctrl-C back until it returns). Outside the main thread
    ``work`` runs directly.

    The result does not depend on whether progress is watched. Returns
    ``(result, seconds)``: the time ``work`` itself took (no thread start).
    """
    if progress is None and (not threaded or threading.current_thread() is not threading.main_thread()):
        t0 = time.perf_counter()
        result = work()
        return result, time.perf_counter() - t0
    box = {}

    def target():
        try:
            t0 = time.perf_counter()
            box["result"] = work()
            box["wall"] = time.perf_counter() - t0
        except BaseException as exc:  # re-raised in the caller's thread
            box["error"] = exc

    worker = threading.Thread(target=target, daemon=True)
    worker.start()
    while worker.is_alive():  # the main thread stays responsive to SIGINT / SIGTERM
        worker.join(0.1)
        if progress is not None:
            progress(float(prog[0]))
    if progress is not None:
        progress(float(prog[0]))  # the final time, also for runs shorter than one poll
    if "error" in box:
        raise box["error"]
    return box["result"], box["wall"]


def _modes_continuous(x, u, p, treatment, layout: Layout = system.LAYOUT) -> np.ndarray:
    x2 = layout.column(x, "x2")
    mode = np.where(x2 > 0, modes.SLIP_POS, np.where(x2 < 0, modes.SLIP_NEG, modes.STICK)).astype(np.int8)
    if treatment == "switch":
        eta = p[P.ETA]
        level = np.where(u >= 0, p[P.POS + P.FS], p[P.NEG + P.FS])
        mode[(np.abs(x2) <= eta) & (np.abs(u) <= level)] = modes.STICK
    return mode


def torques_along(ts, ys, p, model, modes) -> dict[str, np.ndarray]:
    """The torques (:data:`fricobs.model.kernels.TORQUES`: ``uc``, ``u``, ``friction``, ``compensation``) of
    every output row of the loop ``model`` at the (global) times ``ts``, computed in one compiled call;
    ``modes``: the event treatment's kernel modes (its model: any slip phase, the rows carry their own), else
    unused."""
    out = np.empty((ys.shape[0], len(kernels.TORQUES)))
    kernels.trajectory_torques(np.ascontiguousarray(ts, dtype=float), np.ascontiguousarray(ys), p, model,
                               np.asarray(modes, np.int64), out)
    return dict(zip(kernels.TORQUES, out.T, strict=True))


def no_torques(n_rows: int) -> dict[str, np.ndarray]:
    """The torque columns of a run without detail: NaN."""
    return {name: np.full(n_rows, np.nan) for name in kernels.TORQUES}


COLUMNS = TRAJECTORY_COLUMNS
"""The per-row columns of a :class:`Trajectory`, as a sink of :func:`simulate` receives them."""


def trajectory_columns(traj: Trajectory) -> dict[str, np.ndarray]:
    return {name: getattr(traj, name) for name in COLUMNS}


class _Stream:
    """Rows of a run with a sink: each finished block goes to ``sink.write(columns)`` (the
    :data:`COLUMNS` of a Trajectory, values as an in-memory run has them); only the first row and
    the rows from ``keep_from`` on (all without it) stay in memory. Counts rows and mode changes."""

    def __init__(self, sink, keep_from: float | None, convert):
        self.sink, self.keep_from, self.convert = sink, keep_from, convert
        self.kept: list[dict] = []
        self.rows = 0
        self.transitions = 0
        self.last_t = -np.inf
        self.last_mode = None
        self.seconds = 0.0  # spent converting and writing (not integration time)

    def push(self, ts, ys, *more) -> None:
        """Rows ``ts``, ``ys`` (and what else ``convert`` takes, such as the event treatment's kernel
        modes) of the kernel's buffers, which are reused afterwards."""
        if len(ts) == 0:
            return
        t0 = time.perf_counter()
        cols = self.convert(np.array(ts), ys, *more)  # t copied: the kernel's buffer is reused
        self.sink.write(cols)
        mode = cols["mode"].astype(np.int64)
        self.transitions += int(np.count_nonzero(np.diff(mode, axis=0)))
        if self.last_mode is not None:
            self.transitions += int(np.count_nonzero(mode[0] != self.last_mode))
        self.last_mode = mode[-1]
        sel = np.ones(len(ts), bool) if self.keep_from is None else cols["t"] >= self.keep_from
        if self.rows == 0:
            sel[0] = True
        if sel.all():
            self.kept.append(cols)
        elif sel.any():
            self.kept.append({k: v[sel] for k, v in cols.items()})  # a copy: the block is not held
        self.rows += len(ts)
        self.last_t = float(cols["t"][-1])
        self.seconds += time.perf_counter() - t0

    def columns(self) -> dict[str, np.ndarray]:
        """The kept rows, joined column by column (each column's blocks are freed as it is joined)."""
        out = {}
        for k in COLUMNS:
            parts = [b.pop(k) for b in self.kept]
            out[k] = parts[0] if len(parts) == 1 else np.concatenate(parts)
            del parts
        self.kept = []
        return out


def simulate(cfg, progress=None, detail: bool = True, keep_from: float | None = None, sink=None) -> Trajectory:
    """Run the experiment ``cfg``; raise :class:`RunError` if the solver fails.

    ``detail=False`` (sweep points) skips what only figures and result files need: the
    torques along the trajectory (NaN) and the recorded modes (all 0), and runs in the
    calling thread (no signal watching). ``keep_from`` (s): the smooth and switch models
    keep output rows only from the chunk of time that contains it on (and the first row),
    the event treatment only from ``keep_from`` on (and the first row), sampled runs (without a
    sink) every row; the steps and the rows after it are the same.

    ``sink``: an object whose ``write(columns)`` receives the run's rows block by block (one per
    kernel call; :data:`COLUMNS`, values bit-identical to a run without a sink), in the calling
    thread or the worker of :func:`run_timed`. Every row goes to the sink (``detail`` is
    implied); the returned Trajectory holds only the first row and the rows from ``keep_from``
    on (all without ``keep_from``), and ``extra`` has ``transitions`` (mode changes over all
    rows) and ``rows`` (rows written). The event treatment streams its chunks likewise
    (:data:`EVENT_CHUNK_ROWS`), and so do sampled runs (:data:`SAMPLED_CHUNK_SAMPLES`): their samples go
    to ``sink.write_samples(block)`` if the sink has it (the returned samples: the first one and those
    from ``keep_from`` on), else they are all kept in the returned Trajectory.
    """
    check(cfg)
    if sink is not None:
        detail = True
    fixed = _fixed_compensation(cfg)
    if fixed is not None:
        return _with_held_states(cfg, fixed, progress, detail, keep_from, sink)
    method = choose_method(cfg)
    if cfg.plant.arm:
        if cfg.sampling is not None:
            return _simulate_arm_sampled(cfg, method, progress, detail, sink)
        return _simulate_arm(cfg, method, progress, detail, keep_from, sink)
    if cfg.sampling is not None:
        return _simulate_sampled(cfg, method, cfg.friction.law, progress, detail, keep_from, sink)
    if cfg.friction.law == "event":
        return _simulate_event(cfg, progress, detail, keep_from, sink)
    return _run_continuous(_prepare(cfg, method, detail), progress, detail, keep_from, sink)


def _adaptation_states(cfg) -> int:
    """How many of the layout's last states are an adaptive compensation's (``eh``, ``theta.*``; an arm's per
    joint)."""
    names = {s.name for s in layout_mod.BLOCK_STATES["compensation.adapt"]}
    return sum(1 for s in system.layout(cfg).states if s.name in names or s.name.rpartition(".")[0] in names)


def _fixed_compensation(cfg):
    """An adaptive compensation that cannot move (zero gains, no leakage, factors starting at 1): the config
    without it (the fixed compensation's loop, whose bits the run then has), else None."""
    adapt = cfg.compensation.adapt
    if adapt is None or not adapt.inert or any(not c.adapt.inert for *_, c in getattr(cfg, "_joint_sections", ())):
        return None
    n = _adaptation_states(cfg)
    x0 = list(cfg.simulation.x0)
    eh = len(x0) - n  # the first adaptation state: eh (one per joint), then the factors
    theta = [min(max(v, adapt.lower), adapt.upper) for v in x0[eh + n // 3:]]
    if theta != [1.0] * len(theta):
        return None
    return config_mod.override(cfg, {"compensation.adapt": None, "simulation.x0": x0[:eh]})


class _Widened:
    """A sink of the fixed compensation's rows that writes them with the adaptation's held states appended."""

    def __init__(self, sink, held):
        self.sink, self.held = sink, np.asarray(held, dtype=float)
        if hasattr(sink, "write_samples"):
            self.write_samples = sink.write_samples

    def write(self, cols) -> None:
        self.sink.write(_widen(cols, self.held))


def _widen(cols: dict, held) -> dict:
    x = cols["x"]
    return {**cols, "x": np.hstack([x, np.broadcast_to(held, (x.shape[0], len(held)))])}


def _with_held_states(cfg, fixed, progress, detail, keep_from, sink) -> Trajectory:
    """The run of an adaptive compensation that cannot move: the fixed compensation's (the same bits), its
    states ``eh``, ``theta.*`` held at their starts."""
    n = _adaptation_states(cfg)
    held = np.asarray(cfg.simulation.x0[-n:], dtype=float)
    traj = simulate(fixed, progress, detail, keep_from, _Widened(sink, held) if sink is not None else None)
    traj.x = _widen({"x": traj.x}, held)["x"]
    traj.layout = system.layout(cfg)
    return traj


def _run_continuous(run, progress, detail: bool, keep_from: float | None, sink) -> Trajectory:
    """A prepared continuous run (:class:`_Continuous`, an arm's :class:`_ArmRun`) in chunks, its rows kept or
    streamed to ``sink`` as :func:`simulate` describes."""
    keep_from = None if keep_from is None or keep_from <= 0.0 else float(keep_from)
    stream = None
    if sink is not None:
        # a margin against the rounding of t (classify's window starts at t[-1] - tail)
        keep = None if keep_from is None else keep_from - 1e-6 * run.cfg.simulation.t_end
        stream = _Stream(sink, keep, run.columns)
    (end, rows), wall = run_timed(lambda: _run_chunks(run, keep_from, stream), run.prog, progress, threaded=detail)
    return _finish(run, end, rows, wall, stream)


@dataclass
class _Continuous:
    """A prepared run of the smooth or switch loop: the compiled integrator, its model and start."""

    cfg: object
    method: str
    law: str  # smooth | switch
    p: np.ndarray  # parameter record (its ESIGN, E_ABSOLUTE set for log-error coordinates)
    pk: tuple  # the record as the kernels take it
    coords: int  # internal coordinates (fricobs.model.loop.COORDINATES)
    kernel: Callable
    model: tuple
    y0: np.ndarray  # start, in the internal coordinates
    dt_out: float | None  # None: every accepted step
    restart: bool  # the thesis's stop-and-restart at e = 0 (estimate coordinates, section 3.6)
    ev_kinds: np.ndarray | None
    ev_signs: np.ndarray | None
    compile_s: float
    detail: bool
    prog: np.ndarray = field(default_factory=lambda: np.zeros(1))
    stats: np.ndarray = field(default_factory=lambda: np.zeros(C.NSTATS, np.int64))
    pieces: list | None = None  # a drift table's linear pieces (the chunks end at their knots)

    def at_origin(self, origin: float):
        """The record the integrator takes for a chunk whose local t = 0 is the global time ``origin`` (a drift
        table: the record of the piece the chunk lies in)."""
        if self.pieces is not None:
            return P.at_origin(P.frozen(P.with_piece(self.p, _piece_at(self.pieces, origin))), origin)
        return self.pk if origin == 0.0 else P.at_origin(self.pk, origin)

    def _torques(self, ts_rows, ys_rows) -> dict[str, np.ndarray]:
        """The torques along the rows (a drift table: each row with its piece's record)."""
        modes_0 = np.zeros(len(ts_rows), np.int64)
        if self.pieces is None:
            return torques_along(ts_rows, ys_rows, self.pk, self.model, modes_0)
        out = no_torques(len(ts_rows))
        for rows, pk in _rows_by_piece(self.pieces, self.p, ts_rows):
            for name, col in torques_along(ts_rows[rows], ys_rows[rows], pk, self.model, modes_0[rows]).items():
                out[name][rows] = col
        return out

    def next_knot(self, origin: float) -> float:
        """The first knot of a drift table after ``origin`` (infinity without one)."""
        if self.pieces is None:
            return np.inf
        return _piece_at(self.pieces, origin)[1]

    def columns(self, ts_rows, ys_rows) -> dict[str, np.ndarray]:
        """The Trajectory's per-row columns of kernel rows (without detail: no torques, modes 0)."""
        n_rows = len(ts_rows)
        tq = self._torques(ts_rows, ys_rows) if self.detail else no_torques(n_rows)
        x, e, log10_e = assemble.rows_to_layout(self.cfg, ys_rows, self.coords, self.p)
        mode = _modes_continuous(x, tq["u"], self.p, self.law, system.layout(self.cfg)) if self.detail \
            else np.zeros(n_rows, np.int8)
        return {"t": ts_rows, "x": x, "e": e, "log10_abs_e": log10_e, **tq, "mode": mode}


def _piece_at(pieces: list, t: float) -> tuple:
    """The linear piece of a drift table that the time ``t`` starts in (the last one from its end on)."""
    for piece in pieces:
        if t < piece[1]:
            return piece
    return pieces[-1]


def _rows_by_piece(pieces: list, record: np.ndarray, ts):
    """``(rows, record tuple)`` for each piece of a drift table that output rows at the times ``ts`` lie in: the
    rows' mask and the kernels' record of that piece (a row on a knot belongs to the later piece; both give
    the same levels there)."""
    which = np.searchsorted([b for _, b, _, _ in pieces[:-1]], ts, side="right")
    for k in np.unique(which):
        yield which == k, P.frozen(P.with_piece(record, pieces[k]))


def drift_pieces(cfg) -> list | None:
    """The linear pieces of ``cfg``'s drift table over the run (None without one)."""
    drift = cfg.friction.drift
    return drift.segments(cfg.simulation.t_end) if drift is not None and drift.shape == "table" else None


def _prepare(cfg, method: str, detail: bool) -> _Continuous:
    """Coordinates, start state, restart events and the compiled integrator of a smooth or switch run."""
    p = P.from_config(cfg)
    coords = assemble.coordinates(cfg, p)
    assemble.prepare_record(cfg, coords, p)
    y0 = assemble.start(cfg, coords, p)
    dt_out = cfg.simulation.output_dt or None  # None: every accepted step (the integrator compiled without grid code)
    sign = assemble.zero_error_restart_sign(cfg, coords, p)
    restart = sign != 0.0
    if restart:
        ev_kinds, ev_signs = np.array([kernels.ERR], np.int64), np.array([sign])
    else:
        ev_kinds = ev_signs = None  # the integrator's specialisation without event code
    pk = P.frozen(p)
    model = specialise(assemble.kernel_model(cfg, coords, p), method)
    kernel = integrator(method)
    compile_s = _warm_up(kernel, pk, model, ev_kinds, dt_out)
    run = _Continuous(cfg, method, cfg.friction.law, p, pk, coords, kernel, model, y0, dt_out, restart, ev_kinds,
                      ev_signs, compile_s, detail, pieces=drift_pieces(cfg))
    if run.pieces is not None:
        run.pk = run.at_origin(0.0)  # the first piece (the torques along the rows read each row's own)
    return run


@dataclass
class _End:
    """Where the chunk loop stopped."""

    status: int
    t: float
    y: np.ndarray
    restarts: int


def _run_chunks(run: _Continuous, keep_from: float | None, stream: _Stream | None):
    """Integrate in chunks of :data:`CHUNK_SPAN` of local time; returns ``(_End, (ts, ys, nout))``, the rows
    not streamed. Ends on: the end time, a failure, the step budget, the output limit, or (estimate
    coordinates) the last e = 0 restart."""
    sim = run.cfg.simulation
    ts, ys = _empty_buffers(kernels.nstates(run.model))
    ts[0], ys[0] = 0.0, run.y0
    nout = 1
    row_limit = max_rows(run.cfg)
    ev_kinds, ev_signs = run.ev_kinds, run.ev_signs
    t, y, h = 0.0, run.y0, 0.0
    origin = 0.0  # global time of the current chunk's local t = 0
    restarts = 0
    t_last = -1.0
    while True:
        t_stop = sim.t_end if origin + CHUNK_SPAN >= sim.t_end else origin + CHUNK_SPAN
        t_stop = min(t_stop, run.next_knot(origin))  # a drift table's knot ends the chunk (its piece's record)
        budget = sim.step_budget - int(run.stats[C.STEPS])
        if budget <= 0:
            return _End(C.TOO_MANY_STEPS, t, y, restarts), (ts, ys, nout)
        n0 = nout
        # chunks that end before keep_from keep no rows (grid output: a grid beyond any time; every
        # step: the chunk's rows are dropped): the steps are the same, the rows a caller does not need
        # are not kept (with a sink every row is written: its rows are streamed, not stored)
        skip = not (stream is not None or keep_from is None or t_stop > keep_from)
        dt_call = NO_OUTPUT if skip and run.dt_out is not None else run.dt_out
        pk = run.at_origin(origin)  # (read by a drifting friction only)
        out = run.kernel(y, t - origin, t_stop - origin, h, pk, run.model, 0.0, sim.rtol, sim.atol, budget,
                         dt_call, -origin, ev_kinds, ev_signs, ts, ys, nout, run.stats, run.prog, origin)
        status, y, h, nout, ts, ys = out.status, out.y, out.h, out.nout, out.ts, out.ys
        if skip:
            nout = n0
        if origin != 0.0:
            ts[n0:nout] += origin
        if nout + (stream.rows if stream is not None else 0) > row_limit:
            # checked per chunk: memory (or the streamed file) stays within the limit plus one chunk
            return _End(C.OUTPUT_FULL, origin + out.t, y, restarts), (ts, ys, nout)
        if stream is not None:  # this call's rows are final: to the sink, and the buffers are reused
            stream.push(ts[:nout], ys[:nout])
            nout = 0
        t = t_stop if status == C.DONE else origin + out.t
        if status == C.DONE and t_stop < sim.t_end:
            origin = t_stop  # next chunk: local time restarts at 0, keeping its resolution
            continue
        if status == C.STEP_TOO_SMALL and out.t > 0.0:
            # the step fell below the resolution of the local time: go on in a new chunk from here
            # (its local time starts at 0 again; a step that fails there too is a real failure)
            origin = t
            continue
        if status == C.EVENT and run.restart and restarts < MAX_RESTARTS:
            # thesis section 3.6: stop at e = 0, restart from the last point before it
            # with a fresh (very small) starting step; if that makes no progress the
            # crossing is by rounding and the e = 0 events are switched off
            restarts += 1
            if t == t_last:
                ev_kinds, ev_signs = np.zeros(0, np.int64), np.zeros(0)  # (the same specialisation)
            t_last = t
            h = 0.0
            continue
        return _End(status, t, y, restarts), (ts, ys, nout)


def _finish(run: _Continuous, end: _End, rows, wall: float, stream: _Stream | None) -> Trajectory:
    """The Trajectory of a finished smooth or switch run (its rows closed with the end point on a grid)."""
    sim = run.cfg.simulation
    status = C.DONE if end.status == C.EVENT and end.t >= sim.t_end else end.status
    if status < 0:
        raise RunError(f"{run.cfg.source}: {run.method} failed at t = {end.t:.6g} s: {C.STATUS_MESSAGES[status]}")
    streamed = {}
    if stream is not None:
        wall -= stream.seconds  # wall_s is the integration alone, as without a sink
        if stream.last_t < sim.t_end:  # grid output: close with the end point
            stream.push(np.array([end.t]), np.array(end.y, float).reshape(1, -1))
        cols = stream.columns()
        streamed = {"transitions": stream.transitions, "rows": stream.rows}
    else:
        ts, ys, nout = rows
        ts, ys = ts[:nout], ys[:nout]
        if ts[-1] < sim.t_end:  # grid output: close with the end point
            ts = np.append(ts, end.t)
            ys = np.vstack([ys, end.y])
        cols = run.columns(ts, ys)
    return _trajectory(
        run.cfg, cols, method=run.method, treatment=run.law, stats=run.stats, status=status, wall_s=wall,
        compile_s=run.compile_s, restarts=end.restarts,
        extra={"internal_coordinates": {v: k for k, v in system.COORDINATES.items()}[run.coords],
               "error_accuracy": sim.error_accuracy if run.coords == system.LOGERR else "n/a", **streamed})


@dataclass
class _ArmRun(_Continuous):
    """A prepared run of an arm's loop (:mod:`fricobs.model.arm`): the chunk loop of the one-link loop with the
    arm's kernel model and parameter array."""

    arm: object = None

    def at_origin(self, origin: float):
        """The parameter array with every joint's time origin set (the array is the kernels' own)."""
        from .model import arm

        arm.set_origin(self.pk, self.model, origin)
        return self.pk

    def columns(self, ts_rows, ys_rows) -> dict[str, np.ndarray]:
        from .model import robot

        n = self.arm.n
        x, e, log10_e = robot.to_layout(ys_rows, n, self.coords, self.arm.records)
        if self.detail:
            tq = robot.torques(ts_rows, ys_rows, self.arm)
            x2 = x[:, n:2 * n]
            mode = np.where(x2 > 0, modes.SLIP_POS, np.where(x2 < 0, modes.SLIP_NEG, modes.STICK)).astype(np.int8)
            mode[tq["stuck"] > 0] = modes.STICK
            tq = {k: tq[k] for k in kernels.TORQUES}
        else:
            tq = {k: np.full((len(ts_rows), n), np.nan) for k in kernels.TORQUES}
            mode = np.zeros((len(ts_rows), n), np.int8)
        return {"t": ts_rows, "x": x, "e": e, "log10_abs_e": log10_e, **tq, "mode": mode}


def _simulate_arm(cfg, method: str, progress=None, detail: bool = True, keep_from: float | None = None,
                  sink=None) -> Trajectory:
    """An arm's loop (docs/arms.md, 'The loop'): the compiled integrators on :mod:`fricobs.model.arm`, in chunks of
    :data:`CHUNK_SPAN` as the one-link loop; ``e``, the torques and the modes have one column per joint."""
    from .model import robot

    a = robot.build(cfg)
    y0 = robot.to_kernel(cfg.simulation.x0, a.n, a.coords)
    model = specialise(a.model, method)
    kernel = integrator(method)
    compile_s = _warm_up(kernel, a.pa, model, None, cfg.simulation.output_dt or None)
    run = _ArmRun(cfg, method, cfg.friction.law, a.pa, a.pa, a.coords, kernel, model, y0,
                  cfg.simulation.output_dt or None, False, None, None, compile_s, detail, arm=a)
    return _run_continuous(run, progress, detail, keep_from, sink)


def _simulate_arm_sampled(cfg, method: str, progress=None, detail: bool = True, sink=None) -> Trajectory:
    """An arm under a digital controller (:mod:`fricobs.integrate.sampled_arm`): the samples and the dense rows
    of the arm alone between them, in one call (the rows are kept in memory; the output limit applies). A
    ``sink`` receives every row and sample when the run is done."""
    from .integrate import sampled_arm
    from .model import arm, robot

    sim, smp = cfg.simulation, cfg.sampling
    a = robot.build(cfg, arm.ESTIMATE)
    n = a.n
    h_s = 1.0 / smp.rate
    n_samples = int(round(sim.t_end / h_s))
    if n_samples < 1:
        raise UserError(f"{cfg.source}: sampling.rate: {smp.rate:g} Hz gives no sample interval in "
                        f"t_end = {sim.t_end:g} s (expected rate * t_end >= 1)")
    noise = np.zeros((n_samples + 1, n))
    if smp.noise > 0.0:  # drawn in order k = 0, 1, ..., joint by joint within a sample
        noise = smp.noise * np.random.default_rng(smp.seed).standard_normal((n_samples + 1, n))
    plant = arm.plant_model(a.model[arm.LAW], n, a.model[arm.NOMINAL] != 0)
    x0 = np.asarray(sim.x0, dtype=float)
    u_max = smp.u_max if smp.u_max is not None else np.inf
    kernel_method = sampled_arm.RADAU5 if method == "radau5" else sampled_arm.DOPRI5
    dt_out = sim.output_dt or 0.0
    prog = np.zeros(1)
    adapt = a.model[arm.ADAPT] == 1

    def call(x_start, k, max_steps):
        x = x_start[:2 * n].copy()
        samples = np.empty((k + 1, sampled_arm.NSAMPLE_COLS, n))
        ts, ys = np.empty(256), np.empty((256, 2 * n))
        ts[0], ys[0] = 0.0, x
        stats = np.zeros(C.NSTATS, np.int64)
        out = sampled_arm.run(x, x_start[2 * n:3 * n].copy(), k, h_s, a.pa, plant, a.model, kernel_method, sim.rtol,
                              sim.atol, max_steps, dt_out, smp.quantization, noise, smp.delay, u_max, samples, ts,
                              ys, 1, stats, prog, max_rows(cfg), x_start[3 * n:].copy() if adapt else None)
        return out, samples, stats

    compile_s = _compile_time(lambda: call(np.full(6 * n if adapt else 3 * n, 1e-3), 1, 10))
    arm.set_origin(a.pa, a.model, 0.0)
    ((status, k, nout, ts, ys), samples, stats), wall = run_timed(lambda: call(x0, n_samples, sim.step_budget), prog,
                                                                   progress, threaded=detail)
    if status < 0:
        raise RunError(f"{cfg.source}: sampled arm ({method}) failed at t = {k * h_s:.6g} s: "
                       f"{C.STATUS_MESSAGES[status]}")
    ts, ys = ts[:nout], ys[:nout]
    S = sampled_arm
    u_applied = samples[:, S.S_U, :].copy()
    if smp.delay == 1:
        u_applied = np.vstack([np.zeros((1, n)), u_applied[:-1]])
    t_k = np.arange(n_samples + 1) * h_s
    held_cols = (S.S_XH, S.S_EH, S.S_THS, S.S_THC) if adapt else (S.S_XH,)  # held between samples
    smp_x = np.hstack([samples[:, S.S_X1, :], samples[:, S.S_X2, :]] + [samples[:, c, :] for c in held_cols])
    samples_out = {"t": t_k, "x": smp_x, "y": samples[:, S.S_Y, :].copy(), "u": samples[:, S.S_U, :].copy(),
                   "u_applied": u_applied, "uc": samples[:, S.S_UC, :].copy(),
                   "compensation": samples[:, S.S_FC, :].copy()}
    # each dense row is held by the sample of the interval [t_k, t_k+1) it ends or lies in
    idx = np.clip(np.searchsorted(t_k, ts, side="left") - 1, 0, n_samples - 1)
    xh = samples[idx, S.S_XH, :]
    x = np.hstack([ys] + [samples[idx, c, :] for c in held_cols])
    e = ys[:, n:] - xh
    u = u_applied[idx]
    fric = np.empty((len(ts), n))
    stuck = np.empty((len(ts), n))
    arm.plant_friction_along(np.ascontiguousarray(ts), np.ascontiguousarray(ys), np.ascontiguousarray(u), a.pa, plant,
                             fric, stuck)
    x2 = ys[:, n:]
    mode = np.where(x2 > 0, modes.SLIP_POS, np.where(x2 < 0, modes.SLIP_NEG, modes.STICK)).astype(np.int8)
    mode[stuck > 0] = modes.STICK
    with np.errstate(divide="ignore"):
        log10_e = np.log10(np.abs(e))
    cols = {"t": ts, "x": x, "e": e, "log10_abs_e": log10_e, "u": u, "uc": samples[idx, S.S_UC, :],
            "friction": fric, "compensation": samples[idx, S.S_FC, :], "mode": mode}
    streamed = {}
    if sink is not None:
        sink.write(cols)
        if hasattr(sink, "write_samples"):
            sink.write_samples(samples_out)
        streamed = {"rows": len(ts), "transitions": int(np.count_nonzero(np.diff(mode.astype(np.int64), axis=0)))}
    return _trajectory(cfg, cols, method=f"{method}+sampled", treatment=cfg.friction.law, stats=stats, wall_s=wall,
                       compile_s=compile_s, coordinates="plant", samples=samples_out,
                       more_stats={"samples": n_samples + 1},
                       extra={"internal_coordinates": "the arm alone [x1, x2] between samples, the controller at "
                              "the samples", "error_accuracy": "n/a", "sampling": smp.model_dump(mode="json"),
                              **streamed})


def _trajectory(cfg, cols: dict, *, method: str, treatment: str, stats, status: int = C.DONE, wall_s: float,
                compile_s: float, coordinates: str | None = None, restarts: int = 0, extra: dict | None = None,
                samples: dict | None = None, more_stats: dict | None = None) -> Trajectory:
    """The one Trajectory builder of every path: the per-row columns ``cols`` (:data:`COLUMNS`), the
    solver's counter array ``stats`` (plus the path's own counters ``more_stats``) and the run's settings
    from ``cfg``."""
    sim = cfg.simulation
    statd = dict(zip(C.STAT_NAMES, (int(v) for v in stats), strict=True))
    statd.update(more_stats or {})
    return Trajectory(
        **cols, method=method, coordinates=sim.coordinates if coordinates is None else coordinates,
        treatment=treatment, rtol=sim.rtol, atol=sim.atol, output_dt=sim.output_dt, stats=statd, status=int(status),
        message=C.STATUS_MESSAGES.get(int(status), ""), wall_s=wall_s, compile_s=compile_s, restarts=restarts,
        extra=extra or {}, samples=samples, layout=system.layout(cfg),
    )


def _compile_time(call) -> float:
    """Seconds a first (compiling or cache-loading) call of a kernel took."""
    t0 = time.perf_counter()
    call()
    return time.perf_counter() - t0


class _Discard:
    """A sink that keeps nothing (an event run that needs only the rows from ``keep_from`` on)."""

    def write(self, cols) -> None:
        pass


EVENT_CHUNK_ROWS = 65536
"""Rows per chunk of an event-treatment run (about 5 MB of columns): a chunk ends at the first phase
boundary :data:`CHUNK_SPAN` on, or at this many rows (inside a phase too: :func:`fricobs.integrate.hybrid.run`
stops and goes on without changing a step). With a sink, memory holds one chunk and the kept rows."""


def _simulate_event(cfg, progress=None, detail: bool = True, keep_from: float | None = None,
                    sink=None) -> Trajectory:
    """Event treatment: exact stick/slip, the mode machine of :mod:`fricobs.integrate.hybrid`, in chunks
    (:data:`EVENT_CHUNK_ROWS`); with a ``sink`` each chunk's rows are written and dropped (:class:`_Stream`,
    ``keep_from`` as in :func:`simulate`), and without one ``keep_from`` drops the rows before it likewise.
    The chunks are the same with and without a sink."""
    from .integrate import hybrid
    sim = cfg.simulation
    p = P.frozen(P.from_config(cfg))
    coords = system.COORDINATES[sim.coordinates]
    xb0 = np.asarray(sim.x0, dtype=float)
    y0 = system.kernel_state(xb0, coords, p)
    dt_out = sim.output_dt or 0.0
    prog = np.zeros(1)
    row_limit = max_rows(cfg)
    model = kernels.loop_model(coords, p[P.MODEL], 1)  # the torques of a row follow its own mode

    def columns(ts, ys, ks) -> dict[str, np.ndarray]:
        tq = torques_along(ts, ys, p, model, ks) if detail else no_torques(len(ts))
        x, e, log10_e = system.to_layout(ys, coords, p)
        return {"t": ts, "x": x, "e": e, "log10_abs_e": log10_e, **tq, "mode": modes.recorded(ks)}

    stream = None
    keep = None if keep_from is None or keep_from <= 0.0 else float(keep_from) - 1e-6 * sim.t_end
    if sink is not None:
        stream = _Stream(sink, keep, columns)
    elif keep is not None:  # a summary run (sweep point): the rows before the window are dropped chunk by chunk
        stream = _Stream(_Discard(), keep, columns)

    def call(y_start, t_end, max_steps, stream):
        ts, ys, ks = np.empty(256), np.empty((256, len(y_start))), np.empty(256, np.int64)
        x1, x2, xh, e = system.split(y_start, coords, p)
        ts[0], ys[0] = 0.0, y_start
        ks[0] = modes.KERNEL_STICK if x2 == 0.0 else system.slip_mode(1.0 if x2 > 0 else -1.0,
                                                                      1.0 if xh >= 0 else -1.0)
        nout = 1
        last_k = ks[0]  # the kernel mode of the last row written (a closing row repeats it)
        stats = np.zeros(C.NSTATS, np.int64)
        counts = np.zeros(hybrid.NCOUNT, np.int64)
        carry, icarry = np.zeros(hybrid.NF), np.zeros(hybrid.NI, np.int64)
        icarry[hybrid.I_WHERE] = hybrid.START
        ystate = np.array([y_start, y_start], float)
        t_pause = CHUNK_SPAN
        while True:
            flushed = stream.rows if stream is not None else 0
            status, t, y, nout, ts, ys, ks = hybrid.run(
                t_end, p, coords, sim.rtol, sim.atol, max_steps, dt_out, ts, ys, ks, nout, stats, counts, prog,
                row_limit - flushed, carry, icarry, ystate, t_pause, max(int(EVENT_CHUNK_ROWS), 1))
            if status == hybrid.PAUSED and nout + flushed > row_limit:
                status = C.OUTPUT_FULL  # checked per chunk: memory (or the file) stays within a chunk of the limit
            if nout > 0:
                last_k = ks[nout - 1]
            if stream is not None and status in (hybrid.PAUSED, C.DONE):
                stream.push(ts[:nout], ys[:nout], ks[:nout])  # final rows: to the sink, the buffers reused
                nout = 0
            if status != hybrid.PAUSED:
                return (status, t, y, nout, ts, ys, ks, last_k), stats, counts
            t_pause = (np.floor(t / CHUNK_SPAN) + 1.0) * CHUNK_SPAN

    compile_s = _compile_time(lambda: call(np.full(len(y0), 1e-3), 1e-6, 10, None))
    ((status, t, y, nout, ts, ys, ks, last_k), stats, counts), wall = run_timed(
        lambda: call(y0, sim.t_end, sim.step_budget, stream), prog, progress, threaded=detail)
    if status < 0:
        raise RunError(f"{cfg.source}: event treatment failed at t = {t:.6g} s: {C.STATUS_MESSAGES[status]}")
    streamed = {}
    if stream is not None:
        wall -= stream.seconds  # wall_s is the integration alone, as without a sink
        if stream.last_t < sim.t_end:  # close with the end point
            stream.push(np.array([sim.t_end]), np.array(y, float).reshape(1, -1), np.array([last_k]))
        cols = stream.columns()
        streamed = {"transitions": stream.transitions, "rows": stream.rows}
    else:
        ts, ys, ks = ts[:nout], ys[:nout], ks[:nout]
        if ts[-1] < sim.t_end:
            ts = np.append(ts, sim.t_end)
            ys = np.vstack([ys, y])
            ks = np.append(ks, ks[-1])
        cols = columns(ts, ys, ks)
    return _trajectory(cfg, cols, method="dopri5+stick", treatment="event", stats=stats, wall_s=wall,
                       compile_s=compile_s, extra=streamed,
                       more_stats={"stick_entries": int(counts[hybrid.N_STICK]),
                                   "reversals": int(counts[hybrid.N_REVERSAL]),
                                   "compensation_switches": int(counts[hybrid.N_COMP]),
                                   "phases": int(counts[hybrid.N_PHASES])})


SAMPLED_CHUNK_SAMPLES = 4096
"""Sample intervals per kernel call of a sampled-data run; a chunk also ends at the first sample after
:data:`EVENT_CHUNK_ROWS` dense rows (:func:`fricobs.integrate.sampled.run` pauses at a sample and goes on
from there without changing a step). With a sink, memory holds one chunk and the kept rows and samples."""


class _Samples:
    """The sample rows of a chunked sampled run: each chunk's block goes to ``write`` (a sink's
    ``write_samples``; None: every block is kept), only the first sample and those from ``keep_from`` on
    (all without it) are kept."""

    def __init__(self, write, keep_from: float | None):
        self.write, self.keep_from = write, keep_from
        self.kept: list[dict] = []
        self.rows = 0

    def push(self, block: dict) -> None:
        if self.write is not None:
            self.write(block)
        sel = np.ones(len(block["t"]), bool) if self.write is None or self.keep_from is None \
            else block["t"] >= self.keep_from
        if self.rows == 0:
            sel[0] = True
        if sel.all():
            self.kept.append(block)
        elif sel.any():
            self.kept.append({k: v[sel] for k, v in block.items()})
        self.rows += len(block["t"])

    def samples(self) -> dict:
        """The kept samples, concatenated column by column (each column's blocks freed as it is done)."""
        out = {}
        for k in list(self.kept[0]):
            parts = [b.pop(k) for b in self.kept]
            out[k] = parts[0] if len(parts) == 1 else np.concatenate(parts)
            del parts
        self.kept = []
        return out


def _simulate_sampled(cfg, method, treatment, progress=None, detail: bool = True, keep_from: float | None = None,
                      sink=None) -> Trajectory:
    """Sampled-data loop (docs/model.md, 'The sampled-data loop') via :mod:`fricobs.integrate.sampled`, in
    chunks of samples (:data:`SAMPLED_CHUNK_SAMPLES`). With a ``sink`` each chunk's dense rows go to
    ``sink.write`` and its samples to ``sink.write_samples`` (a sink without it: the samples are all kept) and
    are dropped, keeping the first row (sample) and those from ``keep_from`` on. The chunks are the same with
    and without a sink."""
    from .integrate import sampled
    sim, smp = cfg.simulation, cfg.sampling
    record = P.from_config(cfg)
    pieces = drift_pieces(cfg)  # a drift table: each chunk runs with its piece's record (below)

    def record_at(t: float) -> tuple:
        return P.frozen(record if pieces is None else P.with_piece(record, _piece_at(pieces, t)))

    p = record_at(0.0)
    h_s = 1.0 / smp.rate
    n = int(round(sim.t_end / h_s))
    if n < 1:
        raise UserError(f"{cfg.source}: sampling.rate: {smp.rate:g} Hz gives no sample interval in "
                        f"t_end = {sim.t_end:g} s (expected rate * t_end >= 1)")
    noise = np.zeros(n + 1)
    if smp.noise > 0.0:
        noise = smp.noise * np.random.default_rng(smp.seed).standard_normal(n + 1)
    kernel_method = sampled.RADAU5 if method == "radau5" else sampled.DOPRI5
    layout = system.layout(cfg)
    lugre = cfg.friction.model == "lugre"
    if lugre:
        plant, plant_layout = kernels.PLANT_LUGRE_MODEL, plant_block.LUGRE_LAYOUT
    else:
        plant = kernels.PLANT_SLIP_POS if treatment == "event" else kernels.plant_model(p[P.MODEL])
        plant_layout = plant_block.LAYOUT
    x0 = np.array([layout.column(sim.x0, name) for name in plant_layout.names])
    xh0 = float(layout.column(sim.x0, "xh"))
    blocks = None  # the thesis's controller; with a full-order observer or integral action:
    if cfg.observer.full or cfg.controller.integral:
        full = cfg.observer.full
        w0 = np.array([layout.column(sim.x0, "xh1"), xh0]) if full else np.zeros(1)
        q0 = float(layout.column(sim.x0, "q")) if "q" in layout else 0.0
        blocks = (w0, q0, bool(full), sampled.observer_matrices(p, h_s, full, smp.observer == "zoh"))
    adapt = None  # the fixed compensation; an adaptive one starts from the config's eh, theta.Fs, theta.Fc:
    if cfg.compensation.adapt is not None:
        adapt = np.array([layout.column(sim.x0, name) for name in ("eh", "theta.Fs", "theta.Fc")])
    u_max = smp.u_max if smp.u_max is not None else np.inf
    zoh = smp.observer == "zoh"
    dt_out = sim.output_dt or 0.0
    prog = np.zeros(1)
    row_limit = max_rows(cfg)
    chunk = max(int(SAMPLED_CHUNK_SAMPLES), 1)
    chunk_rows = max(int(EVENT_CHUNK_ROWS), 1)

    def table(srows, u_applied, k_lo: int) -> dict[str, np.ndarray]:
        """The samples ``k_lo, k_lo + 1, ...`` of the kernel's rows ``srows`` as the samples group has them."""
        cols = {"x1": srows[:, sampled.S_X1], "x2": srows[:, sampled.S_X2], "xh": srows[:, sampled.S_XH],
                "z": srows[:, sampled.S_Z], "xh1": srows[:, sampled.S_XH1], "q": srows[:, sampled.S_Q],
                "eh": srows[:, sampled.S_EH], "theta.Fs": srows[:, sampled.S_THS],
                "theta.Fc": srows[:, sampled.S_THC]}
        return {"t": np.arange(k_lo, k_lo + len(srows)) * h_s,  # the kernel's t_k = k h
                "x": layout.stack(**{name: cols[name] for name in layout.names}),
                "y": srows[:, sampled.S_Y].copy(), "u": srows[:, sampled.S_U].copy(),
                "u_applied": np.array(u_applied, float), "uc": srows[:, sampled.S_UC].copy(),
                "compensation": srows[:, sampled.S_FC].copy()}

    def columns(ts, ys, ks, held: dict, k_lo: int) -> dict[str, np.ndarray]:
        """The dense rows ``ts, ys, ks`` of a chunk; ``held``: the samples from ``k_lo`` on, which hold
        every row's controller values (the sample of the interval ``[t_k, t_k+1)`` the row ends or lies in)."""
        idx = np.clip(np.searchsorted(held["t"], ts, side="left") - 1 + k_lo, 0, n - 1) - k_lo
        hx = held["x"][idx]
        xh = layout.column(hx, "xh")
        u = held["u_applied"][idx]
        fric = np.empty(len(ts))
        ts_c = np.ascontiguousarray(ts, dtype=float)
        if pieces is None:
            sampled.plant_friction(ts_c, np.ascontiguousarray(ys), ks, u, p, fric)
        else:  # each row with the record of its piece
            for rows, pk in _rows_by_piece(pieces, record, ts_c):
                part = np.empty(int(rows.sum()))
                sampled.plant_friction(ts_c[rows], np.ascontiguousarray(ys[rows]), np.ascontiguousarray(ks[rows]),
                                       np.ascontiguousarray(u[rows]), pk, part)
                fric[rows] = part
        if layout == system.LAYOUT:
            x = system.with_held_estimate(ys, xh)
        else:
            held_x = {name: layout.column(hx, name) for name in ("xh", "xh1", "q", "eh", "theta.Fs", "theta.Fc")
                      if name in layout}
            x = layout.stack(**{nm: plant_layout.column(ys, nm) for nm in plant_layout.names}, **held_x)
        e = system.observer_error(x, layout)
        if treatment == "event":
            mode = modes.recorded_sampled(ks, layout.column(x, "x2"))
        else:
            mode = _modes_continuous(x, u, p, treatment, layout)
        with np.errstate(divide="ignore"):
            log10_e = np.log10(np.abs(e))
        return {"t": ts, "x": x, "e": e, "log10_abs_e": log10_e, "u": u, "uc": held["uc"][idx],
                "friction": fric, "compensation": held["compensation"][idx], "mode": mode}

    keep = None if keep_from is None or keep_from <= 0.0 else float(keep_from) - 1e-6 * sim.t_end
    # without a sink every row and sample is kept (the same chunks)
    stream = _Stream(sink if sink is not None else _Discard(), keep if sink is not None else None, columns)
    samples_out = _Samples(getattr(sink, "write_samples", None) if sink is not None else None, keep)

    def call(x_start, n_samples, max_steps, noise_k, stream, samples_out, k_chunk):
        x = x_start.copy()
        srows = np.empty((min(k_chunk, n_samples) + 1, sampled.NSAMPLE_COLS))
        ts, ys, ks = np.empty(256), np.empty((256, len(x_start))), np.empty(256, np.int64)
        ts[0], ys[0] = 0.0, x_start
        ks[0] = modes.KERNEL_STICK if (treatment == "event" and x_start[1] == 0.0) else modes.KERNEL_CONTINUOUS
        nout = 1
        stats = np.zeros(C.NSTATS, np.int64)
        carry = np.zeros(sampled.NCARRY)
        k0 = 0
        prev = None  # the sample before the chunk's first (rows at the chunk's start are held by it)
        while True:
            k_stop = k0 + k_chunk
            if pieces is not None:  # a drift table's knot: the chunk pauses at the first sample from it on
                k_stop = min(k_stop, int(math.ceil(_piece_at(pieces, k0 * h_s)[1] / h_s - 1e-9)))
            status, k, nout, ts, ys, ks = sampled.run(
                x, xh0, n_samples, h_s, record_at(k0 * h_s), plant, kernel_method, sim.rtol, sim.atol, max_steps,
                dt_out, zoh, smp.quantization, noise_k, smp.delay, u_max, srows, ts, ys, ks, nout, stats, prog,
                row_limit - stream.rows, blocks, carry, k_stop, chunk_rows, adapt)
            if status not in (sampled.PAUSED, C.DONE):
                return status, k, stats
            rows = srows[:k - k0 + 1]
            u_computed = rows[:, sampled.S_U]
            if smp.delay == 0:
                u_applied = u_computed
            else:
                u_applied = np.concatenate([[0.0 if prev is None else float(prev["u"][-1])], u_computed[:-1]])
            block = table(rows, u_applied, k0)
            held = block if prev is None else {name: np.concatenate([prev[name][-1:], v])
                                               for name, v in block.items()}
            stream.push(ts[:nout], ys[:nout], ks[:nout], held, k0 if prev is None else k0 - 1)
            nout = 0
            if status == C.DONE:
                samples_out.push(block)
                return status, k, stats
            # sample k is computed again by the next chunk (which starts there): this one's samples end before it
            block = {name: v[:-1] for name, v in block.items()}
            samples_out.push(block)
            prev, k0 = block, k

    compile_s = _compile_time(lambda: call(np.full(len(x0), 1e-3), 2, 10, np.zeros(3),
                                           _Stream(_Discard(), None, columns), _Samples(None, None), 1))
    (status, k, stats), wall = run_timed(lambda: call(x0, n, sim.step_budget, noise, stream, samples_out, chunk),
                                         prog, progress, threaded=detail)
    if status < 0:
        raise RunError(f"{cfg.source}: sampled loop ({method}) failed at t = {k * h_s:.6g} s: "
                       f"{C.STATUS_MESSAGES[status]}")
    wall -= stream.seconds  # wall_s is the integration alone
    streamed = {}
    if sink is not None:
        streamed = {"transitions": stream.transitions, "rows": stream.rows}
    return _trajectory(
        cfg, stream.columns(), method=f"{method}+sampled", treatment=treatment, stats=stats, wall_s=wall,
        compile_s=compile_s, coordinates="plant", samples=samples_out.samples(), more_stats={"samples": n + 1},
        extra={"internal_coordinates": f"plant [{', '.join(plant_layout.names)}], controller at the samples",
               "error_accuracy": "n/a",
               "sampling": smp.model_dump(mode="json"), **streamed})

"""Human-readable summaries (rich) and machine-readable output (JSON).

Results go to stdout, messages to stderr, so ``--json | jq`` works.
"""

from __future__ import annotations

import contextlib
import json
import sys
import threading
import time

from ._format import fmt, plain


class _Console:
    """A rich console made on first use: a command that prints JSON only never imports rich (about
    40 ms of a warm command's start). Attribute access goes to the console."""

    def __init__(self, stderr: bool):
        self._stderr = stderr
        self._console = None

    @property
    def console(self):
        if self._console is None:
            from rich.console import Console

            # no emoji codes (":b:" in a user's --map text is not a letter B), no highlighting
            self._console = Console(stderr=self._stderr, highlight=False, emoji=False)
        return self._console

    def __getattr__(self, name):
        return getattr(self.console, name)


out = _Console(stderr=False)
err = _Console(stderr=True)


def escape(text: str) -> str:
    """rich's markup escape (rich imported on first use)."""
    from rich.markup import escape as rich_escape

    return rich_escape(text)


def Table(*args, **kwargs):  # noqa: N802  (stands in for rich's class)
    """A rich table (rich imported on first use)."""
    from rich.table import Table as RichTable

    return RichTable(*args, **kwargs)


def print_json(obj: dict) -> None:
    sys.stdout.write(json.dumps(plain(obj), indent=2) + "\n")
    sys.stdout.flush()


def print_errors(lines: list[str]) -> None:
    for line in lines:
        err.print(f"[bold red]error:[/] {escape(line)}", markup=True, soft_wrap=True)


def critical_gain_table(res, cfg) -> None:
    pos, neg = cfg.friction.sides()
    table = Table(title=f"Critical observer gain (3.13): {cfg.name} ({res.model})")
    table.add_column("side")
    for name in ("Fs [Nm]", "Fc [Nm]", "vs [rad/s]", "beta", "eta_beta", "L_c [1/s]"):
        table.add_column(name, justify="right")
    exact = res.L_c_exact is not None
    if exact:
        table.add_column("L_c exact [1/s]", justify="right")
    rows = [("positive", pos, res.eta_beta_positive, res.L_c_positive, res.L_c_exact_positive),
            ("negative", neg, res.eta_beta_negative, res.L_c_negative, res.L_c_exact_negative)]
    for label, s, eb, lc, lx in rows:
        cells = [label, fmt(s.Fs), fmt(s.Fc), fmt(s.vs), fmt(s.beta), fmt(eb), f"{lc:.4f}"]
        if exact:
            cells.append(f"{lx:.4f}")
        table.add_row(*cells)
    out.print(table)
    out.print(f"observer b = {fmt(res.b_obs)} Nms/rad;  L_c = max(L_c+, L_c-) = {res.L_c:.4f} 1/s")
    if res.observer == "full":
        out.print(f"full-order observer: l1 = {fmt(res.l1)} 1/s, l2 = {fmt(res.l2)} 1/s^2; effective gain "
                  f"l2/l1 (a necessary bound):")
    out.print(f"L = {fmt(res.L)} 1/s,  margin L - L_c = {res.margin:+.4f} 1/s"
              + (f",  L - L_c_exact = {res.exact_margin:+.4f} 1/s" if exact else ""))
    colour = "green" if res.observer_error_stable else "yellow"
    out.print(f"[{colour}]{res.verdict}[/]")


class _LazyBar:
    """A rich progress bar on stderr that appears on its first :meth:`start` and is stopped at the end.

    :meth:`start` (from the run's worker or a timer thread) and :meth:`close` (the main thread, also while a
    signal ends the command) hold one lock, and a closed bar never starts: a run still reporting from its
    worker after the command was interrupted cannot start a bar the main thread is stopping."""

    def __init__(self):
        self.bar = None
        self.task = None
        self.closed = False
        self._lock = threading.Lock()

    def start(self, *columns, **task) -> None:
        from rich.progress import Progress

        with self._lock:
            if self.closed or self.bar is not None:
                return
            bar = Progress(*columns, console=err.console, transient=True)
            bar.start()
            self.task = bar.add_task("", **task)
            self.bar = bar

    def update(self, **values) -> None:
        if self.bar is not None:
            self.bar.update(self.task, **values)

    def close(self) -> None:
        with self._lock:
            self.closed = True
            if self.bar is not None:
                self.bar.stop()


@contextlib.contextmanager
def _lazy_bar(enabled: bool, make_update):
    """Yield ``make_update(bar)`` (None when disabled), and stop the bar if it was started."""
    if not enabled:
        yield None
        return
    holder = _LazyBar()
    try:
        yield make_update(holder)
    finally:
        holder.close()


COMPILING = "compiling the kernels (first run only)"


@contextlib.contextmanager
def progress_bar(t_end: float, enabled: bool = True, delay: float = 1.0):
    """A context yielding a callback ``progress(t)``; a bar appears on stderr after ``delay`` s (rich is
    imported then: a short run never imports it). If the run has not reported a time by then, the
    engine is still compiling its kernels (the first run after an install or a change of the numerics):
    the bar says so, instead of standing at t = 0, until the run's first report."""
    start = time.perf_counter()
    lock = threading.Lock()
    started = threading.Event()  # the run has reported a time: compilation is over

    def show(holder, label: str) -> None:
        from rich.progress import BarColumn, TextColumn, TimeElapsedColumn

        holder.start(TextColumn("{task.fields[label]}"), BarColumn(), TextColumn("t = {task.completed:.3g} s"),
                     TimeElapsedColumn(), total=t_end, label=label)

    def make(holder):
        def update(t: float) -> None:
            started.set()
            with lock:
                if holder.bar is None:
                    if time.perf_counter() - start < delay:
                        return
                    show(holder, "simulating")
                holder.update(completed=min(t, t_end), label="simulating")

        def compiling() -> None:
            with lock:
                if holder.bar is None and not started.is_set():
                    show(holder, COMPILING)

        timers.append(threading.Timer(delay, compiling))
        timers[0].daemon = True
        timers[0].start()
        return update

    timers: list[threading.Timer] = []
    with _lazy_bar(enabled, make) as update:
        try:
            yield update
        finally:
            for timer in timers:
                timer.cancel()
            with lock:  # a timer that fired meanwhile shows nothing more
                started.set()


def arm_gain_table(res, cfg) -> None:
    """``critical-gain`` of an arm: per joint the config's L, the naive bound and d; then the common bound."""
    table = Table(title=f"Critical observer gain of an arm: {cfg.name} ({res.model}; {res.positions} positions)")
    for col in ("joint", "L [1/s]", "naive L_c (3.13), min M_ii [1/s]", "d [Nms/rad]", "at the worst position"):
        table.add_column(col, justify="right")
    for j in cfg.joint_names:
        table.add_row(escape(j), fmt(res.L_joints[j]), f"{res.L_c_naive[j]:.4g}", f"{res.d[j]:.4g}",
                      f"{res.worst_position[j]:.3g}")
    out.print(table)
    out.print(f"L_c = {res.L_c:.6g} 1/s (a common gain above it: the observer error decays near rest at every "
              f"position); the config's smallest L = {fmt(res.L)}, margin {res.margin:+.4g} 1/s")
    out.print(f"naive rule (3.13) per joint: {'met' if res.meets_naive else 'not met'}; the sufficient condition "
              f"sym(M L) - D > 0 with the config's gains: smallest eigenvalue {res.weakest_eigenvalue:.4g}")
    if res.set_point:
        sp = res.set_point
        out.print(escape(f"at the set point q_ref: L_c = {sp['L_c']:.6g} 1/s, set by joint {sp['setting_joint']} "
                         f"(without its friction {sp['without'][sp['setting_joint']]:.4g} 1/s)"))
    colour = "green" if res.observer_error_stable else "yellow"
    out.print(f"[{colour}]{escape(res.verdict)}[/]")


def arm_equilibrium_table(res, cfg) -> None:
    """``equilibrium-set`` of an arm: per joint its set point and the extremes of the position error and of the
    estimate over the rest set; then the rest points, the set point's membership and the map."""
    table = Table(title=escape(f"Rest set of an arm: {cfg.name} ({res.model}; gravity {res.gravity})"))
    for col in ("joint", "q_ref", "error min", "error max", "xh min", "xh max", "r", "L"):
        table.add_column(col, justify="right")
    for j in cfg.joint_names:
        table.add_row(escape(j), fmt(res.q_ref[j]), f"{res.error_min[j]:.6g}", f"{res.error_max[j]:.6g}",
                      f"{res.xh_min[j]:.4g}", f"{res.xh_max[j]:.4g}", fmt(res.r[j]), fmt(res.L[j]))
    out.print(table)
    out.print("error: the position error x1 - q_ref at rest (rad, m for a prismatic joint); xh: the estimate (rad/s)")
    points = "; ".join(", ".join(f"{j} {v:.6g}" for j, v in p.items()) for p in res.rest_points)
    unique = "" if res.unique_rest_point else " (N1 + dg/dq is not positive definite everywhere: every one searched)"
    out.print(escape(f"rest point{'s' if len(res.rest_points) > 1 else ''} (xh = 0): {points}{unique}"))
    held = "a rest state" if res.contains_set_point else "not a rest state"
    out.print(f"the set point is {held} (largest |h| - Fs there {res.set_point_margin:.4g} Nm)")
    if res.map is not None:
        out.print(f"map: {res.map['points']} x {res.map['points']} position errors, {100 * res.map['fraction']:.3g}% "
                  "of them at rest")
    search = res.search
    out.print(f"{search['positions']} positions tested ({search['at_rest']} at rest), {search['refined']} "
              f"refined ({search['vertices']} at a vertex of the conditions)")
    if res.output:
        out.print(escape(f"written {res.output}"))
    out.print(f"[{'green' if res.empty else 'yellow'}]{escape(res.note)}[/]")


def arm_table(res: dict, cfg) -> None:
    """``simulate``'s summary of an arm: a row per joint, then the run."""
    names = cfg.joint_names
    n = len(names)
    title = (f"fricobs simulate: {cfg.name} (an arm of {n} joint{'s' if n > 1 else ''}, {cfg.plant.kind}; "
             f"{cfg.friction.label}; r={fmt(cfg.compensation.r)})")
    table = Table(title=title)
    for col in ("joint", "x1 (set point)", "x2", "xh", "e", "verdict", "rest error", "period"):
        table.add_column(col)
    x = res["final_state"]
    q_ref = cfg.q_ref()
    for i, j in enumerate(names):
        st = res["joints"][j]
        table.add_row(escape(j), f"{x[i]:.6g} ({q_ref[i]:g})", f"{x[n + i]:.3g}", f"{x[2 * n + i]:.3g}",
                      f"{res['final_error'][i]:.3g}", st["classification"],
                      "-" if st["steady_state_error"] is None else f"{st['steady_state_error']:.4g}",
                      "-" if st["period"] is None else f"{st['period']:.6g} s")
    out.print(table)
    rows = [
        ("the arm", res["classification"] + ("" if res["period"] is None else f", period {res['period']:.6g} s")),
        ("stick/slip transitions", str(res["transitions"])),
        ("method", f"{res['method']} in {res['coordinates']} coordinates, rtol={res['rtol']:g}, atol={res['atol']:g}"),
        ("steps (rejected)", f"{res['steps']} ({res['solver'].get('rejected_steps', 0)})"),
        ("wall time", f"{res['wall_s'] * 1e3:.3g} ms (compile/cache load {res['compile_s']:.3g} s)"),
        ("output", res["output"]),
    ]
    summary = Table(show_header=False)
    summary.add_column("", style="bold")
    summary.add_column("")
    for k, v in rows:
        summary.add_row(escape(k), escape(v))
    out.print(summary)


def simulation_table(res: dict, cfg) -> None:
    if cfg.plant.arm:
        return arm_table(res, cfg)
    fr = cfg.friction
    title = (f"fricobs simulate: {cfg.name} ({fr.label}; n1={fmt(cfg.controller.n1)}, n2={fmt(cfg.controller.n2)}, "
             f"L={fmt(cfg.observer.L)}, r={fmt(cfg.compensation.r)})")
    table = Table(title=title, show_header=False)
    table.add_column("", style="bold")
    table.add_column("")
    from .model.layout import from_names

    layout = from_names(res.get("states") or ["x1", "x2", "xh"])
    names = layout.names
    state = ", ".join(f"{v:.6g} {s.unit}".rstrip() for s, v in zip(layout, res["final_state"], strict=True))
    rows = [
        (f"final state [{', '.join(names)}]", f"[{state}] at t = {res['t_end']:g} s"),
        ("final |e|", f"{abs(res['final_error']):.3e} rad/s"),
        ("classification", res["classification"]),
        ("steady-state position error", "-" if res["steady_state_error"] is None
         else f"{res['steady_state_error']:.6g} rad"),
        ("period", "-" if res["period"] is None else f"{res['period']:.6g} s"),
        ("stick/slip transitions", str(res["transitions"])),
        ("method", f"{res['method']} in {res['coordinates']} coordinates, rtol={res['rtol']:g}, atol={res['atol']:g}"),
        ("steps (rejected)", f"{res['steps']} ({res['solver'].get('rejected_steps', 0)})"),
        ("rhs evaluations", str(res["rhs_evals"])),
        ("wall time", f"{res['wall_s'] * 1e3:.3g} ms (compile/cache load {res['compile_s']:.3g} s)"),
        ("output", res["output"]),
    ]
    for k, v in rows:
        table.add_row(escape(k), escape(v))  # "[x1, x2, xh]" is text, not a style tag
    out.print(table)


def equilibrium_table(res, cfg) -> None:
    table = Table(title=f"Equilibrium set (5.8)-(5.10): {cfg.name} ({res.model}, L={fmt(res.L)}, r={fmt(res.r)})")
    table.add_column("interval of xh [rad/s]")
    table.add_column("x1 = -(b + L J + n2)/n1 xh [rad]")
    for lo, hi in res.intervals:
        table.add_row(f"[{lo:.6g}, {hi:.6g}]", f"[{-res.x1_per_xh * hi:.6g}, {-res.x1_per_xh * lo:.6g}]")
    out.print(table)
    if res.empty:
        out.print("[green]The set reduces to the origin: zero steady-state error.[/]")
    else:
        out.print(f"xh in [{res.xh_min:.6g}, {res.xh_max:.6g}] rad/s, x1 in [{res.x1_min:.6g}, {res.x1_max:.6g}] rad")
        out.print(f"[yellow]{res.note}[/]")


def stability_table(res, cfg) -> None:
    table = Table(title=f"Local stability of the origin (5.2): {cfg.name} (eps={fmt(cfg.friction.eps)}, "
                        f"L={fmt(cfg.observer.L)}, r={fmt(res.r)})")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    for i, (re, im) in enumerate(res.eigenvalues, 1):
        table.add_row(f"lambda_{i}", f"{re:.6g} {im:+.6g}i")
    for k in ("a", "b", "c"):
        table.add_row(f"Routh {k}", f"{res.routh[k]:.8g}")
    table.add_row("a b - c", f"{res.routh['a'] * res.routh['b'] - res.routh['c']:.6g}")
    table.add_row("r_b (5.6)", f"{res.r_hopf:.7f}")
    table.add_row("r_b (root of max Re lambda)", f"{res.r_hopf_numeric:.7f}")
    table.add_row("b4 / L (eps -> inf limit)", f"{res.b4_over_L:.7f}")
    table.add_row("lambda_1,2 at r_b", f"0 +/- {res.omega_hopf:.6g}i")
    table.add_row("lambda_3 at r_b", f"{res.lambda3_hopf:.6g}")
    out.print(table)
    verdict = "locally asymptotically stable" if res.stable else "unstable"
    out.print(f"[{'green' if res.stable else 'red'}]origin {verdict} at r = {fmt(res.r)}; Hopf bifurcation at "
              f"r_b = {res.r_hopf:.6f}[/]")


def loop_stability_table(res, cfg) -> None:
    """The origin of a composed smooth loop (:func:`fricobs.analysis.stability.loop_stability`)."""
    table = Table(title=escape(f"Local stability of the origin: {cfg.name} ({cfg.friction.label}; states "
                               f"[{', '.join(res.states)}], r={fmt(res.r)})"))
    table.add_column("quantity")
    table.add_column("value", justify="right")
    for i, (re, im) in enumerate(res.eigenvalues, 1):
        table.add_row(f"lambda_{i}", f"{re:.6g} {im:+.6g}i")
    table.add_row("r_b (root of max Re lambda)", "none in [0, 5]" if res.r_hopf is None else f"{res.r_hopf:.7f}")
    if res.r_hopf is not None:
        table.add_row("r_b (Routh-Hurwitz, bisected)", fmt(res.r_hopf_numeric))
        table.add_row("critical pair at r_b", f"0 +/- {res.omega_hopf:.6g}i")
        table.add_row("largest other Re lambda at r_b", fmt(res.lambda3_hopf))
    out.print(table)
    verdict = "locally asymptotically stable" if res.stable else "unstable"
    hopf = "no Hopf value in [0, 5]" if res.r_hopf is None else f"Hopf bifurcation at r_b = {res.r_hopf:.6f}"
    out.print(f"[{'green' if res.stable else 'red'}]origin {verdict} at r = {fmt(res.r)}; {hopf}[/]")


def gain_map_summary(payload: dict) -> None:
    (k0, v0), (k1, v1) = payload["axes"].items()
    out.print(f"gain map max |x1*| over {k0} in [{v0[0]:g}, {v0[-1]:g}] ({len(v0)}) x {k1} in "
              f"[{v1[0]:g}, {v1[-1]:g}] ({len(v1)}): {payload['x1_max_min']:.4g} .. {payload['x1_max_max']:.4g} rad")
    out.print(f"written {payload['output']}" + (f" and {payload['figure']}" if payload.get("figure") else ""))


def lyapunov_summary(payload: dict, cfg) -> None:
    table = Table(title=f"Observer-error Lyapunov regions dV/dt > 0: {cfg.name} ({cfg.friction.label})")
    table.add_column("L [1/s]", justify="right")
    table.add_column("grid points with dV/dt > 0", justify="right")
    for L, frac in zip(payload["L"], payload["positive_fraction"], strict=True):
        table.add_row(fmt(L), f"{100 * frac:.3g} %")
    out.print(table)
    out.print(f"bound (L_c, or exact from inf f' for smooth) = {payload['bound']:.4f} 1/s; smallest listed L with "
              f"no region: grid {fmt(payload['L_empty_grid'])}, analytic {fmt(payload['L_empty_analytic'])}")
    out.print(f"written {payload['output']}" + (f" and {payload['figure']}" if payload.get("figure") else ""))


def sweep_progress_bar(enabled: bool = True):
    """A context yielding a callback ``progress(done, total)``: points done, rate and ETA on stderr."""
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    def make(holder):
        state = {}

        def update(done: int, total: int) -> None:
            if holder.bar is None:
                holder.start(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(), TextColumn("points"),
                             TextColumn("{task.fields[rate]}"), TimeElapsedColumn(), TextColumn("ETA"),
                             TimeRemainingColumn(), total=total, completed=done, rate="")
                state.update(start=time.perf_counter(), first=done)
                return
            elapsed = time.perf_counter() - state["start"]
            rate = (done - state["first"]) / elapsed if elapsed > 0 else 0.0
            holder.update(completed=done, rate=f"{rate:.3g} points/s")

        return update

    return _lazy_bar(enabled, make)


def sweep_summary(payload: dict, counts: dict) -> None:
    table = Table(title=f"fricobs sweep: {payload['output']}", show_header=False)
    table.add_column("", style="bold")
    table.add_column("")
    table.add_row("points", f"{payload['points']} ({payload['ran']} run now, {payload['resumed']} from the journal)")
    table.add_row("failed", str(payload["failed"]))
    table.add_row("classification", ", ".join(f"{k} {v}" for k, v in counts.items() if v) or "-")
    table.add_row("executor", f"{payload['executor'] or '-'} ({payload['workers']} workers)")
    table.add_row("wall time", f"{payload['wall_s']:.3g} s (+ {payload['startup_s']:.3g} s start-up)")
    table.add_row("output", f"{payload['output']}, {payload['csv']}, {payload['markdown']}")
    out.print(table)


def continuation_progress_bar(max_points: int, parameter: str, enabled: bool = True):
    """A context yielding a callback ``progress(points, value)`` for ``fricobs continue``: a bar on stderr."""
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn

    def make(holder):
        def update(points: int, value: float) -> None:
            if holder.bar is None:
                holder.start(TextColumn("continuation"), BarColumn(), MofNCompleteColumn(), TextColumn("points"),
                             TextColumn(f"{escape(parameter)} = {{task.fields[value]}}"), TimeElapsedColumn(),
                             total=max_points, value="")
            holder.update(completed=points, value=f"{value:.9g}")

        return update

    return _lazy_bar(enabled, make)


def continuation_table(payload: dict, cfg) -> None:
    """Special points of a branch of periodic orbits (``fricobs continue``; Table 5.2)."""
    par = payload["parameter"]
    table = Table(title=f"fricobs continue: {cfg.name} ({cfg.friction.label}; n1={fmt(cfg.controller.n1)}, "
                        f"n2={fmt(cfg.controller.n2)}, L={fmt(cfg.observer.L)}), parameter {par}")
    table.add_column("special point")
    table.add_column(par, justify="right")
    table.add_column("period [s]", justify="right")
    table.add_column("max x1 [rad]", justify="right")
    table.add_column("check", justify="right")
    for h in payload["hopf"]:
        check = "-"
        if h.get("branch_limit") is not None:
            check = f"branch limit {h['branch_limit']:.10f}"
        kind = "Hopf" + (" (subcritical)" if h.get("subcritical") else "")
        table.add_row(kind, f"{h['value']:.10f}", fmt(h["period"], 8), "0", check)
    for f in payload["folds"]:
        check = f"Brent spread {fmt(f.get('converged'), 2)}"
        if f.get("shooting_r") is not None:
            check += f"; shooting {f['shooting_r']:.10f} (differs {f['methods_differ']:.1e})"
        table.add_row("fold (LPC)", f"{f['value']:.10f}", fmt(f["period"], 8), fmt(f["x1_max"], 8), check)
    for s in payload["other_special_points"]:
        table.add_row(s["kind"].replace("_", " "), f"{s['value']:.10f}", fmt(s["period"], 8), fmt(s["x1_max"], 8),
                      "interpolated")
    out.print(table)
    if cfg.plant.arm:
        out.print(f"an arm: max x1 is joint {cfg.joint_names[0]}'s, about its set point (x1 - q_ref)")
    for f in payload["folds"]:
        if f.get("joints"):
            shown = ", ".join(f"{name} {fmt(j['amplitude'], 4)}" for name, j in f["joints"].items())
            out.print(f"fold at {par} = {f['value']:.10f}: amplitude of each joint [rad] {shown}", markup=False)
    lo, hi = payload["value_range"]
    out.print(f"{payload['points']} points ({payload['stable_points']} stable), {par} in [{lo:.9g}, {hi:.9g}]; "
              f"stopped: {payload['stop']}; {payload['wall_s']:.3g} s")
    poor = payload["poor_points"]
    out.print(f"largest distance of the trivial Floquet multiplier from 1: "
              f"{payload['max_trivial_multiplier_error']:.1e}"
              + (f" ([yellow]{len(poor)} poorly resolved points[/])" if poor else ""))
    for m in payload["messages"]:
        err.print(escape(m), markup=True, soft_wrap=True)
    out.print(f"written {payload['output']}" + (f" and {payload['figure']}" if payload.get("figure") else ""),
              markup=False, soft_wrap=True)

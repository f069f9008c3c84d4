"""Human-readable summaries (rich) and machine-readable output (JSON).

Results go to stdout, messages to stderr, so ``--json | jq`` works.
"""

from __future__ import annotations

import json
import math
import sys

from rich.console import Console
from rich.table import Table

out = Console(highlight=False)
err = Console(stderr=True, highlight=False)


def _clean(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if hasattr(value, "item") and callable(value.item):  # numpy scalars
        return _clean(value.item())
    return value


def print_json(obj: dict) -> None:
    sys.stdout.write(json.dumps(_clean(obj), indent=2) + "\n")
    sys.stdout.flush()


def print_errors(lines: list[str]) -> None:
    for line in lines:
        err.print(f"[bold red]error:[/] {line}", markup=True, soft_wrap=True)


def fmt(x, digits: int = 6) -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    return str(x)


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
    out.print(f"L = {fmt(res.L)} 1/s,  margin L - L_c = {res.margin:+.4f} 1/s"
              + (f",  L - L_c_exact = {res.exact_margin:+.4f} 1/s" if exact else ""))
    colour = "green" if res.observer_error_stable else "yellow"
    out.print(f"[{colour}]{res.verdict}[/]")

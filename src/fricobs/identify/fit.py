"""Fit the Stribeck curve (2.2) plus viscous friction per side (thesis section 2.4, Table 2.1).

At a constant velocity ``v`` the mean torque is the friction ``g(v) sgn(v) + b v`` with

    g(v) = Fc + (Fs - Fc) exp(-(|v|/vs)^beta),   beta >= 1.

Each side (``v > 0``, ``v < 0``) is fitted on its own, as in the thesis, on ``y = sgn(v) torque`` against
``|v|``, by bounded nonlinear least squares (:func:`scipy.optimize.least_squares`, trust-region reflective),
which implements the bound ``beta >= 1`` the thesis could not ("manually varied"). The parameters are
``(Fc, dF = Fs - Fc, vs, b, beta)`` with ``dF >= 0`` so that ``Fs >= Fc`` is a box bound too. ``Fs`` is
the mean break-away torque of the side when break-away ramps are given, else fitted.

Uncertainty: the covariance ``s^2 (J^T J)^-1`` of the linearised problem at the solution, with
``s^2 = SSR / (n - p)`` and ``J`` the Jacobian of the residuals; 95 % intervals from Student's t with
``n - p`` degrees of freedom. For ``Fs`` from break-away ramps: the standard error of the mean of the
ramps (widened to the ramp's torque resolution when it is given). A parameter that sits on its bound
(``beta = 1``) or whose interval is wider than itself is reported as not identifiable from the data.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import t as student_t

from ..errors import UserError
from .data import Breakaway, Steady

PARAMS = ("Fs", "Fc", "vs", "b", "beta")
CONFIDENCE = 0.95
BETA_MAX = 10.0  # upper bound of beta in the fit (the literature's range is 0.5 - 2)
SIDES = ("positive", "negative")


@dataclass
class SideFit:
    """One side's fitted parameters (``values``), standard errors, 95 % intervals, residual, warnings."""

    side: str
    values: dict
    errors: dict  # standard errors (None: not available)
    intervals: dict  # [lo, hi] 95 %
    fitted: list  # which parameters were fitted (others: fixed or from break-away ramps)
    points: int
    rms_residual: float
    velocity_range: list  # [min |v|, max |v|], rad/s
    warnings: list = field(default_factory=list)
    correlation: list | None = None  # of the fitted parameters, in the order of ``fitted``
    breakaway: dict | None = None  # Fs from ramps: their number, standard deviation (Table 2.1's sigma), relative
    data_velocity: np.ndarray | None = field(default=None, repr=False)  # |v| of the side's points, rad/s
    data_torque: np.ndarray | None = field(default=None, repr=False)  # sgn(v) torque, Nm

    def as_dict(self) -> dict:
        d = asdict(self)
        d.pop("data_velocity")
        d.pop("data_torque")
        for k in PARAMS:  # JSON keys: Fs, Fc, ... and Fs_error, ... beside them
            d[k] = self.values[k]
            d[f"{k}_error"] = self.errors[k]
            d[f"{k}_interval"] = self.intervals[k]
        return d

    def curve(self, v: np.ndarray) -> np.ndarray:
        """The fitted friction at ``|v|`` on this side (positive numbers), Nm."""
        p = self.values
        return model(np.abs(v), p["Fs"], p["Fc"], p["vs"], p["b"], p["beta"])


@dataclass
class Identification:
    """Both sides, the average column of Table 2.1 and the overall RMS residual."""

    positive: SideFit | None
    negative: SideFit | None
    rms_residual: float
    source: dict

    @property
    def sides(self) -> list[SideFit]:
        return [s for s in (self.positive, self.negative) if s is not None]

    def average(self) -> dict:
        """Table 2.1's average column: the mean of the two sides (one side: that side)."""
        sides = self.sides
        return {k: float(np.mean([s.values[k] for s in sides])) for k in PARAMS}

    @property
    def warnings(self) -> list[str]:
        return [f"{s.side}: {w}" for s in self.sides for w in s.warnings]

    def friction_sets(self) -> dict:
        """``{"positive": {...}, "negative": {...}}`` for a config (one side: both sets equal to it)."""
        pos = self.positive or self.negative
        neg = self.negative or self.positive
        return {"positive": {k: float(pos.values[k]) for k in PARAMS},
                "negative": {k: float(neg.values[k]) for k in PARAMS}}

    def as_dict(self) -> dict:
        return {"positive": self.positive.as_dict() if self.positive else None,
                "negative": self.negative.as_dict() if self.negative else None,
                "average": self.average(), "rms_residual": self.rms_residual, "warnings": self.warnings,
                "confidence": CONFIDENCE, "source": self.source}


def model(v, Fs, Fc, vs, b, beta):
    """``g(v) + b v`` at ``v >= 0`` (2.2), Nm."""
    return Fc + (Fs - Fc) * np.exp(-((v / vs) ** beta)) + b * v


def _jacobian(v, Fc, dF, vs, b, beta, fs_fixed: bool):
    """d model / d (Fc, dF, vs, b, beta), or / d (Fc, vs, b, beta) when Fs is fixed (dF = Fs - Fc)."""
    s = v / vs
    sb = s**beta
    ex = np.exp(-sb)
    with np.errstate(divide="ignore", invalid="ignore"):
        logs = np.where(s > 0, np.log(np.where(s > 0, s, 1.0)), 0.0)
    d_vs = dF * ex * sb * beta / vs
    d_beta = -dF * ex * sb * logs
    if fs_fixed:
        return np.column_stack([1.0 - ex, d_vs, v, d_beta])
    return np.column_stack([np.ones_like(v), ex, d_vs, v, d_beta])


def _start(v, y, beta_fixed):
    """Starting points: Coulomb and viscous levels from the faster half, a few Stribeck velocities."""
    order = np.argsort(v)
    fast = order[len(order) // 2:]
    if len(fast) >= 2 and np.ptp(v[fast]) > 0:
        b0, Fc0 = np.polyfit(v[fast], y[fast], 1)
    else:
        b0, Fc0 = 0.0, float(np.min(y))
    b0 = max(b0, 0.0)
    Fc0 = max(Fc0, 1e-6)
    lo, hi = max(v.min(), 1e-6), max(v.max(), 2e-6)
    starts = []
    for vs0 in np.geomspace(lo, hi, 3):
        for beta0 in ([beta_fixed] if beta_fixed is not None else [1.0, 2.0]):
            excess = max(float(np.max(y - Fc0 - b0 * v)), 1e-3 * Fc0)
            dF0 = excess * min(math.exp((v.min() / vs0) ** beta0), 10.0)  # the dip seen at the slowest point
            starts.append((Fc0, min(dF0, 10 * Fc0 + 1.0), vs0, b0, beta0))
    return starts


def fit_side(v, y, side: str, *, Fs: float | None = None, Fs_error: float | None = None,
             Fs_interval: list | None = None, beta: float | None = None) -> SideFit:
    """Fit one side: ``y = g(|v|) + b |v|`` (positive numbers); ``Fs`` fixed when given, ``beta`` fixed
    when given (>= 1)."""
    v = np.abs(np.asarray(v, float))
    y = np.asarray(y, float)
    fs_fixed = Fs is not None
    names = ["Fc"] + ([] if fs_fixed else ["dF"]) + ["vs", "b"] + ([] if beta is not None else ["beta"])
    n, p = len(v), len(names)

    def unpack(theta):
        d = dict(zip(names, theta, strict=True))
        Fc = d["Fc"]
        dF = (Fs - Fc) if fs_fixed else d["dF"]
        return Fc, dF, d["vs"], d["b"], d.get("beta", beta)

    def residual(theta):
        Fc, dF, vs, b, be = unpack(theta)
        return model(v, Fc + dF, Fc, vs, b, be) - y

    def jac(theta):
        Fc, dF, vs, b, be = unpack(theta)
        full = _jacobian(v, Fc, dF, vs, b, be, fs_fixed)
        return full if beta is None else full[:, :-1]

    lower = {"Fc": 1e-9, "dF": 0.0, "vs": 1e-9, "b": 0.0, "beta": 1.0}
    upper = {"Fc": np.inf if not fs_fixed else Fs, "dF": np.inf, "vs": np.inf, "b": np.inf, "beta": BETA_MAX}
    lb = np.array([lower[k] for k in names])
    ub = np.array([upper[k] for k in names])
    best = None
    for start in _start(v, y, beta):
        d = dict(zip(("Fc", "dF", "vs", "b", "beta"), start, strict=True))
        if fs_fixed:
            d["Fc"] = min(d["Fc"], 0.999 * Fs)
        x0 = np.clip([d[k] for k in names], lb, np.where(np.isfinite(ub), ub, np.inf))
        x0 = np.where(x0 <= lb, lb + 1e-6 * np.maximum(1.0, np.abs(lb)), x0)
        x0 = np.minimum(x0, np.where(np.isfinite(ub), ub * (1 - 1e-9), np.inf))
        res = least_squares(residual, x0, jac=jac, bounds=(lb, ub), method="trf", x_scale="jac",
                            ftol=1e-15, xtol=1e-15, gtol=1e-15, max_nfev=2000)
        if best is None or res.cost < best.cost:
            best = res
    Fc, dF, vs, b, be = unpack(best.x)
    values = {"Fs": float(Fc + dF), "Fc": float(Fc), "vs": float(vs), "b": float(b), "beta": float(be)}
    r = best.fun
    dof = n - p
    ssr = float(r @ r)
    s2 = ssr / dof if dof > 0 else float("nan")
    J = best.jac
    warnings = []
    with np.errstate(all="ignore"):
        try:
            jtj = J.T @ J
            cond = np.linalg.cond(jtj)
            cov = np.linalg.inv(jtj) * s2 if np.isfinite(cond) and cond < 1e15 else np.full((p, p), np.inf)
        except np.linalg.LinAlgError:
            cov = np.full((p, p), np.inf)
    se = {k: float(math.sqrt(cov[i, i])) if cov[i, i] >= 0 else float("inf") for i, k in enumerate(names)}
    # Fs = Fc + dF: its variance from the covariance of (Fc, dF)
    errors = {k: None for k in PARAMS}
    errors["Fc"], errors["vs"], errors["b"] = se["Fc"], se["vs"], se["b"]
    if beta is None:
        errors["beta"] = se["beta"]
    if fs_fixed:
        errors["Fs"] = Fs_error
    else:
        i, j = names.index("Fc"), names.index("dF")
        var = cov[i, i] + cov[j, j] + 2 * cov[i, j]
        errors["Fs"] = float(math.sqrt(var)) if np.isfinite(var) and var >= 0 else float("inf")
    tq = float(student_t.ppf(0.5 + CONFIDENCE / 2, dof)) if dof > 0 else float("inf")
    intervals = {}
    for k in PARAMS:
        if k == "Fs" and fs_fixed:
            intervals[k] = list(Fs_interval) if Fs_interval is not None else [values[k], values[k]]
        elif errors[k] is None:
            intervals[k] = [values[k], values[k]]  # fixed
        else:
            intervals[k] = [values[k] - tq * errors[k], values[k] + tq * errors[k]]
    if beta is None and values["beta"] <= 1.0 + 1e-9:
        intervals["beta"][0] = 1.0  # the bound: beta >= 1
        warnings.append("beta is at its bound 1 (beta < 1 is outside the model, section 2.1): its interval is "
                        "one-sided, [1, ...]")
    if beta is None and values["beta"] >= BETA_MAX * (1 - 1e-9):
        warnings.append(f"beta ran to the fit's upper bound {BETA_MAX:g}: the shape of the Stribeck dip is not "
                        "identifiable from these data (measure below vs, or fix it with --beta)")
    fitted = ["Fc", "vs", "b"] + ([] if fs_fixed else ["Fs"]) + ([] if beta is not None else ["beta"])
    vmin, vmax = float(v.min()), float(v.max())
    if vmin > values["vs"]:
        warnings.append(f"no points below vs = {values['vs']:.4g} rad/s (slowest {vmin:.4g} rad/s): the Stribeck dip "
                        "is not measured, so Fs - Fc, vs and beta are not identifiable from these data")
    if vmax < 3.0 * values["vs"]:
        warnings.append(f"no points above 3 vs = {3 * values['vs']:.4g} rad/s (fastest {vmax:.4g} rad/s): Fc and b "
                        "are not separated by these data")
    for k in fitted:
        e = errors[k]
        if e is None:
            continue
        if not math.isfinite(e):
            warnings.append(f"{k}: not identifiable from these data (the fit's Jacobian is singular)")
        elif values[k] != 0 and e > 0.5 * abs(values[k]) and not (k == "b" and values[k] < 1e-12):
            warnings.append(f"{k}: not identifiable from these data (standard error {e:.3g} is more than half of "
                            f"the value {values[k]:.4g})")
    corr = None
    if np.all(np.isfinite(cov)):
        d = np.sqrt(np.diag(cov))
        with np.errstate(all="ignore"):
            c = cov / np.outer(d, d)
        corr = np.where(np.isfinite(c), c, 0.0).tolist()
        for i in range(p):
            for j in range(i + 1, p):
                if abs(c[i, j]) > 0.999:
                    warnings.append(f"{names[i]} and {names[j]} are correlated {c[i, j]:+.4f} in the fit: the data "
                                    "do not tell them apart")
    return SideFit(side, values, errors, intervals, fitted, n, float(math.sqrt(ssr / n)), [vmin, vmax],
                   warnings, corr, data_velocity=v, data_torque=y)


def breakaway_level(ramps: Breakaway, direction: int) -> tuple[float, float, list] | None:
    """``(Fs, standard error, 95 % interval)`` from the ramps of one direction, or None without ramps."""
    sel = ramps.direction == direction
    m = int(sel.sum())
    if m == 0:
        return None
    tq = np.abs(ramps.torque[sel])
    mean = float(tq.mean())
    sem = float(tq.std(ddof=1) / math.sqrt(m)) if m > 1 else float("nan")
    res = float(ramps.resolution[sel].max())
    tq95 = float(student_t.ppf(0.5 + CONFIDENCE / 2, m - 1)) if m > 1 else float("inf")
    half = tq95 * sem if m > 1 else float("inf")
    # the level lies within one ramp step below each break-away torque: the interval is at least that step
    # (rounded outwards by 1e-9 of it, so that a level exactly one step below is not lost to rounding)
    res_out = res * (1.0 + 1e-9)
    half = max(half, res_out) if math.isfinite(half) else (res_out if m == 1 and res > 0 else half)
    err = math.sqrt(sem**2 + res**2 / 3.0) if m > 1 else (res / math.sqrt(3.0) if res > 0 else float("nan"))
    return mean, err, [mean - half, mean + half]


def identify(steady: Steady, breakaway: Breakaway | None = None, *, beta: float | None = None,
             sides: tuple[str, ...] = SIDES) -> Identification:
    """Fit each side in ``sides`` (see the module notes); bad data raise :class:`UserError` naming the file."""
    if beta is not None and not (math.isfinite(beta) and 1.0 <= beta <= BETA_MAX):
        raise UserError(f"--beta {beta}: expected a number from 1 to {BETA_MAX:g} (the model needs beta >= 1)")
    fits = {}
    for side in sides:
        sign = 1.0 if side == "positive" else -1.0
        sel = steady.velocity * sign > 0
        level = breakaway_level(breakaway, int(sign)) if breakaway is not None else None
        p = 3 + (level is None) + (beta is None)
        n = int(sel.sum())
        if n == 0:
            other = "negative" if side == "positive" else "positive"
            raise UserError(f"{steady.path}: column 'velocity': every velocity is {other}; the {side} side cannot be "
                            f"fitted (give experiments at {side} velocities, or --side {other})")
        if n <= p:
            raise UserError(f"{steady.path}: column 'velocity': {n} point{'s' if n > 1 else ''} at {side} velocity, "
                            f"fewer than the {p + 1} that fitting that side's {p} parameters with an error estimate "
                            "needs")
        y = sign * steady.torque[sel]
        if np.any(y <= 0):
            line = int(steady.lines[sel][np.argmax(y <= 0)])
            raise UserError(f"{steady.path}:{line}: column 'torque': friction opposes the motion, so the torque at a "
                            f"{side} velocity must be {'positive' if sign > 0 else 'negative'}")
        if level is not None:
            Fs, Fs_err, Fs_int = level
            if Fs <= 0:
                raise UserError(f"{breakaway.path}: column 'torque': break-away level {Fs} is not positive")
            fits[side] = fit_side(steady.velocity[sel], y, side, Fs=Fs, Fs_error=Fs_err, Fs_interval=Fs_int,
                                  beta=beta)
            tq = np.abs(breakaway.torque[breakaway.direction == sign])
            sd = float(tq.std(ddof=1)) if tq.size > 1 else float("nan")
            fits[side].breakaway = {"ramps": int(tq.size), "std": sd, "relative_std": sd / Fs}
            if fits[side].values["Fc"] >= Fs * (1 - 1e-9):
                fits[side].warnings.append(f"Fc reached the break-away level Fs = {Fs:.4g} Nm: no Stribeck effect is "
                                           "seen in these data")
        else:
            fits[side] = fit_side(steady.velocity[sel], y, side, beta=beta)
    n = sum(f.points for f in fits.values())
    rms = math.sqrt(sum(f.rms_residual**2 * f.points for f in fits.values()) / n)
    source = {"steady": steady.path, "breakaway": breakaway.path if breakaway is not None else None,
              "beta": "fixed" if beta is not None else "fitted (beta >= 1)"}
    return Identification(fits.get("positive"), fits.get("negative"), rms, source)

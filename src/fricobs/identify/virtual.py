"""Virtual identification experiments: the protocol of thesis section 2.4 run on a config's friction model.

The plant is the link alone, ``x1' = x2``, ``J x2' = u - f(x2)`` with the config's non-smooth friction
(Stribeck curve (2.2) and viscous term per side, stick at ``x2 = 0`` while ``|u|`` is at most the static
level in the direction of ``u``), integrated between samples with the torque held (fixed substeps,
semi-implicit Euler, a zero crossing of ``x2`` ends in ``x2 = 0`` and the stick test). The controller is
digital: it runs at ``sampling.rate`` (default 1 kHz) on the encoder reading ``q rint(x1/q) + noise``
with the config's ``sampling.quantization`` and ``sampling.noise`` (seeded by ``sampling.seed``); the
section's ``observer``, ``delay`` and ``u_max`` belong to the thesis's position loop and do not apply to
this velocity loop.

* Constant-velocity experiments: a PID position loop follows ``q_ref = v_ref t`` (gains placing a triple
  pole at ``-omega``: ``Kd = 3 J omega``, ``Kp = 3 J omega^2``, ``Ki = J omega^3``; velocity from the
  filtered difference of the readings). After ``settle`` seconds the computed torque ``u_k`` is averaged
  over the samples of one full revolution (``2 pi / |v_ref|``), as in the thesis.
* Break-away ramps: from rest at 16 positions spread over one revolution, ``u = +-rate t`` with
  ``rate = 0.005 Nm/s`` until the link moves; the torque of the sample in which it left stick is the
  break-away torque, known to within one ramp step ``rate / sampling.rate`` (column ``resolution``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import jit

RAMP_RATE = 0.005  # Nm/s (section 2.4)
POSITIONS = 16  # initial positions of the ramps (section 2.4)
DEFAULT_RATE = 1000.0  # Hz, when the config has no sampling: section
SUBSTEPS = 10  # plant steps per sample
OMEGA = 60.0  # rad/s, the velocity loop's triple pole
FILTER = 200.0  # rad/s, the velocity estimate's first-order filter
SETTLE = 3.0  # s before the averaging starts


def velocities(n: int = 16, low: float = 0.01, high: float = 2.0) -> np.ndarray:
    """``n`` constant-velocity references per side, geometric from ``low`` to ``high`` rad/s."""
    return np.geomspace(low, high, n)


@jit
def _friction(v, sides):
    """``g(v) sgn(v) + b v`` (non-zero ``v``); ``sides[0]`` positive, ``sides[1]`` negative: Fs, Fc, vs, b, beta."""
    k = 0 if v > 0.0 else 1
    s = abs(v) / sides[k, 2]
    g = sides[k, 1] + (sides[k, 0] - sides[k, 1]) * math.exp(-(s ** sides[k, 4]))
    return (g if v > 0.0 else -g) + sides[k, 3] * v


@jit
def _plant(x1, x2, u, dt, m, J, sides):
    """``m`` substeps of ``dt`` with ``u`` held; returns ``(x1, x2)``."""
    for _ in range(m):
        if x2 == 0.0:
            k = 0 if u > 0.0 else 1
            if abs(u) <= sides[k, 0]:
                continue  # stick
            sgn = 1.0 if u > 0.0 else -1.0
            x2 = dt * (u - sgn * sides[k, 0]) / J
            x1 += 0.5 * dt * x2
            continue
        a = (u - _friction(x2, sides)) / J
        x2n = x2 + dt * a
        if x2n * x2 <= 0.0:  # came to rest within the step
            x1 += 0.5 * dt * x2 * (x2 / (x2 - x2n)) if x2 != x2n else 0.0
            x2 = 0.0
            continue
        x1 += 0.5 * dt * (x2 + x2n)
        x2 = x2n
    return x1, x2


@jit
def _constant_velocity(v_ref, x1_0, settle, h, m, J, sides, q, noise, kp, kd, ki, alpha):
    """The mean computed torque over one revolution at ``v_ref`` after ``settle`` s, and its sample count."""
    n_avg = int(round(2.0 * math.pi / (abs(v_ref) * h)))
    n_settle = int(round(settle / h))
    x1, x2 = x1_0, 0.0
    integral = 0.0
    y_prev = x1_0
    vhat = v_ref
    total = 0.0
    dt = h / m
    for k in range(n_settle + n_avg):
        t = k * h
        y = q * np.rint(x1 / q) if q > 0.0 else x1
        y += noise[k]
        raw = (y - y_prev) / h if k > 0 else v_ref
        y_prev = y
        vhat += alpha * (raw - vhat)
        e = x1_0 + v_ref * t - y
        integral += e * h
        u = kp * e + kd * (v_ref - vhat) + ki * integral
        if k >= n_settle:
            total += u
        x1, x2 = _plant(x1, x2, u, dt, m, J, sides)
    return total / n_avg, n_avg


@jit
def _ramp(direction, rate, x1_0, h, m, J, sides, t_max):
    """The torque of the sample in which the link leaves stick under ``u = direction rate t``; NaN if it
    never does before ``t_max``."""
    x1, x2 = x1_0, 0.0
    dt = h / m
    n = int(t_max / h) + 1
    for k in range(n):
        u = direction * rate * k * h
        x1, x2 = _plant(x1, x2, u, dt, m, J, sides)
        if x2 != 0.0:
            return u
    return np.nan


@dataclass
class Experiments:
    """The data of the virtual experiments: the two CSV files' columns."""

    velocity: np.ndarray
    torque: np.ndarray
    samples: np.ndarray
    direction: np.ndarray
    breakaway: np.ndarray
    resolution: np.ndarray
    settings: dict


def settings_of(cfg) -> dict:
    s = cfg.sampling
    return {"rate": s.rate if s is not None else DEFAULT_RATE,
            "quantization": s.quantization if s is not None else 0.0,
            "noise": s.noise if s is not None else 0.0, "seed": s.seed if s is not None else 0,
            "omega": OMEGA, "filter": FILTER, "settle": SETTLE, "substeps": SUBSTEPS, "ramp_rate": RAMP_RATE,
            "positions": POSITIONS}


def run(cfg, refs: np.ndarray | None = None, positions: int = POSITIONS, settle: float = SETTLE) -> Experiments:
    """Both experiments of section 2.4 on ``cfg``'s friction (both sides; ``refs`` rad/s, positive)."""
    pos, neg = cfg.friction.sides()
    sides = np.array([pos.as_tuple(), neg.as_tuple()], float)
    J = cfg.plant.J
    st = settings_of(cfg)
    h = 1.0 / st["rate"]
    refs = velocities() if refs is None else np.asarray(refs, float)
    kp, kd, ki = 3 * J * OMEGA**2, 3 * J * OMEGA, J * OMEGA**3
    alpha = 1.0 - math.exp(-FILTER * h)
    rng = np.random.default_rng(st["seed"])
    vel, tq, count = [], [], []
    for sign in (1.0, -1.0):
        for v in refs:
            n = int(round(settle / h)) + int(round(2.0 * math.pi / (v * h)))
            noise = rng.standard_normal(n) * st["noise"] if st["noise"] > 0 else np.zeros(n)
            mean, n_avg = _constant_velocity(sign * v, 0.0, settle, h, SUBSTEPS, J, sides, st["quantization"], noise,
                                             kp, kd, ki, alpha)
            vel.append(sign * v)
            tq.append(mean)
            count.append(n_avg)
    direction, ba = [], []
    t_max = 2.0 * max(pos.Fs, neg.Fs) / RAMP_RATE
    for sign in (1.0, -1.0):
        for i in range(positions):
            x0 = 2.0 * math.pi * i / positions
            ba.append(_ramp(sign, RAMP_RATE, x0, h, SUBSTEPS, J, sides, t_max))
            direction.append(sign)
    return Experiments(np.array(vel), np.array(tq), np.array(count), np.array(direction), np.array(ba),
                       np.full(len(ba), RAMP_RATE * h), st)

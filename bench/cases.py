"""Benchmark cases and the plain scipy user script they are compared against.

Each case is one fricobs config (YAML text, as a user would write it) plus
the same experiment as a hand-written pure-Python right-hand side for
``scipy.integrate.solve_ivp`` in estimate coordinates ``[x1, x2, xh]``
(docs/model.md, 'The thesis's loop'), the way a scipy user would write it: scalar ``math``
functions on Python floats, a Python list returned, no numpy per element.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

# average friction of Table 2.1 and the thesis's PD gains
J, N1, N2 = 0.026, 0.4, 0.02
FS, FC, VS, B, BETA = 0.5429, 0.3939, 0.0753, 0.0809, 1.0

YAML = """\
plant: {{J: {J}}}
friction: {friction}
controller: {{n1: {n1}, n2: {n2}}}
observer: {{L: {L}}}
compensation: {{r: {r}}}
simulation: {{t_end: {t_end}, x0: [{x0}], rtol: {rtol:.1e}, atol: {atol:.1e}, method: {method}, coordinates: {coords},
             error_accuracy: {accuracy}}}
"""

FRICTION_PARAMS = f"Fs: {FS}, Fc: {FC}, vs: {VS}, b: {B}, beta: {BETA:g}"


@dataclass
class Case:
    key: str
    title: str
    model: str  # "smooth" | "switch"
    L: float
    x0: tuple[float, float, float]
    t_end: float
    rtol: float
    atol: float
    eps: float = 0.0
    eta: float = 0.0
    r: float = 1.0
    stiff: bool = False  # stiff smooth case: the 100x target is against Radau, else RK45
    t_mid: float | None = None  # an extra time at which errors are reported (long chaotic-ish runs)
    scipy_budget: float = 60.0  # wall-clock seconds per scipy attempt
    notes: list[str] = field(default_factory=list)

    def friction_yaml(self) -> str:
        if self.model == "smooth":
            return f"{{model: smooth, eps: {self.eps:.1e}, {FRICTION_PARAMS}}}"
        return f"{{model: nonsmooth, treatment: switch, eta: {self.eta:.1e}, {FRICTION_PARAMS}}}"

    def yaml(self, *, rtol=None, atol=None, t_end=None, method="auto", coords="error", accuracy="relative") -> str:
        return YAML.format(
            J=J, n1=N1, n2=N2, L=self.L, r=self.r, friction=self.friction_yaml(),
            t_end=self.t_end if t_end is None else t_end,
            x0=", ".join(repr(float(v)) for v in self.x0),
            rtol=self.rtol if rtol is None else rtol, atol=self.atol if atol is None else atol,
            method=method, coords=coords, accuracy=accuracy,
        )


CASES = [
    Case("fig3.3", "fig. 3.3: smooth, eps=1e3, L=5", "smooth", L=5.0, x0=(-0.055, 0.25, 0.2465),
         t_end=10.0, rtol=1e-12, atol=1e-12, eps=1e3, stiff=True,
         notes=["t_end = 10 s: the state has decayed to about 1e-8 there, still well above the errors."]),
    Case("fig3.10", "fig. 3.10: smooth, eps=1e6, L=73.5", "smooth", L=73.5, x0=(0.092, 0.073, 0.030),
         t_end=20.0, rtol=1e-12, atol=1e-12, eps=1e6, stiff=True, t_mid=2.0,
         notes=["At t = 20 s the state is below 1e-14, so errors there only say that every method stays at "
                "rest within atol; t = 2 s (state about 3e-3) is the informative check."]),
    Case("fig4.13", "fig. 4.13: switch, eta=1e-9, L=74 (default config)", "switch", L=74.0, x0=(1.0, 0.0, 0.0),
         t_end=20.0, rtol=1e-10, atol=1e-12, eta=1e-9, t_mid=2.0,
         notes=["At t = 20 s the state is below 1e-16 (at rest within atol); t = 2 s (state about 5e-2) is the "
                "informative check."]),
    Case("r0.9", "under-compensated r=0.9: switch, eta=1e-9, L=73.5", "switch", L=73.5, x0=(0.5, 0.0, 0.0),
         t_end=20.0, rtol=1e-10, atol=1e-12, eta=1e-9, r=0.9,
         notes=["x0 = [0.5, 0, 0] rather than the thesis's [0.2, 0, 0]: from [0.2, 0, 0] the link moves only "
                "5e-5 rad and sticks; from [0.5, 0, 0] it slips to x1 = 0.036 and sticks there (a point of the "
                "equilibrium set), so the end state is a real test of the transient."]),
    Case("osc150", "persistent oscillation: switch, eta=1e-9, L=35, 150 s", "switch", L=35.0,
         x0=(0.001, 0.001, 0.002), t_end=150.0, rtol=1e-10, atol=1e-12, eta=1e-9, t_mid=10.0,
         notes=["L = 35 < L_c: the errors at t = 10 s and 150 s are not resolved by any reference (see the "
                "notes); compare the times only."]),
]
BY_KEY = {c.key: c for c in CASES}


# ------------------------------------------------------------------ the plain scipy user script

TWO_OVER_PI = 2.0 / math.pi


def make_scipy_problem(case: Case):
    """``(fun, jac)`` for ``solve_ivp``: plain Python, estimate coordinates ``[x1, x2, xh]``.

    The model of docs/model.md ('The thesis's loop') with symmetric friction (one ``b`` for
    plant and observer)::

        uc = -n1 x1 - n2 xh,  u = uc + r fc
        x2' = (u - b x2 - f) / J,  xh' = -n1/J x1 + L x2 - (L J + b + n2)/J xh
    """
    Jm, n1, n2, L, r = J, N1, N2, case.L, case.r
    Fs, Fc, vs, b = FS, FC, VS, B
    dF = Fs - Fc
    b1 = n1 / Jm
    b4 = (L * Jm + b + n2) / Jm
    atan, exp = math.atan, math.exp
    assert BETA == 1.0  # the script below writes exp(-|v|/vs) for beta = 1 (Table 2.1)

    if case.model == "smooth":
        eps = case.eps

        def fun(t, y):
            x1, x2, xh = y
            uc = -n1 * x1 - n2 * xh
            f = TWO_OVER_PI * (Fc + dF * exp(-abs(x2) / vs)) * atan(eps * x2)
            fc = TWO_OVER_PI * (Fc + dF * exp(-abs(xh) / vs)) * atan(eps * xh)
            return [x2, (uc + r * fc - b * x2 - f) / Jm, -b1 * x1 + L * x2 - b4 * xh]

        def dfdv(v):
            g = Fc + dF * exp(-abs(v) / vs)
            dg = -math.copysign(dF / vs, v) * exp(-abs(v) / vs) if v != 0.0 else 0.0
            ev = eps * v
            return TWO_OVER_PI * (dg * atan(ev) + eps * g / (1.0 + ev * ev))

        def jac(t, y):
            x1, x2, xh = y
            return [
                [0.0, 1.0, 0.0],
                [-n1 / Jm, (-b - dfdv(x2)) / Jm, (-n2 + r * dfdv(xh)) / Jm],
                [-b1, L, -b4],
            ]

        return fun, jac

    eta = case.eta

    def sgn(v):
        return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)

    def fun(t, y):
        x1, x2, xh = y
        uc = -n1 * x1 - n2 * xh
        # compensation (4.52)
        if abs(xh) > eta:
            fc = (Fc + dF * exp(-abs(xh) / vs)) * sgn(xh)
        else:
            fc = Fs * sgn(uc)
        u = uc + r * fc
        # switch model (4.50), stick meaning |u| <= Fs
        if abs(x2) > eta:
            f = (Fc + dF * exp(-abs(x2) / vs)) * sgn(x2)
        elif abs(u) <= Fs:
            f = u
        else:
            f = Fs * sgn(u)
        return [x2, (u - b * x2 - f) / Jm, -b1 * x1 + L * x2 - b4 * xh]

    def slip_slope(v):  # d/dv [g(v) sgn(v)] for v != 0
        return -dF / vs * exp(-abs(v) / vs)

    def jac(t, y):
        x1, x2, xh = y
        uc = -n1 * x1 - n2 * xh
        dfc = slip_slope(xh) if abs(xh) > eta else 0.0
        if abs(x2) > eta:
            row = [-n1 / Jm, (-b - slip_slope(x2)) / Jm, (-n2 + r * dfc) / Jm]
        else:
            fc = (Fc + dF * exp(-abs(xh) / vs)) * sgn(xh) if abs(xh) > eta else Fs * sgn(uc)
            if abs(uc + r * fc) <= Fs:  # stick: f = u cancels the input
                row = [0.0, -b / Jm, 0.0]
            else:
                row = [-n1 / Jm, -b / Jm, (-n2 + r * dfc) / Jm]
        return [[0.0, 1.0, 0.0], row, [-b1, L, -b4]]

    return fun, jac


# ------------------------------------------------------------------ a hand-written compiled rhs (cost floor)


def hand_params(case: Case):
    """Parameter array of :func:`hand_smooth` / :func:`hand_switch`."""
    import numpy as np

    return np.array([N1, N2, case.L, J, FS, FC, VS, B, case.r, case.eps, case.eta])


def _hand_kernels():
    """The plain-Python field above, written for ``numba.njit`` (estimate coordinates,
    parameters from an array, ``beta = 1`` specialised): a floor for the cost of one compiled
    right-hand-side evaluation. Built lazily so that importing this module needs no numba."""
    import numba

    @numba.njit
    def hand_smooth(y, q, out):
        n1, n2, L, Jm, Fs, Fc, vs, b, r, eps = q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7], q[8], q[9]
        x1, x2, xh = y[0], y[1], y[2]
        uc = -n1 * x1 - n2 * xh
        f = TWO_OVER_PI * (Fc + (Fs - Fc) * math.exp(-abs(x2) / vs)) * math.atan(eps * x2)
        fc = TWO_OVER_PI * (Fc + (Fs - Fc) * math.exp(-abs(xh) / vs)) * math.atan(eps * xh)
        out[0] = x2
        out[1] = (uc + r * fc - b * x2 - f) / Jm
        out[2] = -n1 / Jm * x1 + L * x2 - (L * Jm + b + n2) / Jm * xh

    @numba.njit
    def hand_switch(y, q, out):
        n1, n2, L, Jm, Fs, Fc, vs, b, r, eta = q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7], q[8], q[10]
        x1, x2, xh = y[0], y[1], y[2]
        uc = -n1 * x1 - n2 * xh
        if abs(xh) > eta:
            fc = (Fc + (Fs - Fc) * math.exp(-abs(xh) / vs)) * (1.0 if xh > 0.0 else -1.0)
        else:
            fc = Fs * (1.0 if uc > 0.0 else (-1.0 if uc < 0.0 else 0.0))
        u = uc + r * fc
        if abs(x2) > eta:
            f = (Fc + (Fs - Fc) * math.exp(-abs(x2) / vs)) * (1.0 if x2 > 0.0 else -1.0)
        elif abs(u) <= Fs:
            f = u
        else:
            f = Fs * (1.0 if u > 0.0 else -1.0)
        out[0] = x2
        out[1] = (u - b * x2 - f) / Jm
        out[2] = -n1 / Jm * x1 + L * x2 - (L * Jm + b + n2) / Jm * xh

    return hand_smooth, hand_switch

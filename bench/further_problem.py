"""The plain scipy user script's model for bench/further.py: the further-research loops as ``solve_ivp``
right-hand sides in plain Python (no fricobs, no numpy per element)."""

from __future__ import annotations

import math

J, N1, N2, L = 0.026, 0.4, 0.02, 74.0
FS, FC, VS, B = 0.5429, 0.3939, 0.0753, 0.0809
T_END, RTOL, ATOL = 20.0, 1e-10, 1e-12
T_ENDS = {"lugre": 20.0, "full": 200.0}  # s: the full-order case follows the r = 1.05 cycle for 29 periods


def problem(key: str):
    """``(fun, jac)`` of a case for ``solve_ivp``: plain Python floats (beta = 1)."""
    dF, exp, b1 = FS - FC, math.exp, N1 / J

    def sgn(v):
        return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)

    def g(v):
        return FC + dF * exp(-abs(v) / VS)

    if key == "lugre":
        s0, r = 1e4, 1.05
        b4 = (L * J + B + N2) / J

        def fun(t, y):
            x1, x2, z, xh = y
            uc = -N1 * x1 - N2 * xh
            fc = g(xh) * sgn(xh) if xh != 0.0 else FS * sgn(uc)  # rule (4.2)
            dz = x2 - s0 * abs(x2) * z / g(x2)
            f = s0 * z
            return [x2, (uc + r * fc - B * x2 - f) / J, dz, -b1 * x1 + L * x2 - b4 * xh]

        def jac(t, y):
            x1, x2, z, xh = y
            gx = g(x2)
            dg = -sgn(x2) * dF / VS * exp(-abs(x2) / VS)
            ddz_dx2 = 1.0 - s0 * z * (sgn(x2) * gx - abs(x2) * dg) / (gx * gx)
            ddz_dz = -s0 * abs(x2) / gx
            dfc = -dF / VS * exp(-abs(xh) / VS) if xh != 0.0 else 0.0
            return [[0.0, 1.0, 0.0, 0.0],
                    [-N1 / J, -B / J, -s0 / J, (-N2 + r * dfc) / J],
                    [0.0, ddz_dx2, ddz_dz, 0.0],
                    [-b1, L, 0.0, -b4]]

        return fun, jac

    l1, l2, eta, r = 148.0, 10952.0, 1e-9, 1.05

    def fun(t, y):
        x1, x2, xh1, xh = y
        uc = -N1 * x1 - N2 * xh
        fc = g(xh) * sgn(xh) if abs(xh) > eta else FS * sgn(uc)  # (4.52)
        u = uc + r * fc
        if abs(x2) > eta:
            f = g(x2) * sgn(x2)
        elif abs(u) <= FS:
            f = u
        else:
            f = FS * sgn(u)
        inn = x1 - xh1
        return [x2, (u - B * x2 - f) / J, xh + l1 * inn, (uc - B * xh) / J + l2 * inn]

    return fun, None

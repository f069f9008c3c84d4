"""Chapter 2: modelling and identification (Table 2.1, the linear part of (2.13))."""

from __future__ import annotations

import numpy as np

from ..analysis.critical_gain import critical_gain_side
from .checks import Chapter, Check, Run, Value

SMOOTH_LINEAR = ("friction.model=smooth", "friction.treatment=null", "friction.eta=null", "friction.eps=1e-12")

RUNS = (
    Run("table2.1", "table2.1.yaml", "analysis", options={"what": "critical_gain"}),
    Run("table2.1-average", "table2.1-average.yaml", "analysis", options={"what": "critical_gain"}),
    # the linear part of (2.13): the smooth model's Jacobian (3.19) with f'(0) = 2 eps Fs / pi -> 0
    Run("linear-part", "table2.1-average.yaml", "analysis", sets=SMOOTH_LINEAR, options={"what": "stability"}),
)


def _mean(o, key):
    pos, neg = o.cfg("table2.1").friction.sides()
    return 0.5 * (getattr(pos, key) + getattr(neg, key))


def _own_b(o, positive: bool) -> float:
    cfg = o.cfg("table2.1")
    s = cfg.friction.sides()[0 if positive else 1]
    return critical_gain_side(s.Fs, s.Fc, s.vs, s.beta, cfg.plant.J, s.b)


def _poles(o):
    """The Jacobian's eigenvalues against the controller poles of (2.18) and the observer pole c4 (2.15)."""
    cfg = o.cfg("linear-part")
    J, n1, n2, L, b = cfg.plant.J, cfg.controller.n1, cfg.controller.n2, cfg.observer.L, cfg.friction.b
    expected = np.sort_complex(np.r_[np.roots([1.0, (b + n2) / J, n1 / J]), -(b + L * J) / J])
    got = np.sort_complex(np.array([complex(re, im) for re, im in o.analysis("linear-part")[0].eigenvalues]))
    return got, expected


AVG = "the average column, printed to 4 decimals: +-5e-5"
CHECKS = (
    *(Check("Table 2.1", f"average {key} = mean of the positive and negative columns", printed,
            lambda o, k=key: _mean(o, k), expect=float(printed), tol=5.01e-5, basis=AVG)
      for key, printed in (("Fs", "0.5429"), ("Fc", "0.3939"), ("vs", "0.0753"), ("b", "0.0809"))),
    Check("Table 2.1", "L_c (3.13), average friction [1/s]", "73 (sections 3.2, 4.3)",
          lambda o: o.analysis("table2.1-average")[0].L_c, expect=73.0, tol=0.5, basis="printed as an integer"),
    Check("Table 2.1", "L_c+ (positive velocity) [1/s]", "94.4 (section 4.3)",
          lambda o: Value(o.analysis("table2.1")[0].L_c_positive,
                          detail=f"observer b = mean 0.0809; with the side's own b = 0.0828: {_own_b(o, True):.4f}"),
          expect=94.4, tol=0.05, basis="printed to 1 decimal"),
    Check("Table 2.1", "L_c- (negative velocity) [1/s]", "55.07 (section 4.3)",
          lambda o: Value(o.analysis("table2.1")[0].L_c_negative,
                          detail=f"with the side's own b = 0.0790 it would be {_own_b(o, False):.4f}: the thesis "
                                 "used the mean b in (3.13)"),
          expect=55.07, tol=0.0101, basis="printed to 2 decimals, truncated (55.0751 -> 55.07): one unit of the "
                                          "last digit"),
    Check("Table 2.1", "L_c = max(L_c+, L_c-), asymmetric [1/s]", "94.4 (chapter 6)",
          lambda o: o.analysis("table2.1")[0].L_c, expect=94.4, tol=0.05, basis="printed to 1 decimal"),
    Check("Section 2.5", "linear part of (2.13) asymptotically stable for n1, n2, L > 0 (Routh)", "yes",
          lambda o: Value(bool(max(re for re, _ in o.analysis("linear-part")[0].eigenvalues) < 0),
                          detail="eigenvalues " + ", ".join(f"{z.real:.5g}{z.imag:+.4g}i" for z in _poles(o)[0])),
          expect=True, basis="largest real part of the eigenvalues < 0"),
    Check("Section 2.5", "separation principle: poles = controller poles (2.18) and observer pole -c4 (2.16)", "yes",
          lambda o: Value(bool(np.max(np.abs(_poles(o)[0] - _poles(o)[1])) < 1e-6),
                          detail=f"largest difference {np.max(np.abs(_poles(o)[0] - _poles(o)[1])):.2g} 1/s"),
          expect=True, basis="eigenvalues of the Jacobian with f' -> 0 against (2.16) within 1e-6 1/s"),
)

CHAPTER = Chapter(2, "Modelling and identification", RUNS, CHECKS,
                  intro="Table 2.1 (identified friction), the critical observer gains that follow from it, and the "
                        "linear part of the closed loop (section 2.5). Figures 2.3 and 2.4 are measurements.")

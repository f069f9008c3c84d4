"""Chapter 2: modelling and identification (Table 2.1, the linear part of (2.13))."""

from __future__ import annotations

import numpy as np

from ..analysis.critical_gain import critical_gain_side
from .checks import Chapter, Check, Run, Value

# the virtual identification experiments (section 2.4 protocol, fricobs identify --virtual) on Table 2.1's model
# with the setup's encoder (3.835e-5 rad per count, section 6), 1 kHz and a little measurement noise
VIRTUAL_SETS = ("sampling.rate=1000", "sampling.quantization=3.835e-5", "sampling.noise=1e-5")
TABLE_2_1 = {"positive": (0.5735, 0.3990, 0.0688, 0.0828, 1.0), "negative": (0.5123, 0.3887, 0.0817, 0.0790, 1.0)}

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


def virtual_identification(folder, quick: bool = False) -> dict:
    """Run the virtual experiments on configs/thesis/table2.1.yaml, write their CSV files into ``folder``
    and identify them (beta fitted): :meth:`fricobs.identify.Identification.as_dict` (``--quick``: 6
    velocities per side and 4 ramp positions instead of 16 and 16)."""
    from pathlib import Path

    from .. import config
    from ..identify import data, fit, virtual

    folder = Path(folder)
    cfg = config.load(config.project_configs("thesis") / "table2.1.yaml", list(VIRTUAL_SETS))
    ex = virtual.run(cfg, refs=virtual.velocities(6) if quick else None, positions=4 if quick else virtual.POSITIONS)
    steady = data.write_csv(folder / "virtual-steady.csv", ("velocity", "torque", "samples"),
                            [ex.velocity, ex.torque, ex.samples], "virtual experiments on table2.1.yaml")
    ramps = data.write_csv(folder / "virtual-breakaway.csv", ("direction", "torque", "resolution"),
                           [ex.direction, ex.breakaway, ex.resolution], "virtual break-away ramps on table2.1.yaml")
    return fit.identify(data.read_steady(steady), data.read_breakaway(ramps)).as_dict()


_VIRTUAL: dict = {}


def _recovered(o) -> Value:
    """The largest difference between the recovered and the printed Table 2.1, in units of the printed digit's
    half unit (5e-5 for Fs, Fc, vs, b; 0.5 for beta, printed as 1)."""
    key = (str(o.folder), o.quick)
    if key not in _VIRTUAL:
        _VIRTUAL[key] = virtual_identification(o.folder, o.quick)
    got = _VIRTUAL[key]
    half = {"Fs": 5e-5, "Fc": 5e-5, "vs": 5e-5, "b": 5e-5, "beta": 0.5}
    worst, parts = 0.0, []
    for side, printed in TABLE_2_1.items():
        for k, p in zip(("Fs", "Fc", "vs", "b", "beta"), printed, strict=True):
            worst = max(worst, abs(got[side][k] - p) / half[k])
        parts.append(f"{side}: " + ", ".join(f"{k} {got[side][k]:.5f}" for k in ("beta", "Fs", "Fc", "vs", "b")))
    return Value(worst, detail="; ".join(parts) + f"; rms residual {got['rms_residual']:.2g} Nm")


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

CHECKS = CHECKS + (
    Check("Table 2.1", "Table 2.1 recovered from virtual experiments (section 2.4 protocol on the table's model, "
          "encoder 3.835e-5 rad, 1 kHz; beta fitted with beta >= 1): largest difference from the printed positive "
          "and negative columns, in half units of the last printed digit", "the positive and negative columns",
          _recovered, expect=0.0, tol=1.0,
          basis="printed to 4 decimals (beta as 1): within half a unit of the last digit, i.e. <= 1 here"),
)

CHAPTER = Chapter(2, "Modelling and identification", RUNS, CHECKS,
                  intro="Table 2.1 (identified friction), the critical observer gains that follow from it, and the "
                        "linear part of the closed loop (section 2.5). Figures 2.3 and 2.4 are measurements.")

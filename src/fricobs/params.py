"""The parameter record shared by every compiled kernel.

Kernels take one record ``p`` indexed by the module constants below (numba
treats them as compile-time constants). It is built as a float64 array and
handed to the compiled engine as a tuple (:func:`frozen`): a tuple is passed
by value, so the many small inlined kernels do no reference counting on it
(measured: 16% of a step). Friction parameters
come in two sets, one per direction of motion (Table 2.1); symmetric friction
fills both with the same values. The compensation's own friction model
(``compensation.model``) has a second pair of sets, ``CPOS`` and ``CNEG``, laid out
like ``POS`` and ``NEG``; without that key they hold copies of the plant's sets
(the thesis's loop compensates with its own friction model).
"""

from __future__ import annotations

import numpy as np

# plant, controller, observer, compensation
J = 0  # inertia, kg m^2/rad
N1 = 1  # proportional gain, Nm/rad
N2 = 2  # derivative gain, Nms/rad
L = 3  # observer gain, 1/s
R = 4  # compensation scale (5.1)/(5.7), -
B_OBS = 5  # observer's viscous coefficient, Nms/rad

# friction side blocks: offset + FS ... offset + BETA
POS = 6
NEG = 11
FS = 0  # static level, Nm
FC = 1  # Coulomb level, Nm
VS = 2  # Stribeck velocity, rad/s
B = 3  # plant viscous coefficient, Nms/rad
BETA = 4  # Stribeck shape, -

EPS = 16  # atan steepness (3.1), s/rad
ETA = 17  # switch-band half width (4.50), rad/s
MODEL = 18  # one of the model codes below
ESIGN = 19  # sign of e in log-error coordinates (set by the engine)
E_ABSOLUTE = 20  # 1.0: tolerances on the physical e in log-error coordinates (simulation.error_accuracy)
TAU_ACT = 21  # actuator lag time constant, s (actuator.tau; 0: no actuator block)
SIGMA0 = 22  # LuGre bristle stiffness, Nm/rad (friction.sigma0; 0: static friction)
SIGMA1 = 23  # LuGre bristle damping, Nms/rad (friction.sigma1)
L1 = 24  # full-order observer's position gain, 1/s (observer.l1; 0: reduced observer)
L2 = 25  # full-order observer's velocity gain, 1/s^2 (observer.l2)
NI = 26  # integral gain, Nm/(rad s) (controller.ni)
# the compensation's friction model (compensation.model; else the plant's sets): offset + FS ... offset + BETA
# (its B is kept for the record's symmetry; no compensation rule reads it)
CPOS = 27
CNEG = 32
# drifting friction (friction.drift): the plant's levels p0 (1 + (k - 1) s(t)), s the shape (no effect with 0)
T_ORIGIN = 37  # global time of the integrator's local t = 0 (set by the engine per chunk), s
DRIFT = 38  # shape: 0 none, 1 warmup (s = 1 - exp(-t / tau)), 2 sine (s = sin(2 pi t / tau)), 3 a table's piece
DRIFT_TAU = 39  # time constant (warmup) or period (sine), s
DRIFT_FS = 40  # factor k on both sides' Fs, -
DRIFT_FC = 41  # factor k on both sides' Fc, -
DRIFT_B = 42  # factor k on both sides' b, -
# adaptive compensation (compensation.adapt): factors theta on the compensation's Fs and Fc
GAMMA_S = 43  # adaptation gain of theta.Fs, 1/(Nm rad)
GAMMA_C = 44  # adaptation gain of theta.Fc, 1/(Nm rad)
ADAPT_LP = 45  # bandwidth of the adaptation's position filter (its innovation estimates e), 1/s
THETA_LO = 46  # lower bound of both factors, -
THETA_HI = 47  # upper bound of both factors, -
ADAPT_DEAD = 48  # dead zone on the innovation, rad/s
ADAPT_LEAK = 49  # leakage towards the factors' nominal value 1, 1/s
# a table's linear piece (DRIFT = 3): from the factors KA_* at T_A to DRIFT_FS, DRIFT_FC, DRIFT_B at T_A + DRIFT_TAU
T_A = 50  # the piece's start, s (global time)
KA_FS = 51  # factor on Fs at its start, -
KA_FC = 52  # factor on Fc at its start, -
KA_B = 53  # factor on b at its start, -
NPAR = 54

SMOOTH = 0
SWITCH = 1
EVENT = 2
LUGRE = 3  # the plant's dynamic friction (composed loops only; p[MODEL] then holds the compensation's law)

DRIFT_SHAPES = {"warmup": 1, "sine": 2, "table": 3}
"""Codes of ``p[DRIFT]`` (0: no drift)."""

MODEL_CODES = {"smooth": SMOOTH, "switch": SWITCH, "event": EVENT}
"""Codes of ``p[MODEL]``: the friction law of the thesis's loop, which is also its compensation's law
(with a LuGre plant the compensation's: ``smooth`` (3.1) or ``event``, the exact rule (4.2))."""

# aliases so that keyword names in make() do not shadow the index constants
J_ = J
L_ = L


def make(
    *,
    J: float,
    n1: float,
    n2: float,
    L: float,
    r: float,
    positive: tuple[float, float, float, float, float],
    negative: tuple[float, float, float, float, float] | None = None,
    b_obs: float | None = None,
    eps: float = 0.0,
    eta: float = 0.0,
    model: str = "smooth",
    tau_act: float = 0.0,
    sigma0: float = 0.0,
    sigma1: float = 0.0,
    l1: float = 0.0,
    l2: float = 0.0,
    ni: float = 0.0,
    comp_positive: tuple[float, float, float, float, float] | None = None,
    comp_negative: tuple[float, float, float, float, float] | None = None,
    drift: tuple[str, float, float, float, float] | None = None,
    adapt: tuple[float, float, float, float, float, float, float] | None = None,
) -> np.ndarray:
    """Build a parameter record from plain numbers.

    ``positive`` and ``negative`` are ``(Fs, Fc, vs, b, beta)``; ``negative``
    defaults to ``positive`` (symmetric friction) and ``b_obs`` to the mean of
    the two sides' ``b``. ``comp_positive`` and ``comp_negative`` are the
    compensation's sets (``compensation.model``): ``comp_negative`` defaults to
    ``comp_positive``, and both to the plant's sets. ``drift``: ``(shape, tau, k_Fs, k_Fc, k_b)`` of the
    plant's friction (``friction.drift``); ``adapt``: ``(gain_Fs, gain_Fc, bandwidth, lower, upper,
    dead_zone, leakage)`` of the adaptive compensation (``compensation.adapt``).
    """
    negative = positive if negative is None else negative
    if comp_positive is None:
        comp_positive, comp_negative = positive, negative
    comp_negative = comp_positive if comp_negative is None else comp_negative
    p = np.zeros(NPAR)
    p[J_] = J
    p[N1], p[N2], p[L_], p[R] = n1, n2, L, r
    p[POS : POS + 5] = positive
    p[NEG : NEG + 5] = negative
    p[CPOS : CPOS + 5] = comp_positive
    p[CNEG : CNEG + 5] = comp_negative
    p[B_OBS] = 0.5 * (positive[B] + negative[B]) if b_obs is None else b_obs
    p[EPS], p[ETA] = eps, eta
    p[MODEL] = MODEL_CODES[model]
    p[TAU_ACT] = tau_act
    p[SIGMA0], p[SIGMA1] = sigma0, sigma1
    p[L1], p[L2] = l1, l2
    p[NI] = ni
    if drift is not None:
        shape, tau, k_fs, k_fc, k_b = drift
        p[DRIFT], p[DRIFT_TAU] = DRIFT_SHAPES[shape], tau
        p[DRIFT_FS], p[DRIFT_FC], p[DRIFT_B] = k_fs, k_fc, k_b
    if adapt is not None:
        p[GAMMA_S], p[GAMMA_C], p[ADAPT_LP], p[THETA_LO], p[THETA_HI], p[ADAPT_DEAD], p[ADAPT_LEAK] = adapt
    return p


def with_piece(p: np.ndarray, piece: tuple) -> np.ndarray:
    """A copy of the record ``p`` (of a table drift) set to one of its linear pieces ``(t_a, t_b, factors at
    t_a, factors at t_b)`` (:meth:`fricobs.config.Drift.segments`)."""
    q = np.array(p, dtype=float)
    t_a, t_b, ka, kb = piece
    q[T_A], q[DRIFT_TAU] = t_a, max(t_b - t_a, 1e-300)
    q[KA_FS], q[KA_FC], q[KA_B] = ka
    q[DRIFT_FS], q[DRIFT_FC], q[DRIFT_B] = kb
    return q


def at_origin(pk: tuple, origin: float) -> tuple:
    """The kernels' record ``pk`` with :data:`T_ORIGIN` set to ``origin`` (the global time of an integrator
    call's local t = 0: a drifting friction reads the global time)."""
    return pk[:T_ORIGIN] + (float(origin),) + pk[T_ORIGIN + 1:]


def frozen(p: np.ndarray) -> tuple:
    """The record as the tuple the compiled kernels take."""
    return tuple(float(v) for v in p)


def _adapt(cfg, cpos, cneg) -> tuple | None:
    """The adaptation's entries of a config (None without ``compensation.adapt``); its default gain by
    :func:`fricobs.config.adapt_gain` from the loop's J, L, observer b, the compensation's mean Fs and r."""
    adapt = cfg.compensation.adapt
    if adapt is None:
        return None
    from .config import adapt_gain

    L = cfg.observer.L or 0.0
    gain = adapt_gain(cfg.plant.J, L, cfg.observer_b(), 0.5 * (cpos.Fs + cneg.Fs), cfg.compensation.r)
    return adapt.as_tuple(L, gain, cfg.sampling)


def from_config(cfg) -> np.ndarray:
    """Parameter record of a validated :class:`fricobs.config.Config`."""
    fr = cfg.friction
    pos, neg = fr.sides()
    cpos, cneg = cfg.compensation.sides(pos, neg)
    model = fr.law
    eps = fr.eps or 0.0
    if model == "lugre":  # the record's law is the compensation's (the plant's is the kernel model's)
        model = "smooth" if cfg.compensation.law == "smooth" else "event"
        eps = cfg.compensation.eps or 0.0
    obs, ctl = cfg.observer, cfg.controller
    return make(
        J=cfg.plant.J,
        n1=cfg.controller.n1,
        n2=cfg.controller.n2,
        L=obs.L or 0.0,
        r=cfg.compensation.r,
        positive=pos.as_tuple(),
        negative=neg.as_tuple(),
        b_obs=cfg.observer_b(),
        eps=eps,
        eta=fr.eta or 0.0,
        model=model,
        tau_act=cfg.actuator.tau if cfg.actuator is not None else 0.0,
        sigma0=fr.sigma0 or 0.0,
        sigma1=fr.sigma1 or 0.0,
        l1=obs.l1 or 0.0,
        l2=obs.l2 or 0.0,
        ni=ctl.ni or 0.0,
        comp_positive=cpos.as_tuple(),
        comp_negative=cneg.as_tuple(),
        drift=fr.drift.as_tuple() if fr.drift is not None else None,
        adapt=_adapt(cfg, cpos, cneg),
    )

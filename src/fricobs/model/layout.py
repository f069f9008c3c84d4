"""State layouts: which states a model has, in which order, with their units and roles.

Each block declares its own states once (:data:`fricobs.model.plant.STATES`,
:data:`fricobs.model.observer.STATES`, ...); a loop's layout is the blocks' states
in the order of docs/model.md, 'State layout': ``[plant, friction, observer, controller]``:
the thesis's loop is ``[x1, x2, xh]``. Everything outside :mod:`fricobs.model`
(engine buffers, result files, steady-state classification, sweep tables, plots,
reports) reads a state by its name through a :class:`Layout`, never by position.

A layout is the *written* layout (what a Trajectory and a result file hold); the
integrators may step other coordinates (error coordinates ``[x1, x2, e]``, log|e|),
converted by :mod:`fricobs.model.loop`.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

POSITION = "position"
VELOCITY = "velocity"
ESTIMATE = "velocity estimate"
INTERNAL = "internal"
ROLES = (POSITION, VELOCITY, ESTIMATE, INTERNAL)


@dataclass(frozen=True)
class State:
    """One state of a block.

    Attributes
    ----------
    name : str
        Its name in configs, files and tables (``x1``, ``xh``).
    unit : str
        Its unit (``rad``, ``rad/s``).
    role : str
        One of :data:`ROLES`: what the analysis may assume about it.
    label : str
        Axis label for figures (matplotlib mathtext).
    description : str
        A few words for tables and documentation.
    """

    name: str
    unit: str
    role: str
    label: str
    description: str
    initial: float = 0.0  # its start where a config's x0 omits it

    def __post_init__(self):
        if self.role not in ROLES:
            raise ValueError(f"state {self.name!r}: role {self.role!r} is not one of {ROLES}")


class Layout:
    """An ordered set of named states: the columns of a state array.

    ``layout.index("xh")`` is the column of ``xh``; ``layout.column(x, "xh")`` that column of an
    ``(N, n)`` array (or the entry of one state vector); ``layout.vector(x1=..., ...)`` builds a
    state. Unknown names raise ``KeyError`` naming the states the layout has.
    """

    def __init__(self, states: Iterable[State]):
        self.states: tuple[State, ...] = tuple(states)
        names = [s.name for s in self.states]
        if len(set(names)) != len(names):
            raise ValueError(f"a layout names each state once: {names}")
        self._index = {name: i for i, name in enumerate(names)}

    # ---------------------------------------------------------------- lookups
    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.states)

    def __len__(self) -> int:
        return len(self.states)

    def __iter__(self):
        return iter(self.states)

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Layout) and self.states == other.states

    def __hash__(self) -> int:
        return hash(self.states)

    def __repr__(self) -> str:
        return f"Layout([{', '.join(self.names)}])"

    def index(self, name: str) -> int:
        """Column of state ``name``."""
        try:
            return self._index[name]
        except KeyError:
            raise KeyError(f"no state {name!r} in the layout [{', '.join(self.names)}]") from None

    def state(self, name: str) -> State:
        return self.states[self.index(name)]

    def by_role(self, role: str) -> State:
        """The (first) state with ``role``."""
        for s in self.states:
            if s.role == role:
                return s
        raise KeyError(f"no {role} state in the layout [{', '.join(self.names)}]")

    # ---------------------------------------------------------------- arrays
    def column(self, x, name: str) -> np.ndarray:
        """State ``name`` of ``x``: a column of an ``(N, n)`` array or the entry of an ``(n,)`` vector."""
        x = np.asarray(x)
        self.check(x)
        return x[..., self.index(name)]

    def columns(self, x, *names: str) -> tuple[np.ndarray, ...]:
        return tuple(self.column(x, name) for name in names)

    def final(self, x, name: str) -> float:
        """State ``name`` in the last row of ``x``."""
        return float(self.column(np.asarray(x)[-1], name))

    def _every_state(self, given, what: str) -> None:
        missing = [n for n in self.names if n not in given]
        extra = [n for n in given if n not in self._index]
        if missing or extra:
            raise KeyError(f"{what} of [{', '.join(self.names)}] need each state once "
                           f"(missing {missing}, unknown {extra})")

    def vector(self, **values: float) -> np.ndarray:
        """A state from its named entries (every state of the layout, no other)."""
        self._every_state(values, "the entries of a state")
        return np.array([float(values[n]) for n in self.names])

    def stack(self, **columns) -> np.ndarray:
        """An ``(N, n)`` state array from its named columns (every state of the layout, no other)."""
        self._every_state(columns, "the columns")
        return np.column_stack([np.asarray(columns[n], dtype=float) for n in self.names])

    def as_dict(self, x) -> dict[str, float]:
        """``{name: value}`` of one state vector."""
        x = np.asarray(x, dtype=float)
        self.check(x)
        return {n: float(x[i]) for i, n in enumerate(self.names)}

    def check(self, x) -> None:
        """Refuse an array whose last axis is not one entry per state."""
        if np.ndim(x) == 0 or np.shape(x)[-1] != len(self):
            raise ValueError(f"expected {len(self)} states [{', '.join(self.names)}], got shape {np.shape(x)}")

    # ---------------------------------------------------------------- text
    @property
    def units(self) -> str:
        """Units of the columns, comma separated (the ``units`` attribute of a file's ``x``)."""
        return ", ".join(s.unit for s in self.states)


def compose(*blocks: Sequence[State]) -> Layout:
    """The layout of a loop: the blocks' states in order (docs/model.md, 'State layout':
    plant, friction, observer, controller)."""
    return Layout(s for block in blocks for s in block)


# --------------------------------------------------------------- the states every block may declare
X1 = State("x1", "rad", POSITION, "$x_1$", "link position")
X2 = State("x2", "rad/s", VELOCITY, "$x_2$", "link velocity")
XH = State("xh", "rad/s", ESTIMATE, r"$\hat{x}_2$", "estimated velocity")
UA = State("ua", "Nm", INTERNAL, "$u_a$", "torque the actuator applies (first-order lag of u)")
Z = State("z", "rad", INTERNAL, "$z$", "LuGre bristle deflection")
XH1 = State("xh1", "rad", INTERNAL, r"$\hat{x}_1$", "estimated position (full-order observer)")
Q = State("q", "rad s", INTERNAL, "$q$", "integral of the position error (integral action)")
EH = State("eh", "rad/s", INTERNAL, r"$\hat{e}$", "the adaptation's filtered observer error (innovation of its "
           "position filter)")
THETA_FS = State("theta.Fs", "-", INTERNAL, r"$\hat{\theta}_s$", "estimated factor on the compensation's Fs",
                 initial=1.0)
THETA_FC = State("theta.Fc", "-", INTERNAL, r"$\hat{\theta}_c$", "estimated factor on the compensation's Fc",
                 initial=1.0)

BLOCK_STATES: dict[str, tuple[State, ...]] = {
    "plant": (X1, X2),
    "friction.static": (),
    "friction.lugre": (Z,),
    "observer.reduced": (XH,),
    "observer.full": (XH1, XH),
    "controller.pd": (),
    "controller.pid": (Q,),
    "actuator.lag": (UA,),
    "compensation.model": (),
    "friction.drift": (),
    "compensation.adapt": (EH, THETA_FS, THETA_FC),
    "plant.arm": (),  # an arm's states are named per joint: :func:`arm`
}
"""Each block family's states, declared once (the block modules read theirs from here, and so does
:func:`for_config`, which a config's validation calls without loading the compiled blocks)."""

KNOWN: dict[str, State] = {s.name: s for block in BLOCK_STATES.values() for s in block}
"""States by name, for reading a file's ``states`` attribute back into a layout."""

THESIS_BLOCKS = ("plant", "friction.static", "observer.reduced", "controller.pd")
"""The thesis's loop: the blocks every config has unless it chooses others."""


def blocks_of(cfg) -> tuple[str, ...]:
    """The block families a config chooses, in layout order (docs/model.md, 'State layout': plant, friction,
    observer, controller, then further blocks): ``friction.lugre`` with ``friction.model: lugre``,
    ``observer.full`` with ``observer.kind: full``, ``controller.pid`` where ``controller.ni`` is given
    (also ``ni: 0``, so a sweep over ``ni`` keeps one layout), ``actuator.lag`` with an ``actuator:``
    section, ``compensation.model`` where the compensation has a friction model of its own (no state: the
    loop runs composed, since the fused kernels' friction differences assume the plant's model),
    ``friction.drift`` with a drifting friction (no state) and, last, ``compensation.adapt`` with an adaptive
    compensation (its states ``eh``, ``theta.Fs``, ``theta.Fc``)."""
    fr, obs, ctl = getattr(cfg, "friction", None), getattr(cfg, "observer", None), getattr(cfg, "controller", None)
    if getattr(cfg, "joint_names", ()):
        return ("plant.arm",) + _drift_adapt(cfg)
    return ("plant",
            "friction.lugre" if getattr(fr, "model", None) == "lugre" else "friction.static",
            "observer.full" if getattr(obs, "kind", "reduced") == "full" else "observer.reduced",
            "controller.pid" if getattr(ctl, "integral", False) else "controller.pd") \
        + (("actuator.lag",) if getattr(cfg, "actuator", None) is not None else ()) \
        + (("compensation.model",) if getattr(getattr(cfg, "compensation", None), "model", None) is not None
           else ()) + _drift_adapt(cfg)


def _drift_adapt(cfg) -> tuple[str, ...]:
    """``friction.drift`` and ``compensation.adapt`` where the config has them (the last blocks)."""
    return (("friction.drift",) if getattr(getattr(cfg, "friction", None), "drift", None) is not None else ()) \
        + (("compensation.adapt",) if getattr(getattr(cfg, "compensation", None), "adapt", None) is not None
           else ())


def thesis_loop_only(cfg, what: str) -> None:
    """Refuse, with one message, an analysis that covers the thesis's loop only for a config with other blocks."""
    extra = [b for b in blocks_of(cfg) if b not in THESIS_BLOCKS]
    if extra:
        from ..errors import UserError

        raise UserError(f"{getattr(cfg, 'source', '<config>')}: {what} covers the thesis's loop "
                        f"[x1, x2, xh] only; this config adds the block(s) {', '.join(extra)} "
                        f"(states [{', '.join(for_config(cfg).names)}]): simulate and sweep it instead")


def for_config(cfg) -> Layout:
    """The written state layout of ``cfg``'s loop: its blocks' states in order (an arm: :func:`arm`)."""
    names = getattr(cfg, "joint_names", ())
    if names:
        return arm(names, getattr(cfg, "joint_units", None) or None,
                   adapt=getattr(getattr(cfg, "compensation", None), "adapt", None) is not None)
    return compose(*(BLOCK_STATES[b] for b in blocks_of(cfg)))


ARM_STATES = (X1, X2, XH)
"""The states of an arm's joint, named ``<state>.<joint>`` (docs/model.md, 'State layout')."""


def joint_state(state: State, joint: str, unit: str | None = None) -> State:
    """``state`` of joint ``joint``: named ``x1.elbow``; ``unit``: for a prismatic joint (m, m/s)."""
    label = state.label.replace("$", "")
    return State(f"{state.name}.{joint}", unit or state.unit, state.role, f"${label}$ ({joint})",
                 f"{state.description}, joint {joint}", state.initial)


def arm(joints: Sequence[str], units: Sequence[str] | None = None, adapt: bool = False) -> Layout:
    """The layout of an arm of ``joints`` (docs/model.md, 'State layout'): every position, then every velocity, then
    every estimate, each in joint order: ``[x1.j1, x1.j2, x2.j1, x2.j2, xh.j1, xh.j2]``. ``units``: per joint
    ``rad`` (revolute, default) or ``m`` (prismatic). ``adapt``: an adaptive compensation's states follow, each
    in joint order: ``eh.<joint>``, then ``theta.Fs.<joint>``, then ``theta.Fc.<joint>``."""
    units = units or ["rad"] * len(joints)
    per = {"rad": ("rad", "rad/s", "rad/s", "rad/s"), "m": ("m", "m/s", "m/s", "m/s")}
    states = [joint_state(s, j, per[u][k]) for k, s in enumerate(ARM_STATES) for j, u in zip(joints, units,
                                                                                               strict=True)]
    if adapt:
        states += [joint_state(s, j, per[u][3] if s is EH else None) for s in BLOCK_STATES["compensation.adapt"]
                   for j, u in zip(joints, units, strict=True)]
    return Layout(states)


def joints_of(layout: Layout) -> tuple[str, ...]:
    """The joint names of an arm's layout (empty for a one-link loop)."""
    return tuple(n.split(".", 1)[1] for n in layout.names if n.startswith("x1."))


def from_names(names: Iterable[str]) -> Layout:
    """The layout of a file's ``states`` attribute; a name no block declares becomes an internal state
    without unit (the file still reads, by name); an arm's ``x1.<joint>`` names are its joints' states."""
    states = []
    for n in names:
        base, _, joint = n.partition(".")
        block, _, adapt_joint = n.rpartition(".")  # an arm's adaptation states: theta.Fs.<joint>
        if joint and base in KNOWN:
            states.append(joint_state(KNOWN[base], joint))
        elif n not in KNOWN and block in KNOWN:
            states.append(joint_state(KNOWN[block], adapt_joint))
        else:
            states.append(KNOWN.get(n, State(n, "", INTERNAL, n, n)))
    return Layout(states)

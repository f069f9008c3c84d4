"""One experiment, start to finish: config -> engine -> steady state -> summary.

Every caller that runs a config (``simulate``, gain maps, sweep workers) goes
through :func:`run`, so they all classify and summarise a run the same way.
"""

from __future__ import annotations

from dataclasses import dataclass

from . import engine
from .analysis import steady_state
from .analysis.steady_state import SteadyState


@dataclass
class Experiment:
    """A finished run: the config, its trajectory and its steady state."""

    config: object
    trajectory: engine.Trajectory
    steady: SteadyState

    @property
    def summary(self) -> dict:
        """What the result file's ``summary`` group holds."""
        traj = self.trajectory
        return {
            **self.steady.as_dict(),
            "final_state": traj.final_state.tolist(),
            "states": list(traj.states),
            "final_error": traj.final_error,
            "transitions": traj.transitions,
        }

    def as_json(self, output: str | None = None) -> dict:
        """The ``simulate --json`` object (docs/commands.md, 'fricobs simulate': the contract keys first)."""
        traj, steady = self.trajectory, self.steady
        return {
            "output": output,
            "final_state": traj.final_state.tolist(),
            "final_error": traj.final_error,
            "states": list(traj.states),
            "t_end": float(traj.t[-1]),
            "steps": traj.stats["steps"],
            "rhs_evals": traj.stats["rhs_evals"],
            "wall_s": traj.wall_s,
            "compile_s": traj.compile_s,
            "method": traj.method,
            "classification": steady.classification,
            "steady_state_error": steady.steady_state_error,
            "period": steady.period,
            "reason": steady.reason,
            "tail_suggested": steady.tail_suggested,
            "transitions": traj.transitions,
            "coordinates": traj.coordinates,
            "rtol": traj.rtol,
            "atol": traj.atol,
            "solver": traj.solver,
            **({"joints": steady.joints} if getattr(steady, "joints", None) is not None else {}),
        }


def run(cfg, progress=None, tail: float | None = None, detail: bool = True, sink=None) -> Experiment:
    """Simulate ``cfg`` and classify its last ``tail`` seconds (default: the second half).

    ``detail=False`` (sweep points): no torques or modes along the trajectory (see
    :func:`fricobs.engine.simulate`); the steady state is the same.

    ``sink`` (e.g. :class:`fricobs.results.SimulationWriter`): every row of the run goes to it
    block by block, and the trajectory keeps only the first row and the classification's window
    (full torques and modes); a sink with ``blocks(t_from)`` (the result file's rows read back a block at
    a time) is the classification's source instead, and the trajectory keeps only its first and last rows.
    The summary is the same either way.

    Raises :class:`fricobs.errors.RunError` when the solver fails and
    :class:`fricobs.errors.UserError` for settings the engine refuses.
    """
    t_end = cfg.simulation.t_end
    # a sink that reads its rows back (fricobs.results.SimulationWriter) is the classification's source: the
    # trajectory then keeps only its first and last rows, and memory one block, whatever the run's length;
    # without one, only the classification's window is kept when the rows are not wanted (detail=False)
    reread = sink is not None and hasattr(sink, "blocks")
    if reread:
        keep_from = t_end
    else:
        keep_from = None if detail and sink is None else t_end - steady_state.window(0.0, t_end, tail)
    traj = engine.simulate(cfg, progress=progress, detail=detail, keep_from=keep_from, sink=sink)
    t_first, t_last = float(traj.t[0]), float(traj.t[-1])
    t_from = t_last - steady_state.window(t_first, t_last, tail)
    if reread:
        def blocks():
            return sink.blocks(t_from)
    else:
        def blocks():
            return ((traj.t, traj.x, traj.e),)
    held = steady_state.held_states(traj.layout) if cfg.sampling is not None else ()
    if cfg.plant.arm:
        steady = steady_state.classify_arm_blocks(blocks, t_from, t_last, traj.layout, cfg.q_ref(), t_first, held)
    else:
        steady = steady_state.classify_blocks(blocks, t_from, t_last, traj.layout, t_first, held)
    return Experiment(cfg, traj, steady)

"""One experiment, start to finish: config -> engine -> steady state -> summary.

Every caller that runs a config (``simulate``, gain maps, sweep workers) goes
through :func:`run`, so they all classify and summarise a run the same way.
"""

from __future__ import annotations

from dataclasses import dataclass

from . import engine
from .analysis.steady_state import SteadyState, classify, classify_arm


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
        """The ``simulate --json`` object (DESIGN.md section 4, contract keys first)."""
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
    (full torques and modes); the summary is the same as without a sink.

    Raises :class:`fricobs.errors.RunError` when the solver fails and
    :class:`fricobs.errors.UserError` for settings the engine refuses.
    """
    t_end = cfg.simulation.t_end
    window = 0.5 * t_end if tail is None else min(float(tail), t_end)
    # without detail only the classification's window is needed: rows before it are not stored;
    # with a sink they are written there and not kept
    keep_from = None if detail and sink is None else t_end - window
    traj = engine.simulate(cfg, progress=progress, detail=detail, keep_from=keep_from, sink=sink)
    grid = bool(cfg.simulation.output_dt)
    if cfg.plant.arm:
        return Experiment(cfg, traj, classify_arm(traj.t, traj.x, traj.e, traj.layout, cfg.q_ref(), tail=tail,
                                                  grid=grid))
    return Experiment(cfg, traj, classify(traj.t, traj.x, traj.e, tail=tail, grid=grid, layout=traj.layout))

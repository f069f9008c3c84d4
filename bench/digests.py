"""Digests of every trajectory column for a fixed set of runs: a refactoring keeps the same bits.

Run it on two source trees and compare the output::

    PYTHONPATH=OLD/src python bench/digests.py > old.txt
    python bench/digests.py > new.txt
    diff old.txt new.txt          # empty: every case gave the same bits

Cases: the bench cases (bench/cases.py, every method and coordinate choice they use), the simulation
configs of configs/thesis/ (t_end capped at 60 s), and variants that reach the other engine paths
(estimate coordinates with the e = 0 restarts, the event treatment, sampled-data runs, an output grid,
explicit methods, asymmetric friction). A case prints one line: its name, the number of rows, the
steps, and a sha256 over the columns' bytes.
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

from cases import CASES  # noqa: E402

from fricobs import config, experiment  # noqa: E402
from fricobs.names import TRAJECTORY_COLUMNS  # noqa: E402

T_CAP = 60.0

SMOOTH = {"friction.treatment": None, "friction.eta": None}
VARIANTS = {
    "default": {},
    "default-estimate": {"simulation.coordinates": "estimate", "simulation.t_end": 10},
    "default-grid": {"simulation.output_dt": 0.01},
    "default-dop853": {"simulation.method": "dop853", "simulation.rtol": 1e-8},
    "default-event": {"friction.treatment": "event", "friction.eta": None},
    "default-event-estimate": {"friction.treatment": "event", "friction.eta": None,
                               "simulation.coordinates": "estimate"},
    "default-sampled": {"sampling.rate": 1000, "sampling.quantization": 3.835e-5, "simulation.t_end": 5},
    "default-sampled-event": {"sampling.rate": 500, "friction.treatment": "event", "friction.eta": None,
                              "sampling.noise": 1e-5,
                              "simulation.t_end": 5},
    "default-r105": {"compensation.r": 1.05, "observer.L": 73.5, "simulation.t_end": 30},
    "smooth-r1": {"friction.model": "smooth", "friction.eps": 1e4, **SMOOTH, "simulation.t_end": 5},
    "smooth-r09-radau": {"friction.model": "smooth", "friction.eps": 1e4, **SMOOTH, "compensation.r": 0.9,
                         "simulation.t_end": 10},
    "smooth-r1-estimate": {"friction.model": "smooth", "friction.eps": 1e4, **SMOOTH,
                           "simulation.coordinates": "estimate", "simulation.t_end": 3},
}


def digest(traj) -> str:
    h = hashlib.sha256()
    for name in TRAJECTORY_COLUMNS:
        h.update(np.ascontiguousarray(getattr(traj, name)).tobytes())
    if traj.samples is not None:
        for name in sorted(traj.samples):
            h.update(np.ascontiguousarray(traj.samples[name]).tobytes())
    return h.hexdigest()[:16]


def report(name: str, cfg) -> None:
    run = experiment.run(cfg)
    tr = run.trajectory
    print(f"{name:40s} rows={len(tr.t):8d} steps={tr.stats['steps']:8d} {run.steady.classification:12s} "
          f"{digest(tr)}", flush=True)


def main() -> None:
    default = config.load(None)
    for name, sets in VARIANTS.items():
        report(name, config.override(default, sets) if sets else default)
    for case in CASES:
        report(f"bench:{case.key}", config.loads(case.yaml(), f"bench:{case.key}"))
    for path in sorted((ROOT / "configs" / "thesis").glob("*.yaml")):
        text = path.read_text()
        if "sweep:" in text or "study:" in text:
            continue
        try:
            cfg = config.load(str(path))
        except Exception as exc:  # a config another command reads (not a simulation)
            print(f"{path.name:40s} skipped: {type(exc).__name__}")
            continue
        if cfg.simulation.t_end > T_CAP:
            cfg = config.override(cfg, {"simulation.t_end": T_CAP})
        report(path.name, cfg)


if __name__ == "__main__":
    main()

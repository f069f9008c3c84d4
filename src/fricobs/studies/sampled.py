"""Virtual experiments of thesis chapter 6 on the sampled-data loop (``make experiments``).

The thesis's chapter 6 ran the controller on a dSPACE board with an incremental encoder
(3.835e-5 rad per count at the link) and could only measure the position and the estimate. Four
studies repeat those experiments on the digital loop of docs/model.md ('The sampled-data loop'), each from one config in
``configs/experiments/`` (an ordinary config with a ``sweep:`` section, so each also runs with
``fricobs sweep``), each in its own module:

* ``jaggedness`` (:mod:`.jaggedness`): the rms of the sample-to-sample change of the estimate over the
  tail against the observer gain, the sample rate, quantization and noise, beside the closed-form
  count size ``L q`` (figures 6.3-6.5);
* ``oscillation`` (:mod:`.oscillation`): at ``L = 100 > L_c+ = 94.4``, a factorial of sample rate x
  quantization x delay for ``r = 1, 1.01, 1.05`` against the continuous loop (figures 6.4, 6.5);
* ``equilibrium-sets`` (:mod:`.equilibrium_sets`): rest states from many initial states at ``L = 95``
  for ``r = 0.8`` and ``r = 0``, against the line (5.9) and the equilibrium set (5.8)-(5.10)
  (figures 6.6, 6.7);
* ``bifurcation-r`` (:mod:`.bifurcation`): a brute-force bifurcation diagram in ``r`` through
  :mod:`fricobs.sweep` (figure 6.8).

``python -m fricobs.studies.sampled --out results/experiments`` runs them and writes
``REPORT.md`` (:mod:`.report`) with the figures, the HDF5 runs drawn in them and the sweep's table;
``--quick`` runs a reduced version of every study (for tests). This module only maps the names to the
studies; it imports the API only (config, experiment, results, plots, sweep), never the CLI or rich.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

from .._format import fmt
from . import bifurcation, equilibrium_sets, jaggedness, oscillation
from . import report as report_md
from .common import COMMAND
from .report import Section

# a study: study(out, quick=..., where=...) runs it into out and returns its report section
RUNNERS: dict[str, Callable[..., Section]] = {
    jaggedness.NAME: jaggedness.study,
    oscillation.NAME: oscillation.study,
    equilibrium_sets.NAME: equilibrium_sets.study,
    bifurcation.NAME: bifurcation.study,
}
STUDIES = tuple(RUNNERS)


def run_studies(out: Path, quick: bool = False, studies: tuple[str, ...] = STUDIES, where: Path | None = None,
                progress: Callable[[str], None] | None = None) -> list[Section]:
    """Run ``studies`` into ``out``; their report sections, timed, with their findings."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sections = []
    for name in studies:
        if progress:
            progress(f"{name} ...")
        t1 = time.perf_counter()
        section = RUNNERS[name](out, quick=quick, where=where)
        section.seconds = time.perf_counter() - t1
        sections.append(section)
        if progress:
            progress(f"{name}: {fmt(section.seconds, decimals=1, unit='s')}")
    return sections


def run_all(out: Path, quick: bool = False, studies: tuple[str, ...] = STUDIES, where: Path | None = None,
            progress: Callable[[str], None] | None = None) -> Path:
    """Run ``studies`` into ``out`` and write ``out/REPORT.md``; returns its path."""
    t0 = time.perf_counter()
    sections = run_studies(out, quick, studies, where, progress)
    return report_md.write(sections, Path(out), time.perf_counter() - t0, quick)


def main(argv: list[str] | None = None) -> int:
    """``python -m fricobs.studies.sampled --out DIR [--quick] [--only NAME ...]``."""
    ap = argparse.ArgumentParser(prog=COMMAND, description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("results/experiments"), help="output folder")
    ap.add_argument("--quick", action="store_true", help="reduced axes and short runs (a smoke test)")
    ap.add_argument("--only", action="append", choices=STUDIES, help="run only this study (repeatable)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    path = run_all(args.out, quick=args.quick, studies=tuple(args.only or STUDIES),
                   progress=lambda msg: print(msg, file=sys.stderr, flush=True))
    print(f"{path} written; run time {fmt(time.perf_counter() - t0, decimals=1, unit='s')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

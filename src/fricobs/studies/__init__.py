"""Studies: scripted families of experiments that end in a report with figures.

* :mod:`.sampled`: the virtual experiments of thesis chapter 6 on the sampled-data loop (DESIGN.md
  section 7): jaggedness of the estimate, oscillation at the super-critical gain, equilibrium sets and
  the bifurcation diagram in ``r`` (``make experiments``).

Studies use the public API only (config, experiment, results, plots, sweep); no CLI or rich imports.
"""

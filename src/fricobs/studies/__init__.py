"""Studies: scripted families of experiments that end in a report with figures.

The virtual experiments of thesis chapter 6 on the sampled-data loop (docs/model.md, 'The sampled-data loop';
``make experiments``), one module per study, each running its config (a), computing its findings as
plain data (b, a ``Findings`` dataclass) and printing them (c, ``markdown`` and its checks):

* :mod:`.jaggedness`: jaggedness of the estimate against L, rate, quantization and noise;
* :mod:`.oscillation`: oscillation at the super-critical gain;
* :mod:`.equilibrium_sets`: equilibrium sets at L = 95;
* :mod:`.bifurcation`: the bifurcation diagram in ``r``;
* :mod:`.common`: the setup's constants, loading a study's config, running a point, figures;
* :mod:`.report`: ``REPORT.md`` (the summary rows are :class:`fricobs.thesis.checks.Check` rows);
* :mod:`.sampled`: the driver, ``python -m fricobs.studies.sampled --out DIR [--quick] [--only NAME]``.

Studies use the public API only (config, experiment, results, plots, sweep); no CLI or rich imports.
"""

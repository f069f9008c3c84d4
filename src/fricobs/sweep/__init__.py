"""Parameter sweeps (docs/sweeps.md, docs/commands.md): spec, journal, executors, runner.

* :mod:`.spec`: the ``sweep:`` section and ``--axis`` options, expanded into points and validated;
* :mod:`.worker`: one point (config override, run, steady state) and batches of them;
* :mod:`.executors`: in-process, local process pool, Dask distributed;
* :mod:`.journal`: the SQLite journal of finished points and the output lock;
* :mod:`.table`: the sweep table (CSV, Markdown); :mod:`.attractors`: coexisting attractors;
* :mod:`.runner`: lock, journal, run the missing points, consolidate.

No h5py, rich or CLI imports here.
"""

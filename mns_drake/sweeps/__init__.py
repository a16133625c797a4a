"""Sweeps over seeds and settings, and tuning, on a Dask cluster.

- ``schema``: the sweep and tune files (dataclasses loaded like a
  scenario, every field checked);
- ``cluster``: the one module that talks to Dask (a ``LocalCluster`` of
  single-threaded worker processes on loopback, or an existing scheduler);
- ``runs``: each (variant, seed) as a whole run in its own folder, written
  atomically and skipped when already complete for the same scenario;
- ``aggregate``: means, standard deviations and 95 % intervals over seeds
  (``sweep.json``, ``sweep.md``, a figure);
- ``tune``: Optuna (seeded TPE) over named scenario fields, its trials run
  as tasks on the same cluster, its study kept in the output folder.
"""

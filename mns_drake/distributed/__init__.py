"""Runs split over processes: the shards of one run and the Dask cluster they
and the sweeps run on."""

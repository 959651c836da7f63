"""Fleet runs: many logs analysed on a Dask cluster, one row per log, the fleet table and figure."""

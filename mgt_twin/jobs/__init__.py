"""Long batch jobs: a checkpoint that survives a kill (:mod:`.checkpoint`) and the cases of a
job on a Dask cluster (:mod:`.scaleout`)."""

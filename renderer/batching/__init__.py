"""`renderer batch`: many renders (and comparisons) of a SPEC file on Dask.

spec.py reads and validates the SPEC and expands it into jobs; inputs.py gathers, on the
client, every file a job reads (scene text, meshes, custom shaders and their includes, twins)
so workers need none of the user's files; worker.py runs a job on a Dask worker with a warm
renderer; run.py drives the cluster and writes PNGs and batch.json as jobs complete; python.py is
`renderer.batch(...)` for Python (the package is `batching`, so that the name `renderer.batch` is
that function, never this package).
"""

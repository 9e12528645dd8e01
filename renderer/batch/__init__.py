"""`renderer batch`: many renders (and comparisons) of a SPEC file on Dask.

spec.py reads and validates the SPEC and expands it into jobs; inputs.py gathers, on the
client, every file a job reads (scene text, meshes, custom shaders and their includes, twins)
so workers need none of the user's files; worker.py runs a job on a Dask worker with a warm
renderer; run.py drives the cluster and writes PNGs and batch.json as jobs complete; python.py is
`renderer.batch(...)` for Python.

The package itself is that function: `renderer.batch` names this package once any of it is imported (the
CLI, a worker), so the package is made callable rather than shadowed by a function of the same name.
"""

from __future__ import annotations

import sys
import types


class _CallableModule(types.ModuleType):
    def __call__(self, spec_or_jobs, outdir=None, **options):
        """renderer.batch(spec_or_jobs, outdir=None, **options) -> list of job records (docs/api.md)."""
        from .python import batch

        return batch(spec_or_jobs, outdir, **options)


sys.modules[__name__].__class__ = _CallableModule

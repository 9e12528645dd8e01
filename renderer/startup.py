"""The cyclic garbage collector during a command's start-up: off while its modules load, frozen once they have.

Takes the two moments from the command-line process (renderer/process.py: `defer_collection` before
renderer.cli is imported) and from the command (renderer/cli.py: `started` once its heavy modules are in);
hands on nothing: what the imports made lives to the end of the process, so it is moved into the permanent
generation, never scanned again, and collection runs for the command's own work only. Below both process.py
and cli.py, which each call it.
"""

from __future__ import annotations

import gc

_collection_deferred = False  # set by defer_collection(): collection is off until started()


def defer_collection():
    """Turn the collector off until started(), unless someone has already turned it off."""
    global _collection_deferred
    if gc.isenabled():
        gc.disable()
        _collection_deferred = True


def started():
    """The command's heavy modules are in: freeze what exists and collect again from here on. Once, and
    only if defer_collection() turned collection off."""
    global _collection_deferred
    if _collection_deferred:
        _collection_deferred = False
        gc.freeze()
        gc.enable()

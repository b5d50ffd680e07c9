"""A worker function for tests/test_sweep.py's process-pool test, in a module of its own so
that a spawned worker imports only this (not the test module and its imports)."""

from __future__ import annotations

import os


def die_on_b(task: dict) -> dict:
    """Run "b" kills its process (as an out-of-memory kill would); the others return a row."""
    if task["run_id"] == "b":
        os._exit(3)
    return {"run_id": task["run_id"], "status": "ok", "pid": os.getpid()}

"""``slidespline sweep SCENE --set KEY=VALUES ...``: docs/sweeps.md."""

from __future__ import annotations

import sys
import time as _time
from pathlib import Path

from .common import CliError, _echo, _load


def _sweep_keys(scene) -> int:
    from ..sweep import outcome_names, settable_keys

    spec = _load(scene).spec
    print("keys (--set KEY=VALUES):")
    for k, what in settable_keys(spec).items():
        print(f"  {k:<40} {what}")
    print("outcomes (--outcome NAME; always: energies, max_residual, active.*, free.*):")
    for k in outcome_names(spec):
        print(f"  {k}")
    return 0


def cmd_sweep(args) -> int:
    """``slidespline sweep``: docs/sweeps.md."""
    from .. import sweep as sw

    if args.keys:
        return _sweep_keys(args.scene)
    if not args.set or not args.out:
        raise CliError("sweep needs --set KEY=VALUES and --out FILE.parquet (--keys lists keys)")
    if Path(args.out).suffix.lower() != ".parquet":
        raise CliError(f"--out: expected a file name ending in .parquet, got {_echo(args.out)}")
    if args.address and args.backend != "dask":
        raise CliError("--address: only with --backend dask")
    params = {}
    for item in args.set:
        key, eq, values = item.partition("=")
        if not eq or not key.strip():
            raise CliError(f"--set: expected KEY=VALUES, got {_echo(item)}")
        if key.strip() in params:
            raise CliError(f"--set {key.strip()}: given twice")
        params[key.strip()] = values
    state = {"last": 0.0, "bad": 0, "ran": 0}
    start = _time.perf_counter()

    def progress(row, done, total):
        state["bad"] += row["status"] != "ok"
        state["ran"] = done
        now = _time.perf_counter()
        if args.quiet or (now - state["last"] < 2.0 and done < total):
            return
        state["last"] = now
        print(
            f"[{done}/{total}] {now - start:.1f} s, {state['bad']} failed or diverged",
            file=sys.stderr,
        )

    try:
        table = sw.sweep(
            args.scene,
            params,
            samples=args.samples,
            seed=args.seed,
            duration=args.duration,
            steps=args.steps,
            outcomes=args.outcome or (),
            out=args.out,
            resume=not args.overwrite,
            record=args.record,
            record_rate=args.record_rate,
            backend=args.backend,
            address=args.address,
            workers=args.workers,
            progress=progress,
        )
    except sw.MissingDependency as e:
        raise CliError(str(e)) from None
    status = table.column("status").to_pylist()
    ran = state["ran"]
    kinds = {k: status.count(k) for k in ("ok", "diverged", "failed", "lost") if k in status}
    print(
        f"wrote {args.out}: {table.num_rows} runs ("
        + ", ".join(f"{v} {k}" for k, v in kinds.items())
        + f"); {ran} ran now, {table.num_rows - ran} were already in the file; "
        f"{_time.perf_counter() - start:.1f} s"
    )
    if args.record:
        print(f"records in {sw.records_dir(args.out)}")
    return 0

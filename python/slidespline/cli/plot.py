"""``slidespline plot FILE``: a ``--record`` file over time, or a sweep table (docs/sweeps.md)."""

from __future__ import annotations

from pathlib import Path

from .common import CliError, _echo


def cmd_plot(args) -> int:
    from ..record import load_record
    from ..render import plot_record

    src = Path(args.record)
    if not src.is_file():
        raise CliError(f"{src}: no such file")
    if args.png and args.out:
        raise CliError("give --png or --out, not both")
    args.png = args.png or args.out
    if src.suffix.lower() == ".parquet":
        return cmd_plot_sweep(args, src)
    if args.x or args.y:
        raise CliError("--x/--y are for a sweep table (results.parquet), not a record")
    out = Path(args.png) if args.png else src.with_suffix(".png")
    if out.suffix.lower() != ".png":
        raise CliError(f"--png: expected a file name ending in .png, got {str(out)!r}")
    plot_record(load_record(src), out)
    print(f"wrote {out}")
    return 0


def cmd_plot_sweep(args, src: Path) -> int:
    """``slidespline plot results.parquet --x KEY --y OUTCOME``: docs/sweeps.md."""
    from ..sweep import MissingDependency
    from ..sweep.plot import plot_sweep

    if not args.y:
        raise CliError("--y OUTCOME: which column of the sweep table to draw")
    out = Path(args.png) if args.png else src.with_suffix(".png")
    if out.suffix.lower() != ".png":
        raise CliError(f"--out: expected a file name ending in .png, got {_echo(str(out))}")
    try:
        plot_sweep(src, args.x, args.y, out, logx=args.logx, logy=args.logy)
    except MissingDependency as e:
        raise CliError(str(e)) from None
    print(f"wrote {out}")
    return 0

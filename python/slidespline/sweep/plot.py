"""Draw a sweep: one outcome against one swept key (``slidespline plot results.parquet``).

Runs of a grid are joined by lines, one line per combination of the other swept keys (legend);
a sweep that samples (``uniform``/``loguniform``) is drawn as points. Runs that failed or
diverged have no outcome to draw: they are marked under the axis as red crosses at their key
value, so a hole in a curve is visibly a failed run. An axis is logarithmic when its values are
all positive and span more than ``LOG_SPAN`` (or when asked).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

__all__ = ["plot_sweep", "LOG_SPAN"]

LOG_SPAN = 10.0
"""An axis whose positive values span more than a factor of 10 is drawn logarithmic (a
loguniform sweep, a time step halved four times); a range such as 0.5:4:8 stays linear."""


def _meta(table) -> dict:
    raw = (table.schema.metadata or {}).get(b"slidespline", b"{}")
    try:
        return json.loads(raw)
    except ValueError:
        return {}


def _log(values, forced: bool) -> bool:
    vals = [v for v in values if v is not None and math.isfinite(v)]
    if forced:
        return True
    return bool(vals) and min(vals) > 0 and max(vals) / min(vals) > LOG_SPAN


def _numeric(table, name: str, what: str) -> list:
    from .params import SweepError

    if name not in table.column_names:
        raise SweepError(
            f"{what} {name!r}: no such column; columns: " + ", ".join(table.column_names)
        )
    vals = table.column(name).to_pylist()
    if any(v is not None and (isinstance(v, str) or not isinstance(v, (int, float))) for v in vals):
        raise SweepError(f"{what} {name!r}: not a numeric column")
    return [None if v is None else float(v) for v in vals]


def plot_sweep(table, x: str | None, y: str, out, *, logx: bool = False, logy: bool = False):
    """Draw column ``y`` against the swept key ``x`` of a sweep table (or its Parquet path) to
    the PNG ``out``; returns the path. ``x`` may be omitted when one key was swept."""
    from ..render import _mpl
    from .params import SweepError
    from .table import read_table

    if not hasattr(table, "column_names"):
        table = read_table(table)
    meta = _meta(table)
    params = list(meta.get("parameters", []))
    if x is None:
        if len(params) != 1:
            raise SweepError(f"--x: which swept key? the sweep has {', '.join(params) or 'none'}")
        x = params[0]
    xs = _numeric(table, x, "--x")
    ys = _numeric(table, y, "--y")
    status = table.column("status").to_pylist()
    others = [p for p in params if p != x and p in table.column_names]
    groups: dict[tuple, list[int]] = {}
    for i in range(table.num_rows):
        key = tuple(table.column(p)[i].as_py() for p in others)
        groups.setdefault(key, []).append(i)
    sampled = meta.get("samples") is not None

    _, plt = _mpl()
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=110)
    for key, idx in groups.items():
        pts = sorted((xs[i], ys[i]) for i in idx if status[i] == "ok" and ys[i] is not None)
        label = (
            ", ".join(
                f"{p} = {v:g}" if isinstance(v, float) else f"{p} = {v}"
                for p, v in zip(others, key)
            )
            or None
        )
        if not pts:
            continue
        px, py = zip(*pts)
        if sampled:
            ax.plot(px, py, "o", ms=4, label=label)
        else:
            ax.plot(px, py, "o-", ms=4, lw=1.3, label=label)
    bad = [xs[i] for i in range(table.num_rows) if status[i] != "ok" and xs[i] is not None]
    if bad:
        ax.plot(
            bad,
            [0.0] * len(bad),
            "x",
            color="#c1121f",
            ms=7,
            mew=1.8,
            transform=ax.get_xaxis_transform(),
            clip_on=False,
            label=f"failed or diverged ({len(bad)})",
        )
    if _log(xs, logx):
        ax.set_xscale("log")
        ticks = sorted({v for v in xs if v is not None and v > 0})
        if len(ticks) <= 12:  # a few swept values: label them, not the decades' minor ticks
            from matplotlib.ticker import NullFormatter

            ax.set_xticks(ticks, [f"{v:g}" for v in ticks])
            ax.xaxis.set_minor_formatter(NullFormatter())
    if _log(ys, logy):
        ax.set_yscale("log")
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ok = sum(s == "ok" for s in status)
    ax.set_title(f"{meta.get('scene', 'sweep')}: {ok}/{table.num_rows} runs", fontsize=10)
    ax.grid(True, alpha=0.3)
    if len(groups) > 1 or bad:
        ax.legend(fontsize=7, frameon=False, loc="best")
    fig.tight_layout()
    out = Path(out)
    fig.savefig(out)
    plt.close(fig)
    return out

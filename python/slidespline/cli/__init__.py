"""The ``slidespline`` command line: run shipped or user scenes, list them, draw pictures.

    slidespline scenes
    slidespline info SCENE
    slidespline run SCENE [--duration T | --steps N] [--png FILE [--strip T0,T1,...]]
                          [--gif FILE] [--fps F] [--record FILE.npz] [--save FILE.toml]
    slidespline plot FILE.npz [--png out.png]
    slidespline sweep SCENE --set KEY=VALUES ... [--samples N --seed S] [--duration T | --steps N]
                      --out results.parquet [--backend local|dask --address ... --workers W]
                      [--record] [--outcome NAME ...]
    slidespline plot results.parquet --x KEY --y OUTCOME [--out fig.png]

SCENE is a shipped scene name (see ``slidespline scenes``) or a path to a scene file.

Exit status: 0 on success; 2 on any error, with one line ``slidespline: error: ...`` on stderr
and no traceback: a bad argument, an invalid scene file (its key path named), a run that failed
(the engine refused a step: a non-finite or diverged state, reported with the simulated time),
a file that cannot be written, and an internal error (a bug: ``--debug`` shows its traceback);
130 when interrupted (Ctrl-C).

One module per subcommand group: ``common`` (the user error, the progress bar, option checks),
``info`` (``scenes``, ``info``), ``run``, ``plot``, ``sweep``; the parser and ``main`` here.
"""

from __future__ import annotations

import argparse
import sys

# one module per subcommand group; their public names stay importable from ``slidespline.cli``
from .common import MAX_STEPS, CliError, Progress, _echo  # noqa: F401
from .info import cmd_info, cmd_scenes
from .plot import cmd_plot, cmd_plot_sweep  # noqa: F401
from .run import cmd_run
from .sweep import cmd_sweep

__all__ = ["main"]


# --------------------------------------------------------------------------------------------
# parser


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2 (argparse's default also prints the usage)
        msg = _one_line(message)
        self.exit(2, f"{self.prog}: error: {msg} (see {self.prog} --help)\n")


def _one_line(text: str, limit: int = 500) -> str:
    """A message on one line of at most ``limit`` characters (inputs in it are already cut)."""
    from ..scene.limits import clip

    return clip(" ".join(str(text).split()), limit)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="slidespline",
        description="Dynamic spline curves with sliding constraints: run scenes, draw pictures.",
    )
    p.add_argument("--debug", action="store_true", help="show the traceback of an internal error")
    # also accepted after the command; SUPPRESS: the command's parser keeps a --debug given first
    debug = dict(action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    s = sub.add_parser("scenes", help="list the shipped scenes")
    s.set_defaults(func=cmd_scenes)
    s.add_argument("--debug", **debug)

    s = sub.add_parser("info", help="bodies, DOFs, constraints and free variables of a scene")
    s.add_argument("scene", metavar="SCENE", help="shipped scene name or scene file")
    s.set_defaults(func=cmd_info)
    s.add_argument("--debug", **debug)

    s = sub.add_parser("run", help="run a scene headless; optionally draw or record it")
    s.add_argument("scene", metavar="SCENE", help="shipped scene name or scene file")
    g = s.add_mutually_exclusive_group()
    g.add_argument(
        "--duration",
        type=float,
        metavar="T",
        help="simulate T seconds (default: to the scene's end time)",
    )
    g.add_argument("--steps", type=int, metavar="N", help="simulate N steps")
    s.add_argument("--png", metavar="FILE", help="draw the final frame (or --strip) to FILE")
    s.add_argument(
        "--strip",
        metavar="T0,T1,...",
        help="with --png: frames at these simulated times ('view': the scene's [view] strip)",
    )
    s.add_argument("--gif", metavar="FILE", help="animate the run into FILE (Pillow writer)")
    s.add_argument(
        "--fps",
        type=float,
        metavar="F",
        help="animation frames per simulated second (default: [view] fps or 20)",
    )
    s.add_argument(
        "--record", metavar="FILE.npz", help="save time series (docs/scenes.md, 'Records')"
    )
    s.add_argument(
        "--record-rate",
        type=float,
        default=100.0,
        metavar="HZ",
        help="record frames per simulated second (default 100)",
    )
    s.add_argument("--save", metavar="FILE.toml", help="save the final state as a scene file")
    s.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_run)
    s.add_argument("--debug", **debug)

    s = sub.add_parser(
        "plot",
        help="draw a --record file over time, or a sweep table (results.parquet, --x, --y)",
    )
    s.add_argument("record", metavar="FILE", help="FILE.npz (a record) or FILE.parquet (a sweep)")
    s.add_argument("--png", metavar="FILE", help="output picture (default: FILE.png)")
    s.add_argument("--out", metavar="FILE", help="the same as --png")
    s.add_argument("--x", metavar="KEY", help="sweep: the swept key on the x axis")
    s.add_argument("--y", metavar="OUTCOME", help="sweep: the column on the y axis")
    s.add_argument("--logx", action="store_true", help="sweep: logarithmic x axis")
    s.add_argument("--logy", action="store_true", help="sweep: logarithmic y axis")
    s.set_defaults(func=cmd_plot)
    s.add_argument("--debug", **debug)

    s = sub.add_parser("sweep", help="run a scene over a grid or sample of parameters (Parquet)")
    s.add_argument("scene", metavar="SCENE", help="shipped scene name or scene file")
    s.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUES",
        help="a scene key path (world.timestep, bodies.lace.damping, constraints.NAME.KEY) and "
        "its values: a,b,c | a:b:n | uniform(a,b) | loguniform(a,b); several make a grid",
    )
    s.add_argument("--samples", type=int, metavar="N", help="draws of each distribution")
    s.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--duration", type=float, metavar="T", help="simulate T s per run")
    g.add_argument("--steps", type=int, metavar="N", help="simulate N steps per run")
    s.add_argument("--out", metavar="FILE.parquet", help="the table (resumed)")
    s.add_argument("--keys", action="store_true", help="list the scene's keys and outcomes")
    s.add_argument("--overwrite", action="store_true", help="start over instead of resuming")
    s.add_argument("--backend", choices=("local", "dask"), default="local")
    s.add_argument("--address", metavar="tcp://HOST:PORT", help="dask: the scheduler")
    s.add_argument("--workers", type=int, metavar="W", help="processes (default: one per core)")
    s.add_argument("--record", action="store_true", help="each run's time series, beside --out")
    s.add_argument("--record-rate", type=float, default=100.0, metavar="HZ")
    s.add_argument(
        "--outcome",
        action="extend",
        nargs="+",
        metavar="NAME",
        help="an extra column: constraints.NAME.force|residual|conflict, probes.NAME.force, "
        "bodies.NAME.length",
    )
    s.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    s.set_defaults(func=cmd_sweep)
    s.add_argument("--debug", **debug)

    from ..viewer import add_view_parser  # the browser viewer (viser), docs/viewer.md

    add_view_parser(sub)
    return p


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"slidespline: warning: {message}", file=sys.stderr)


def main(argv=None) -> int:
    import warnings

    saved = warnings.showwarning
    warnings.showwarning = _one_line_warning
    try:
        return _main(argv)
    finally:
        warnings.showwarning = saved


def _main(argv) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        return int(args.func(args) or 0)
    except SystemExit:
        raise
    except KeyboardInterrupt:
        print("slidespline: interrupted", file=sys.stderr)
        return 130
    except CliError as e:
        msg = str(e)
    except ValueError as e:  # SceneError is a ValueError
        msg = str(e)
    except OSError as e:
        name = _echo(str(e.filename)) if e.filename else ""
        msg = f"{e.strerror or type(e).__name__}: {name}" if name else f"{e}"
    except ImportError as e:
        if debug:
            raise
        msg = f"cannot import the engine ({e}); is slidespline installed?"
    except MemoryError:
        if debug:
            raise
        msg = "out of memory (the scene or the options ask for more than this machine has)"
    except Exception as e:  # a bug: one line here, the traceback with --debug
        if debug:
            raise
        msg = f"internal error ({type(e).__name__}: {e}); rerun with --debug for the traceback"
    print(f"slidespline: error: {_one_line(msg)}", file=sys.stderr)
    return 2

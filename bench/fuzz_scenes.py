"""Fuzz the command line with mutated shipped scenes (issue 9, "Done means").

    python bench/fuzz_scenes.py --cases 100000 --seed 1        # the long run, done once
    python bench/fuzz_scenes.py --cases 400 --json out.json  # as tests/test_fuzz_scenes.py

Each case takes a shipped scene, applies one to four seeded mutations and runs
``slidespline run FILE --steps K -q`` (sometimes ``info``, sometimes with ``--save``/``--record``
or a hostile option) through ``cli.main`` in this process. A case passes when

* the exit status is 0 or 2 (nothing escapes ``main``: no traceback),
* stderr is empty (status 0, warnings apart) or exactly one line ``slidespline: error: ...``
  of at most ``MAX_MESSAGE`` characters (status 2),
* it is no ``internal error`` (the CLI's one line for an exception it did not expect),
* it took at most ``CASE_SECONDS`` of CPU time (the process's, so that a loaded machine does not
  fail a case: case 2448 of seed 20261214 took 12.6 s of wall time for 1.2 s of CPU at load 8),
  and an alarm after ``WALL_SECONDS`` of wall time stops a case stuck in Python code.

After the run the process's peak resident memory must be below ``MEMORY_CAP_MB``. Mutations:
structural ones on the parsed document (a value replaced by an extreme number, a wrong type, a
huge count, a long string, a deep array; a key deleted, added or renamed; an array element
dropped or repeated) written back with tomli_w, and textual ones on the file (a byte changed,
the file cut, a line repeated, a deep bracket run inserted). Case ``i`` of seed ``S`` is
reproducible alone: ``--seed S --first i --cases 1 --keep DIR`` writes its file.

Exit status: 0 when every case passed, 1 otherwise; ``--json`` writes the counts.

The long run (``--cases 100000 --seed 1``, commit f17ff44, 2-core machine under load, nice 10):
100 000 cases in 856 s, 0 failed; 18 905 exited 0 and 81 095 exited 2 with one line (39 of
them a run the engine stopped); slowest case 1.99 s; peak RSS 318 MB. Before the limits, 2 000
cases of seed 5 gave 15 failures (an escaped MemoryError and OverflowError, 13 messages of over
5 000 characters) and a peak RSS of 1 388 MB. An earlier long run found the closest-point search
and surface-constraint costs now bounded in ``slidespline.scene.limits``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import random
import resource
import signal
import sys
import tempfile
import time
import warnings
from pathlib import Path

import tomli_w

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python < 3.11
    import tomli as tomllib

from slidespline import cli
from slidespline.scene import SCENES_DIR, list_scenes

CASE_SECONDS = 10.0
"""CPU-time cap of one case (s): the largest scene the limits allow (100 000 control points,
springs) builds and takes 20 steps in 0.8 s on the 2-core CI machine; 10 s catches a runaway."""
WALL_SECONDS = 60.0
"""Wall-time alarm of one case (s): catches a hang that uses no CPU; six times the CPU cap, so a
machine loaded eight-fold (the measured worst) does not trip it."""
MEMORY_CAP_MB = 1000.0
"""Peak resident memory of the fuzzing process (MB): the interpreter with the engine, NumPy and
Matplotlib takes about 150 MB, the largest allowed scene about 240 MB more; 1000 MB means that
no input got past the limits (a 10⁷-point generator took 2.7 GB before them)."""
MAX_MESSAGE = 600
"""Characters of the one error line: the CLI cuts messages to 500 plus its prefix."""
STEPS = (0, 1, 3, 10, 30)

EXTREME_NUMBERS = (
    0,
    -1,
    1,
    2,
    3,
    4,
    0.0,
    -0.0,
    5e-324,
    1e-300,
    1e-9,
    0.5,
    1.0000001,
    1e3,
    1e6,
    1e12,
    1e300,
    1e308,
    -1e308,
    math.inf,
    -math.inf,
    math.nan,
    10**7,
    10**9,
    2**31,
    2**63 - 1,
    -(2**63),
    100_001,
    99_999,
    10**30,
)
OTHER_VALUES = (
    True,
    False,
    "",
    " ",
    "x",
    "bspline",
    "Probe",
    "a" * 5000,
    "\u00e9\u4e2d\U0001f600",
    [],
    {},
    [0.0, 0.0],
    [0.0, 0.0, 0.0],
    [1e308, 1e308, 1e308],
    [[0.0, 0.0, 0.0]],
    {"type": "line", "n": 10**7},
    {"type": "polyline", "vertices": [[0, 0, 0], [1, 0, 0]], "subdivide": 10**7},
    {"type": "plane", "size": [1.0, 1.0], "n": [2000, 2000]},
)
KEYS = (
    "n",
    "subdivide",
    "samples",
    "degree",
    "timestep",
    "duration",
    "time",
    "fps",
    "dpi",
    "size",
    "s",
    "uv",
    "target",
    "stiffness",
    "mass",
    "epsilon",
    "tau",
    "knots",
    "index",
    "body",
    "type",
    "kind",
    "name",
    "active",
    "radius",
    "turns",
    "pitch",
    "sag",
    "strip",
    "samples",
    "surface_samples",
    "surface_lines",
)


def _deep(depth: int):
    v: list = []
    for _ in range(depth):
        v = [v]
    return v


def _containers(doc) -> list:
    """Every (container, key) pair of the document, tables and arrays alike."""
    out, todo = [], [doc]
    while todo:
        c = todo.pop()
        items = c.items() if isinstance(c, dict) else enumerate(c)
        for k, v in items:
            out.append((c, k))
            if isinstance(v, (dict, list)):
                todo.append(v)
    return out


def _value(rng: random.Random, old):
    r = rng.random()
    if r < 0.45:
        return rng.choice(EXTREME_NUMBERS)
    if r < 0.6 and isinstance(old, (int, float)) and not isinstance(old, bool):
        scaled = old * 10.0 ** rng.randint(-30, 30)
        return int(scaled) if isinstance(old, int) and abs(scaled) < 2**63 else scaled
    if r < 0.7:
        return _deep(rng.choice((3, 5, 13, 50, 400)))
    if r < 0.75 and isinstance(old, list) and old:
        return old * rng.choice((2, 10, 1000))
    return rng.choice(OTHER_VALUES)


def mutate_doc(rng: random.Random, doc: dict) -> None:
    """One structural mutation of a parsed scene, in place."""
    spots = _containers(doc)
    if not spots:
        return
    c, k = rng.choice(spots)
    r = rng.random()
    if r < 0.55:
        c[k] = _value(rng, c[k])
    elif r < 0.65:
        del c[k]
    elif r < 0.75 and isinstance(c, list):
        c.extend([c[k]] * rng.choice((1, 5, 200)))
    elif r < 0.85 and isinstance(c, dict):
        c[rng.choice(KEYS)] = _value(rng, None)
    elif isinstance(c, dict):  # a targeted key: find one of the dangerous names, set it
        named = [(cc, kk) for cc, kk in spots if isinstance(cc, dict) and kk in KEYS]
        if named:
            cc, kk = rng.choice(named)
            cc[kk] = _value(rng, cc[kk])
    else:
        c[k] = _value(rng, c[k])


def mutate_number(rng: random.Random, doc: dict) -> None:
    """A gentle mutation that usually keeps the scene valid: one number scaled, negated or
    nudged, so that the case reaches the engine (build and steps) rather than the schema."""
    spots = [
        (c, k)
        for c, k in _containers(doc)
        if isinstance(c[k], (int, float)) and not isinstance(c[k], bool)
    ]
    if not spots:
        return
    c, k = rng.choice(spots)
    f = rng.choice((0.0, -1.0, 0.5, 2.0, 10.0, 100.0, 1e3, 1e-3, 1e6, 1e-6, 1.01))
    v = c[k] * f
    c[k] = int(v) if isinstance(c[k], int) and abs(v) < 2**63 else v


def mutate_text(rng: random.Random, text: str) -> str:
    """One textual mutation of a scene file."""
    r = rng.random()
    lines = text.splitlines(keepends=True)
    if r < 0.25 and text:
        i = rng.randrange(len(text))
        return text[:i] + rng.choice("[]{}=,.\"'#\n0-eE+x\\\x00é") + text[i + 1 :]
    if r < 0.4:
        return text[: rng.randrange(len(text) + 1)]
    if r < 0.55 and lines:
        i = rng.randrange(len(lines))
        return "".join(lines[:i] + [lines[i]] * rng.choice((2, 3, 50)) + lines[i:])
    if r < 0.7 and lines:
        i = rng.randrange(len(lines))
        return "".join(lines[:i] + lines[i + 1 :])
    if r < 0.85:
        d = rng.choice((20, 300, 1000, 5000))
        return text + f"\nz = {'[' * d}{']' * d}\n"
    key = rng.choice(KEYS)
    val = rng.choice(("1e308", "-0", "nan", "inf", "9" * 40, '"x"', "[]", "10000000"))
    return text + f"\n[world]\n{key} = {val}\n"


def make_case(seed: int, index: int, sources: dict) -> tuple[str, list]:
    """(scene text, CLI arguments after the file name) of case ``index`` of ``seed``."""
    rng = random.Random(seed * 1_000_003 + index)
    name = rng.choice(sorted(sources))
    text = sources[name]
    if rng.random() < 0.4:  # gentle: numbers only, the scene mostly stays valid
        doc = tomllib.loads(text)
        for _ in range(rng.randint(1, 3)):
            mutate_number(rng, doc)
        text = tomli_w.dumps(doc)
    for _ in range(rng.choice((0, 0, 1, 1, 1, 2, 3, 4)) if text is not sources[name] else 1):
        if rng.random() < 0.75:
            try:
                doc = tomllib.loads(text)
                mutate_doc(rng, doc)
                text = tomli_w.dumps(doc)
            except Exception:  # the text is no TOML any more, or tomli_w cannot write the value
                text = mutate_text(rng, text)
        else:
            text = mutate_text(rng, text)
    r = rng.random()
    if r < 0.1:
        args = ["info"]
    else:
        args = ["run", "--steps", str(rng.choice(STEPS)), "-q"]
        extra = rng.random()
        if extra < 0.05:
            args += ["--save", "{tmp}/out.toml"]
        elif extra < 0.08:
            args += ["--record", "{tmp}/out.npz"]
        elif extra < 0.1:
            args += ["--fps", rng.choice(("1e-300", "nan", "1e308", "-1", "20"))]
        elif extra < 0.12:
            args = ["run", "--duration", rng.choice(("1e308", "nan", "-1", "0.002")), "-q"]
        elif extra < 0.135:  # pictures: the mutated [view] reaches Matplotlib
            args += ["--png", "{tmp}/out.png"]
        elif extra < 0.14:
            args += ["--png", "{tmp}/out.png", "--strip", "view"]
        elif extra < 0.143:
            args = ["run", "--steps", "4", "-q", "--gif", "{tmp}/out.gif"]
    return text, args


def run_case(text: str, args: list, tmp: Path) -> dict:
    """Run one case through ``cli.main``; returns its outcome (code, stderr, seconds, error)."""
    path = tmp / "scene.toml"
    path.write_bytes(text.encode("utf-8", "surrogatepass"))
    argv = [args[0], str(path)] + [a.replace("{tmp}", str(tmp)) for a in args[1:]]
    out, err = io.StringIO(), io.StringIO()
    escaped = None
    t0 = time.process_time()
    signal.setitimer(signal.ITIMER_REAL, WALL_SECONDS)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            with warnings.catch_warnings():
                warnings.simplefilter("default")
                try:
                    code = cli.main(argv)
                except SystemExit as e:  # argparse's own exit
                    code = e.code if isinstance(e.code, int) else 2
    except _Timeout:
        code, escaped = None, "timeout"
    except BaseException as e:  # noqa: BLE001 - anything escaping main is a failure
        code, escaped = None, f"{type(e).__name__}: {e}"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
    return {
        "code": code,
        "stderr": err.getvalue(),
        "seconds": time.process_time() - t0,
        "escaped": escaped,
    }


class _Timeout(BaseException):
    pass


def _alarm(signum, frame):
    raise _Timeout()


def verdict(res: dict) -> str | None:
    """None if the case passed, else why not."""
    if res["escaped"]:
        return "escaped: " + res["escaped"][:200]
    if res["seconds"] > CASE_SECONDS:
        return f"took {res['seconds']:.1f} s"
    lines = [ln for ln in res["stderr"].splitlines() if not ln.startswith("slidespline: warning:")]
    if "Traceback" in res["stderr"]:
        return "traceback on stderr"
    if res["code"] == 0:
        return None if not lines else f"status 0 with stderr {lines[:2]!r}"
    if res["code"] != 2:
        return f"exit status {res['code']!r}"
    if len(lines) != 1:
        return f"{len(lines)} lines on stderr: {lines[:3]!r}"
    if not (lines[0].startswith("slidespline: error: ") or ": error: " in lines[0]):
        return f"not an error line: {lines[0][:200]!r}"
    if len(lines[0]) > MAX_MESSAGE:
        return f"a {len(lines[0])}-character message"
    if "internal error (" in lines[0]:  # one line, but a bug the CLI caught
        return lines[0][:300]
    return None


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def fuzz(cases: int, seed: int, first: int = 0, keep: Path | None = None, log=None) -> dict:
    """Run ``cases`` cases from ``first``; returns the counts and the failures."""
    sources = {n: (SCENES_DIR / f"{n}.toml").read_text(encoding="utf-8") for n in list_scenes()}
    signal.signal(signal.SIGALRM, _alarm)
    counts = {"cases": 0, "exit 0": 0, "exit 2": 0, "failed": 0}
    by_first_word: dict = {}
    failures = []
    slowest = 0.0
    t_start = time.perf_counter()
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for i in range(first, first + cases):
            text, args = make_case(seed, i, sources)
            res = run_case(text, args, tmp)
            why = verdict(res)
            counts["cases"] += 1
            slowest = max(slowest, res["seconds"])
            if why is None:
                counts[f"exit {res['code']}"] += 1
                if res["code"] == 2:
                    kind = _kind(res["stderr"])
                    by_first_word[kind] = by_first_word.get(kind, 0) + 1
            else:
                counts["failed"] += 1
                failures.append({"index": i, "why": why, "args": args})
                if keep is not None:
                    keep.mkdir(parents=True, exist_ok=True)
                    (keep / f"case-{seed}-{i}.toml").write_bytes(
                        text.encode("utf-8", "surrogatepass")
                    )
            if log is not None and (i - first + 1) % 5000 == 0:
                print(
                    f"{i - first + 1} cases, {counts['failed']} failed, "
                    f"{time.perf_counter() - t_start:.0f} s, peak {peak_rss_mb():.0f} MB",
                    file=log,
                    flush=True,
                )
    return {
        "seed": seed,
        "first": first,
        **counts,
        "simulation_failed": by_first_word.get("simulation failed at", 0),
        "errors_by_key": dict(sorted(by_first_word.items(), key=lambda kv: -kv[1])[:40]),
        "slowest_case_s": slowest,
        "wall_s": time.perf_counter() - t_start,
        "peak_rss_mb": peak_rss_mb(),
        "memory_cap_mb": MEMORY_CAP_MB,
        "case_cap_s": CASE_SECONDS,
        "failures": failures[:50],
    }


def _kind(stderr: str) -> str:
    """What an error line is about: its key path's last name, or the first words."""
    line = stderr.strip().splitlines()[-1] if stderr.strip() else ""
    parts = line.split(": ")
    if len(parts) >= 4 and parts[2].endswith(".toml"):
        key = parts[3]
        return key.split(".")[-1].split("[")[0] if " " not in key else " ".join(key.split()[:3])
    return " ".join(line.split()[2:5])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--first", type=int, default=0, help="index of the first case")
    ap.add_argument("--keep", type=Path, default=None, help="write failing scene files here")
    ap.add_argument("--json", type=Path, default=None, help="write the counts here")
    a = ap.parse_args(argv)
    os.environ.setdefault("MPLBACKEND", "Agg")
    res = fuzz(a.cases, a.seed, a.first, a.keep, log=sys.stdout)
    summary = {k: v for k, v in res.items() if k != "failures"}
    print(json.dumps(summary, indent=1))
    for f in res["failures"][:20]:
        print(f"FAILED case {f['index']}: {f['why']} ({' '.join(f['args'])})")
    if a.json is not None:
        a.json.write_text(json.dumps(res, indent=1))
    ok = res["failed"] == 0 and res["peak_rss_mb"] <= MEMORY_CAP_MB
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

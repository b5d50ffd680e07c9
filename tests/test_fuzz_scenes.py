"""Issue 9 "Done means": the CLI fuzzed with mutated shipped scenes (bench/fuzz_scenes.py).

A fixed seed and case count, in a fresh interpreter so that its peak memory is the fuzzing's
own: every case exits 0 or 2 with at most one error line and no traceback, within the per-case
time cap, and the process stays under the memory cap (both caps are stated, with where they
come from, in bench/fuzz_scenes.py). About 30 s on the 2-core CI machine. The long run
(>= 10^5 cases) is ``python bench/fuzz_scenes.py --cases 100000``.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SEED, CASES = 20261214, 4000


def _harness():
    spec = importlib.util.spec_from_file_location("fuzz_scenes", ROOT / "bench" / "fuzz_scenes.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_fuzzed_scenes_exit_0_or_2_with_one_line(tmp_path):
    fz = _harness()
    out = tmp_path / "fuzz.json"
    r = subprocess.run(
        [
            sys.executable,
            str(ROOT / "bench" / "fuzz_scenes.py"),
            "--cases",
            str(CASES),
            "--seed",
            str(SEED),
            "--json",
            str(out),
            "--keep",
            str(tmp_path / "failed"),
        ],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=tmp_path,
    )
    res = json.loads(out.read_text())
    assert res["cases"] == CASES, r.stdout + r.stderr
    assert res["failed"] == 0, "\n".join(
        f"case {f['index']} (seed {SEED}): {f['why']}" for f in res["failures"]
    )
    assert res["peak_rss_mb"] <= fz.MEMORY_CAP_MB, res
    assert res["slowest_case_s"] <= fz.CASE_SECONDS, res
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    # not vacuous: a good share of the mutants are valid and run, and many reach the engine's
    # own checks or the schema's size limits (counts of this seed: see the JSON)
    assert res["exit 0"] >= CASES // 10, res
    assert res["exit 2"] >= CASES // 2, res


def test_verdict_catches_each_kind_of_failure():
    """The harness's judge, on hand-made outcomes: it must flag each broken promise."""
    v = _harness().verdict
    ok = {"code": 2, "stderr": "slidespline: error: f: k: bad\n", "seconds": 0.1, "escaped": None}
    assert v(ok) is None
    assert v({**ok, "code": 0, "stderr": ""}) is None
    assert v({**ok, "code": 0, "stderr": "slidespline: warning: conflict\n"}) is None
    bad = [
        {**ok, "escaped": "OverflowError: cannot convert float infinity to integer"},
        {**ok, "stderr": "Traceback (most recent call last):\n  x\nValueError: y\n"},
        {**ok, "stderr": "usage: slidespline run ...\nslidespline: error: x\n"},
        {**ok, "code": 1},
        {**ok, "code": 0, "stderr": "something\n"},
        {**ok, "seconds": 11.0},
        {**ok, "stderr": "slidespline: error: " + "x" * 700 + "\n"},
        {
            **ok,
            "stderr": "slidespline: error: internal error (KeyError: 'a'); rerun with --debug\n",
        },
    ]
    for b in bad:
        assert v(b) is not None, b


def test_cases_are_reproducible():
    fz = _harness()
    sources = {"a": (ROOT / "python/slidespline/scenes/shoelace.toml").read_text()}
    assert fz.make_case(7, 123, sources) == fz.make_case(7, 123, sources)
    assert fz.make_case(7, 123, sources) != fz.make_case(7, 124, sources)

"""Hand-made mutations of the engine's equations, and whether the test-suite notices them.

Issue 13's mutation study: each mutant is a small textual change of one equation in
``crates/slidespline/src`` (the assembly of eq. 8-10, the solvers of eq. 12/13, the
integrator, the bodies' matrices and forces, the constraint kinds). For every mutant the
script applies the change to a *separate* git worktree (never the shared one), rebuilds the
extension there, runs the test command, records killed/survived, the first failing test and
the time, and restores the file. Results are written as JSON lines; ``bench/MUTATIONS.md``
holds the table of the committed study.

Set up a worktree once (its own venv and target directory)::

    git -C /work/main worktree add --detach /work/mut HEAD
    cd /work/mut && python3 -m venv .venv && .venv/bin/pip install "maturin>=1.7,<2"
    CARGO_TARGET_DIR=/work/mut/target PATH=/work/mut/.venv/bin:$PATH \\
        .venv/bin/pip install --no-build-isolation -e ".[test]"

then, from that worktree::

    .venv/bin/python bench/mutations.py --check              # every snippet applies once
    .venv/bin/python bench/mutations.py --out run1.jsonl     # all mutants
    .venv/bin/python bench/mutations.py --only M01,M02 --out run2.jsonl \\
        --pytest-args="-k 'not test_unstable_epsilon'"

The test command is ``pytest -x -q`` over ``tests/`` without the browser tests
(``--ignore=tests/test_viewer.py``) plus ``--pytest-args``; with ``--cargo`` a mutant that
survives pytest is also run against ``cargo test --release -p slidespline``. Rebuilds use
``maturin develop --release`` with LTO off and incremental codegen (about 20 s per mutant on
two cores); the script checks that the extension the venv imports was really replaced.

A mutant names its file by the path's tail (``"world.rs"``, ``"solver/mod.rs"``) so that it
still applies after files move; each snippet must occur exactly once in exactly one
matching file, or the mutant is reported as ``stale`` (not run).
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import os
import re
import shlex
import subprocess
import sys
import time
from pathlib import Path

SRC = Path("crates/slidespline/src")
EXTENSION = Path("python/slidespline/_core.abi3.so")


@dataclasses.dataclass(frozen=True)
class Mutant:
    """One mutation: ``edits`` are (original snippet, replacement) pairs in the file ``file``;
    ``variants`` are the same mutation spelled for other versions of the code (tried in turn)."""

    id: str
    file: str
    edits: tuple[tuple[str, str], ...]
    what: str
    variants: tuple[tuple[tuple[str, str], ...], ...] = ()


def m(id_: str, file: str, what: str, *edits: tuple[str, str]) -> Mutant:
    return Mutant(id_, file, tuple(edits), what)


def also(mutant: Mutant, *edits: tuple[str, str]) -> Mutant:
    """``mutant`` with one more spelling of its edits."""
    return dataclasses.replace(mutant, variants=(*mutant.variants, tuple(edits)))


# The 1 % mass change that keeps every row sum: off-diagonal entries scaled by 0.99 and the
# removed amount added to the diagonal (M' = M + 0.01 L, L the Laplacian of M's off-diagonal
# part: still symmetric positive definite, same total mass and the same gravity per row).
_MASS_ROWSUM = """let mass = {
            let mut m = Band::combine(params.mass, &g, 0.0, &g);
            let (n, p) = (m.n(), m.bandwidth());
            let orig = m.clone();
            for i in 0..n {
                for j in i.saturating_sub(p)..(i + p + 1).min(n) {
                    if i != j {
                        let v = 0.01 * orig.get(i, j);
                        m.add(i, j, -v);
                        m.add(i, i, v);
                    }
                }
            }
            m
        };"""

MUTANTS: list[Mutant] = [
    # --- the three of issue 13 ------------------------------------------------------------
    m(
        "M01",
        "world.rs",
        "eq. 10: drop the sigma-dot terms 2 P'_q(s) s' + P''(s) s'^2 (the `quad` accumulation)",
        ("quad[a] += t.sign * 2.0 * te.dvd[k][a] * sd;", ""),
        ("quad[a] += t.sign * te.d2v[k][l][a] * sd * sd2;", "let _ = sd2;"),
    ),
    m(
        "M02",
        "world.rs",
        "integrator: flip the sign of sigma'' (s' -= h s'')",
        ("let v = f.velocity + h * sacc;", "let v = f.velocity - h * sacc;"),
    ),
    m(
        "M03",
        "curve.rs",
        "curve mass matrix changed by 1 % keeping its row sums (off-diagonal x0.99, moved to the"
        " diagonal)",
        ("let mass = Band::combine(params.mass, &g, 0.0, &g);", _MASS_ROWSUM),
    ),
    # --- constraint stabilisation (eq. 8-10 with Baumgarte) --------------------------------
    m(
        "M04",
        "world.rs",
        "Baumgarte: 2/tau -> 1/tau on g'",
        ("- 2.0 * inv_tau * gd -", "- inv_tau * gd -"),
    ),
    m(
        "M05",
        "world.rs",
        "Baumgarte: drop the g / tau^2 term",
        ("- 2.0 * inv_tau * gd - inv_tau * inv_tau * gv);", "- 2.0 * inv_tau * gd - 0.0 * gv);"),
    ),
    m(
        "M06",
        "world.rs",
        "eq. 10: P'(s) s' missing from g' (the constraint velocity ignores the sliding)",
        ("vel[a] += t.sign * te.dv[k][a] * sd;", ""),
    ),
    m(
        "M07",
        "world.rs",
        "eq. 10: 2 P'_q(s) s' -> P'_q(s) s' (factor 2 lost)",
        ("quad[a] += t.sign * 2.0 * te.dvd[k][a] * sd;", "quad[a] += t.sign * te.dvd[k][a] * sd;"),
    ),
    m(
        "M08",
        "world.rs",
        "Ls = dg/dsigma with the wrong sign",
        ("dsig[j][a] += t.sign * te.dv[k][a];", "dsig[j][a] -= t.sign * te.dv[k][a];"),
    ),
    m(
        "M09",
        "body.rs",
        "eq. 10: P''(s) replaced by P'(s) in the s'^2 term (derivative order)",
        ("out.d2v[0][0] = e.combine(k + 2, &c.q);", "out.d2v[0][0] = e.combine(k + 1, &c.q);"),
    ),
    # --- epsilon resolution (eq. 13) and the exact one (system 12) -------------------------
    m(
        "M10",
        "solver/mod.rs",
        "eq. 13: eps_j = epsilon |Ls|^2 / s_bar -> epsilon |Ls|^2 (no s_bar scaling)",
        ("*cwj = s_bar / (epsilon * l2);", "*cwj = 1.0 / (epsilon * l2);"),
    ),
    m(
        "M11",
        "solver/mod.rs",
        "eq. 13: epsilon effectively x10 (consistent in D and in sigma'')",
        ("*cwj = s_bar / (epsilon * l2);", "*cwj = s_bar / (10.0 * epsilon * l2);"),
    ),
    m(
        "M12",
        "solver/mod.rs",
        "eq. 13: sigma'' = Ls^T lambda / eps_j recovered with half the weight used in D",
        ("out.push((id, cw[j] * dot));", "out.push((id, 0.5 * cw[j] * dot));"),
    ),
    m(
        "M13",
        "solver/mod.rs",
        "system 12: back-substitution R x = y with the wrong sign (rank >= 2 groups)",
        ("v -= r[j * rank + k] * y[j];", "v += r[j * rank + k] * y[j];"),
    ),
    m(
        "M14",
        "solver/mod.rs",
        "regularisation delta = 1e-8 s_bar -> 1e-4 s_bar",
        ("pub const DELTA_REL: f64 = 1e-8;", "pub const DELTA_REL: f64 = 1e-4;"),
    ),
    m(
        "M15",
        "world.rs",
        "s_bar estimate: sum |w_i| / M_ii instead of sum w_i^2 / M_ii (changes eps_j and delta)",
        ("wm += td.w[i] * td.w[i] / m;", "wm += td.w[i].abs() / m;"),
    ),
    # --- integrator and clamp/exit --------------------------------------------------------
    m(
        "M16",
        "world.rs",
        "integrator: explicit Euler for q (q += h q'_old) instead of semi-implicit",
        (
            "let x = [bq[i][0] + h * v[0], bq[i][1] + h * v[1], bq[i][2] + h * v[2]];",
            "let x = [bq[i][0] + h * bqd[i][0], bq[i][1] + h * bqd[i][1],"
            " bq[i][2] + h * bqd[i][2]];",
        ),
    ),
    m(
        "M17",
        "world.rs",
        "clamp: release when the force points outward (sign of the release test flipped)",
        (
            "if (f.value >= 1.0 && force < 0.0) || (f.value <= 0.0 && force > 0.0) {",
            "if (f.value >= 1.0 && force > 0.0) || (f.value <= 0.0 && force < 0.0) {",
        ),
    ),
    m(
        "M18",
        "world.rs",
        "domain exit at s > 0.95 instead of s > 1",
        ("} else if (0.0..=1.0).contains(&x) {", "} else if (0.0..=0.95).contains(&x) {"),
    ),
    # --- bodies: mass, stiffness, gravity, damping ----------------------------------------
    m(
        "M19",
        "curve.rs",
        "curve stretch weight x1.01 (alpha K1 at creation)",
        (
            "let stiffness = Band::combine(params.stretch, &k1, params.bend, &k2);",
            "let stiffness = Band::combine(1.01 * params.stretch, &k1, params.bend, &k2);",
        ),
    ),
    m(
        "M20",
        "curve.rs",
        "curve bending uses K1 = int b' b' instead of K2 = int b'' b''",
        ("let k2 = basis.gram(2, 2);", "let k2 = basis.gram(1, 1);"),
    ),
    m(
        "M21",
        "curve.rs",
        "curve gravity force x1.01 (energy unchanged)",
        ("fi[x] = m * int * gravity[x] - fi[x];", "fi[x] = 1.01 * m * int * gravity[x] - fi[x];"),
    ),
    m(
        "M22",
        "curve.rs",
        "curve elastic energy 1/2 q^T K q -> q^T K q (forces unchanged)",
        ("0.5 * self.stiffness.quad3(&self.q)", "self.stiffness.quad3(&self.q)"),
    ),
    m(
        "M23",
        "schur.rs",
        "Schur path: damping acceleration -2 gamma q' instead of -gamma q'",
        (
            "[r[0] - g * v[0], r[1] - g * v[1], r[2] - g * v[2]]",
            "[r[0] - 2.0 * g * v[0], r[1] - 2.0 * g * v[1], r[2] - 2.0 * g * v[2]]",
        ),
    ),
    m(
        "M24",
        "curve.rs",
        "curve damping force +gamma M q' (KKT path; sign flipped)",
        ("fi[x] -= g * t[x];", "fi[x] += g * t[x];"),
    ),
    m(
        "M25",
        "basis.rs",
        "uniform B-spline basis matrix: one t^3 coefficient 0.5 -> 0.51",
        ("[4.0 / 6.0, 0.0, -1.0, 0.5],", "[4.0 / 6.0, 0.0, -1.0, 0.51],"),
    ),
    # --- forces ---------------------------------------------------------------------------
    m(
        "M26",
        "springs.rs",
        "discrete springs: stretch rest lengths x1.01",
        (
            "let rest_stretch = pts.windows(2).map(|w| norm(sub(w[1], w[0]))).collect();",
            "let rest_stretch = pts.windows(2).map(|w| 1.01 * norm(sub(w[1], w[0]))).collect();",
        ),
    ),
    m(
        "M27",
        "springs.rs",
        "discrete springs: the bending springs use the stretch stiffness",
        ("(2, &self.rest_bend, self.params.bend)", "(2, &self.rest_bend, self.params.stretch)"),
    ),
    also(
        m(
            "M28",
            "world.rs",
            "probe force k (P - target) instead of k (target - P)",
            (
                "p.stiffness * (p.target[a] - te.value[a])",
                "p.stiffness * (te.value[a] - p.target[a])",
            ),
        ),
        (
            "self.stiffness * (self.target[a] - te.value[a])",
            "self.stiffness * (te.value[a] - self.target[a])",
        ),
    ),
    m(
        "M29",
        "surface.rs",
        "cloth springs: force x1.01 (energy unchanged)",
        ("let s = k * (l - l0) / l;", "let s = 1.01 * k * (l - l0) / l;"),
    ),
    m(
        "M30",
        "surface.rs",
        "surface thin plate: 2 beta K1u (x) K1v -> beta K1u (x) K1v (Kronecker factor)",
        (
            "Self::kron_add(k1u, k1v, 2.0 * be, x, out, tmp);",
            "Self::kron_add(k1u, k1v, be, x, out, tmp);",
        ),
    ),
    m(
        "M31",
        "surface.rs",
        "surface membrane: alpha (G_u (x) K1_v) x1.01 (anisotropic stretch)",
        (
            "Self::kron_add(gu, k1v, al, x, out, tmp);",
            "Self::kron_add(gu, k1v, 1.01 * al, x, out, tmp);",
        ),
    ),
    # --- constraint kinds -----------------------------------------------------------------
    m(
        "M32",
        "tangent_sliding.rs",
        "direction-only tangent: the second perpendicular row repeats the first",
        ("Ok([n1, cross(u, n1)])", "Ok([n1, n1])"),
    ),
    m(
        "M33",
        "curvature_sliding.rs",
        "curvature sliding constrains P'(s) (order 1) instead of P''(s)",
        (
            "terms: vec![Term::curve(body, 2, Param::Free(free), 1.0)],",
            "terms: vec![Term::curve(body, 1, Param::Free(free), 1.0)],",
        ),
    ),
    m(
        "M34",
        "link.rs",
        "link: g = P_a + P_b (sign of side b)",
        ('[("a", a, 1.0), ("b", b, -1.0)]', '[("a", a, 1.0), ("b", b, 1.0)]'),
    ),
    m(
        "M35",
        "double_sliding.rs",
        "double sliding: second strand's term with weight -0.99 instead of -1",
        (
            "Term::curve(body, 0, Param::NewFree(1), -1.0)",
            "Term::curve(body, 0, Param::NewFree(1), -0.99)",
        ),
    ),
    # --- added after run 2 (probing the extended suite) ---------------------------------
    m(
        "M37",
        "kkt.rs",
        "sparse KKT path: lambda returned with the wrong sign (clamp release, conflicts)",
        (
            "sol.lambda.extend(ws.x[n_dof..].iter().map(|y| -y));",
            "sol.lambda.extend(ws.x[n_dof..].iter().copied());",
        ),
    ),
    m(
        "M38",
        "transform.rs",
        "system 12: sigma'' = R^-1 Q^T E_raw (the L A part dropped)",
        ("q[k * raw + i] * (self.e_raw[i] - la_raw[i])", "q[k * raw + i] * self.e_raw[i]"),
    ),
    m(
        "M39",
        "tangent_sliding.rs",
        "direction-only tangent: helper axis the MOST aligned with T (the same plane, but"
        " degenerate rows when T lies along an axis)",
        ("(0..3).min_by(|&a, &b| u[a].abs()", "(0..3).max_by(|&a, &b| u[a].abs()"),
    ),
    m(
        "M40",
        "body/mod.rs",
        "eq. 10 on surfaces: the mixed term 2 P_uv u' v' dropped",
        (
            "out.d2v = [[at(ku + 2, kv, &s.q), uv], [uv, at(ku, kv + 2, &s.q)]];",
            "out.d2v = [[at(ku + 2, kv, &s.q), [0.0; 3]], [[0.0; 3], at(ku, kv + 2, &s.q)]];",
        ),
    ),
    m(
        "M41",
        "body/mod.rs",
        "eq. 10 on surfaces: P_u' and P_v' swapped in the 2 P'_q(s) s' term",
        (
            "out.dvd = [at(ku + 1, kv, &s.qd), at(ku, kv + 1, &s.qd)];",
            "out.dvd = [at(ku, kv + 1, &s.qd), at(ku + 1, kv, &s.qd)];",
        ),
    ),
    m(
        "M42",
        "springs.rs",
        "discrete springs: bending rest lengths x1.01",
        (
            "let rest_bend = pts.windows(3).map(|w| norm(sub(w[2], w[0]))).collect();",
            "let rest_bend = pts.windows(3).map(|w| 1.01 * norm(sub(w[2], w[0]))).collect();",
        ),
    ),
    m(
        "M43",
        "running_knot.rs",
        "running knot: anchor term weight -0.99 instead of -1",
        (
            "Term::curve(body, 0, Param::Fixed(anchor), -1.0)",
            "Term::curve(body, 0, Param::Fixed(anchor), -0.99)",
        ),
    ),
    m(
        "M44",
        "body/mod.rs",
        "fixed control point: row weight 0.99 (Jacobian inconsistent with g = q_k - A)",
        ("out.data.w[0] = 1.0;", "out.data.w[0] = 0.99;"),
    ),
    m(
        "M45",
        "surface.rs",
        "surface M^-1 (Schur path) scaled by 1.01 (KKT path unchanged)",
        ("let inv_m = 1.0 / self.params.mass;", "let inv_m = 1.01 / self.params.mass;"),
    ),
    m(
        "M46",
        "surface.rs",
        "surface diag M estimate x4 (s_bar, eps_j and delta on surfaces)",
        (
            "self.params.mass * self.g[0].get(i / nv, i / nv) * self.g[1].get(i % nv, i % nv)",
            "4.0 * self.params.mass * self.g[0].get(i / nv, i / nv)"
            " * self.g[1].get(i % nv, i % nv)",
        ),
    ),
    m(
        "M47",
        "settings.rs",
        "Baumgarte default tau = 2 h -> 3 h",
        ("pub const DEFAULT_TAU_STEPS: f64 = 2.0;", "pub const DEFAULT_TAU_STEPS: f64 = 3.0;"),
    ),
    m(
        "M48",
        "curve.rs",
        "curve gravity energy x1.01 (force unchanged)",
        (
            ".map(|(p, int)| m * int * (p[0] * gravity[0] + p[1] * gravity[1]"
            " + p[2] * gravity[2]))",
            ".map(|(p, int)| 1.01 * m * int * (p[0] * gravity[0] + p[1] * gravity[1]"
            " + p[2] * gravity[2]))",
        ),
    ),
    m(
        "M36",
        "fixed_point.rs",
        "fixed point on a surface: weights at (u, u) instead of (u, v)",
        (
            "terms: vec![Term::surface(body, [0, 0], [Param::Fixed(uv[0]), Param::Fixed(uv[1])],"
            " 1.0)],",
            "terms: vec![Term::surface(body, [0, 0], [Param::Fixed(uv[0]), Param::Fixed(uv[0])],"
            " 1.0)],",
        ),
    ),
]


# ------------------------------------------------------------------------------------------


def locate(root: Path, mutant: Mutant) -> tuple[Path | None, tuple, str]:
    """The one file under ``root/SRC`` that holds every snippet of one spelling exactly once:
    among the files ending with ``mutant.file`` first, else among all (the code may have
    moved). Returns the file, the edits that apply there, and why not if none does."""
    every = sorted((root / SRC).rglob("*.rs"))
    named = [p for p in every if p.as_posix().endswith(mutant.file)]
    for edits in (mutant.edits, *mutant.variants):
        for candidates in (named, every):
            hits = [p for p in candidates if all(p.read_text().count(o) == 1 for o, _ in edits)]
            if len(hits) == 1:
                return hits[0], edits, ""
            if hits:
                break
    counts = {
        str(p.relative_to(root)): [p.read_text().count(old) for old, _ in mutant.edits]
        for p in named
    }
    return None, (), f"stale: snippet counts per candidate file {counts}"


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.exists() else ""


def build_env(root: Path) -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault("CARGO_TARGET_DIR", str(root / "target"))
    env["CARGO_PROFILE_RELEASE_LTO"] = "false"
    env["CARGO_PROFILE_RELEASE_CODEGEN_UNITS"] = "16"
    env["CARGO_PROFILE_RELEASE_INCREMENTAL"] = "true"
    env["PATH"] = f"{root / '.venv' / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    return env


def rebuild(root: Path) -> tuple[bool, str]:
    cmd = ["nice", "-n", "10", str(root / ".venv/bin/maturin"), "develop", "--release", "-q"]
    p = subprocess.run(cmd, cwd=root, env=build_env(root), capture_output=True, text=True)
    return p.returncode == 0, (p.stdout + p.stderr)[-3000:]


def run_pytest(root: Path, extra: list[str], timeout: float) -> tuple[bool, str, str]:
    """(passed, first failing test, output tail)."""
    cmd = [
        str(root / ".venv/bin/python"), "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
        "--ignore=tests/test_viewer.py", *extra,
    ]  # fmt: skip
    try:
        p = subprocess.run(
            ["nice", "-n", "10", *cmd], cwd=root, capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        return False, f"timeout after {timeout:.0f} s", ""
    out = p.stdout + p.stderr
    killer = ""
    for line in out.splitlines():
        hit = re.match(r"^(FAILED|ERROR) (\S+)", line)
        if hit:
            killer = hit.group(2)
            break
    if p.returncode != 0 and not killer:
        killer = f"pytest exit {p.returncode}"
    return p.returncode == 0, killer, out[-2500:]


def run_cargo(root: Path, timeout: float) -> tuple[bool, str, str]:
    cmd = ["nice", "-n", "10", "cargo", "test", "--release", "-q", "-p", "slidespline"]
    try:
        p = subprocess.run(
            cmd, cwd=root, env=build_env(root), capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        return False, f"cargo timeout after {timeout:.0f} s", ""
    out = p.stdout + p.stderr
    failed = re.findall(r"^---- (\S+) stdout ----", out, flags=re.M)
    if p.returncode != 0:
        return False, "cargo: " + (failed[0] if failed else f"exit {p.returncode}"), out[-2500:]
    return True, "", out[-500:]


def apply(path: Path, edits: tuple) -> str:
    original = path.read_text()
    text = original
    for old, new in edits:
        text = text.replace(old, new, 1)
    path.write_text(text)
    return original


def report(paths: list[Path]) -> str:
    """A markdown table of result files (one column per file, e.g. run 1 and run 2)."""
    runs = []
    for path in paths:
        recs = {}
        for line in path.read_text().splitlines():
            if line.strip():
                rec = json.loads(line)
                recs[rec["id"]] = rec
        runs.append(recs)
    head = "| mutant | file | mutation | " + " | ".join(p.stem for p in paths) + " |"
    rows = [head, "|" + "---|" * (3 + len(paths))]
    for x in MUTANTS:
        cells = []
        for recs in runs:
            rec = recs.get(x.id)
            if rec is None:
                cells.append("—")
            elif rec["outcome"] == "killed":
                cells.append(f"killed by `{rec['killer']}` ({rec['seconds']:.0f} s)")
            else:
                cells.append(f"**{rec['outcome']}** ({rec['seconds']:.0f} s)")
        paths = [r[x.id]["path"] for r in runs if x.id in r and "path" in r[x.id]]
        where = paths[-1].removeprefix(f"{SRC.as_posix()}/") if paths else x.file
        rows.append(f"| {x.id} | {where} | {x.what} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", type=Path, default=Path(__file__).resolve().parent.parent)
    ap.add_argument("--only", default="", help="comma-separated mutant ids (default: all)")
    ap.add_argument("--out", type=Path, help="JSON-lines file to append results to")
    ap.add_argument("--pytest-args", default="", help="extra pytest arguments (one string)")
    ap.add_argument("--cargo", action="store_true", help="also run cargo test on pytest survivors")
    ap.add_argument("--check", action="store_true", help="only check that every mutant applies")
    ap.add_argument("--list", action="store_true", help="print the mutants and exit")
    ap.add_argument("--timeout", type=float, default=900.0, help="per test command (s)")
    ap.add_argument("--report", type=Path, nargs="+", help="print a markdown table of results")
    args = ap.parse_args(argv)
    if args.report:
        print(report(args.report))
        return 0
    root = args.root.resolve()
    chosen = [x for x in MUTANTS if not args.only or x.id in args.only.split(",")]
    if args.list:
        for x in chosen:
            print(f"{x.id}  {x.file:22s} {x.what}")
        return 0
    if args.check:
        bad = 0
        for x in chosen:
            path, _, why = locate(root, x)
            print(f"{x.id}: {path.relative_to(root) if path else why}")
            bad += path is None
        return 1 if bad else 0
    if root == Path("/work/main"):
        print("refusing to mutate the shared worktree /work/main; use your own worktree")
        return 2
    extra = shlex.split(args.pytest_args)
    ok, log = rebuild(root)
    if not ok:
        print("the unmutated engine does not build:\n" + log)
        return 2
    passed, killer, out = run_pytest(root, extra, args.timeout)
    if not passed:
        print(f"the unmutated engine fails the test command ({killer}):\n{out}")
        return 2
    pristine = digest(root / EXTENSION)
    results = []
    try:
        for x in chosen:
            path, edits, why = locate(root, x)
            rec = {"id": x.id, "file": x.file, "what": x.what, "pytest_args": args.pytest_args}
            t0 = time.time()
            if path is None:
                rec.update(outcome="stale", detail=why)
            else:
                rec["path"] = str(path.relative_to(root))
                original = apply(path, edits)
                try:
                    ok, log = rebuild(root)
                    if not ok:
                        rec.update(outcome="build-error", detail=log[-1500:])
                    elif digest(root / EXTENSION) == pristine:
                        rec.update(outcome="not-rebuilt", detail="the extension did not change")
                    else:
                        rec["build_s"] = round(time.time() - t0, 1)
                        passed, killer, out = run_pytest(root, extra, args.timeout)
                        if not passed:
                            rec.update(outcome="killed", killer=killer)
                        elif args.cargo:
                            cpassed, ckiller, _ = run_cargo(root, args.timeout)
                            rec.update(
                                outcome="killed" if not cpassed else "survived", killer=ckiller
                            )
                        else:
                            rec.update(outcome="survived", killer="")
                finally:
                    path.write_text(original)
            rec["seconds"] = round(time.time() - t0, 1)
            results.append(rec)
            print(
                f"{x.id} {rec['outcome']:9s} {rec.get('killer', '')} ({rec['seconds']} s)",
                flush=True,
            )
            if args.out:
                with args.out.open("a") as fh:
                    fh.write(json.dumps(rec) + "\n")
    finally:
        ok, log = rebuild(root)
        if not ok or digest(root / EXTENSION) != pristine:
            print(
                "warning: the rebuilt unmutated extension differs from the first build",
                file=sys.stderr,
            )
    killed = sum(r["outcome"] == "killed" for r in results)
    print(f"{killed} of {len(results)} killed")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

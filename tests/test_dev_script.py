"""The set-up script works on a bare machine (issue 8, defect 1).

maturin's build hook runs the ``maturin`` executable through ``PATH``; on a fresh machine only the
project's venv has one. ``./dev`` must put that venv first whatever the caller's ``PATH`` is, and
``.ci/run`` must run the README's test command with a ``PATH`` of system directories only.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BARE_PATH = f"/usr/bin:/bin:{Path.home() / '.cargo' / 'bin'}"


def _doctor(env_venv: str) -> dict[str, str]:
    env = {"HOME": str(Path.home()), "PATH": BARE_PATH, "SLIDESPLINE_VENV": env_venv}
    out = subprocess.run(
        ["bash", str(ROOT / "dev"), "doctor"], env=env, capture_output=True, text=True, check=True
    ).stdout
    return dict(line.split(":", 1) for line in out.splitlines())


def test_dev_finds_maturin_without_global_maturin():
    venv = Path(sys.prefix)
    assert (venv / "bin" / "maturin").exists(), (
        "the test venv has maturin (./dev setup installs it)"
    )
    found = {k: v.strip() for k, v in _doctor(str(venv)).items()}
    assert found["maturin"] == str(venv / "bin" / "maturin")
    assert found["python"] == str(venv / "bin" / "python")


def test_dev_resolves_a_relative_venv_against_the_checkout():
    # A relative SLIDESPLINE_VENV is the checkout's own folder, not the caller's directory.
    found = {k: v.strip() for k, v in _doctor("some-venv").items()}
    assert found["venv"] == str(ROOT / "some-venv")


def test_ci_run_uses_a_bare_path_and_a_fresh_clone():
    script = (ROOT / ".ci" / "run").read_text()
    assert "git clone" in script
    assert '\nexport PATH="/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin:' in script
    assert "./dev test" in script

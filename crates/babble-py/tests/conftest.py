"""Shared fixtures of babble's pytest suite: the repository's test URDFs and the CLI binary.

The CLI is `target/release/babble` (built by `cargo test --release`, which `tools/test.sh` runs
first) or `$BABBLE_CLI`; the tests that compare the module with the CLI fail, not skip, without it.
"""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
URDF = ROOT / "crates" / "babble-sim" / "tests" / "urdf"


@pytest.fixture(scope="session")
def urdf():
    """Path of a test URDF of babble-sim/tests/urdf/ by stem (babble's own arms)."""
    return lambda name: str(URDF / f"{name}.urdf")


@pytest.fixture(scope="session")
def cli():
    """Runs the babble CLI with arguments, returning the CompletedProcess (text)."""
    exe = pathlib.Path(os.environ.get("BABBLE_CLI", ROOT / "target" / "release" / "babble"))
    if not exe.exists():
        pytest.fail(f"the babble CLI is not built at {exe}: run `cargo build --release -p babble` (or set BABBLE_CLI)")

    def run(*args, stdin=None):
        return subprocess.run([str(exe), *map(str, args)], input=stdin, capture_output=True, text=True)

    return run

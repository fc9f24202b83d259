"""Shared fixtures: the CLI binary (for the bit-identity tests) and the repository root."""

from __future__ import annotations

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli() -> pathlib.Path:
    """The release `tsmc-hil` binary: `$TSMC_HIL` if set, else built with cargo (the
    build is a no-op when `.ci/run` has built it already)."""
    given = os.environ.get("TSMC_HIL")
    if given:
        return pathlib.Path(given)
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "-p", "tsmc-hil"], cwd=ROOT, check=True
    )
    return ROOT / "target" / "release" / "tsmc-hil"

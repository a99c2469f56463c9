"""Shared fixtures of the Python package's tests: the CLI they compare with, run in a scratch folder."""

import os
import subprocess

import pytest


@pytest.fixture(scope="session")
def cli():
    """Runs build/bin/prefmarl with arguments; returns its stdout, fails the test on a non-zero exit."""
    path = os.environ.get("PREFMARL_CLI")
    if not path:
        pytest.fail("PREFMARL_CLI is not set: run the Python tests through ctest")

    def run(*args):
        done = subprocess.run([path, *map(str, args)], capture_output=True, text=True)
        assert done.returncode == 0, f"prefmarl {' '.join(map(str, args))} exited {done.returncode}: {done.stderr}"
        return done.stdout

    return run


@pytest.fixture(scope="session")
def source_dir():
    return os.environ.get("PREFMARL_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))

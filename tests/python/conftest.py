import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo() -> pathlib.Path:
    return REPO


def _run_cli(*args):
    return subprocess.run(["cargo", "run", "-q", "-p", "mko-cli", "--", *args], cwd=REPO, capture_output=True, text=True)


@pytest.fixture(scope="session")
def cli_result():
    """Runs the mko CLI (built by cargo) from the repository root; returns the finished process."""
    return _run_cli


@pytest.fixture(scope="session")
def cli():
    """Runs the mko CLI from the repository root and fails the test on a non-zero exit."""

    def run(*args):
        out = _run_cli(*args)
        assert out.returncode == 0, out.stderr
        return out

    return run

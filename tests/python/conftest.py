import pathlib
import subprocess

import pytest

import mko

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo() -> pathlib.Path:
    return REPO


@pytest.fixture(scope="session")
def upper(repo):
    """The shipped upper-limb model (67 coordinates, 4 loops); models are immutable."""
    return mko.Model.load(repo / "models/upperlimb67.json")


@pytest.fixture(scope="session")
def full(repo):
    """The shipped full-body model (47 coordinates)."""
    return mko.Model.load(repo / "models/fullbody47.json")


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

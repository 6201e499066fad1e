import json
import os

import pytest
from hypothesis import settings

from granucol.cli import run

# CI runs the property tests with examples derived from each test's name
# (GRANUCOL_HYPOTHESIS_PROFILE=ci, set by .ci/run): the same examples on every clean clone,
# so a run is green or red by the code. Elsewhere they are random, as Hypothesis' default:
# that is how the cap return at X = 8.6 MPa was found (tests/test_constitutive_plasticity.py).
settings.register_profile("ci", derandomize=True)
settings.load_profile(os.environ.get("GRANUCOL_HYPOTHESIS_PROFILE", "default"))


@pytest.fixture
def cli(capsys):
    """Run the CLI in-process: returns (exit code, stdout, stderr)."""

    def invoke(*args: str):
        code = run(list(args))
        captured = capsys.readouterr()
        return code, captured.out, captured.err

    return invoke


@pytest.fixture
def cli_json(cli):
    def invoke(*args: str):
        code, out, err = cli(*args, "--json")
        assert code == 0, err
        return json.loads(out)

    return invoke


@pytest.fixture
def cli_refused(cli):
    """Run the CLI expecting bad input: exit 2, nothing on stdout, one line on stderr;
    returns the line."""

    def invoke(*args: str) -> str:
        code, out, err = cli(*args)
        assert code == 2, err
        assert out == ""
        lines = err.strip().splitlines()
        assert len(lines) == 1, err
        return lines[0]

    return invoke


@pytest.fixture
def share_every_sample(monkeypatch):
    """Studies hand samples to other processes however short they are: no start-up in the
    rule, no shortest sample, no second warm-up sample timed (tests of the sharing itself,
    with samples of milliseconds)."""
    from granucol.studies import executors, processes

    for module in (executors, processes):
        monkeypatch.setattr(module, "STARTUP_S", 0.0)
    monkeypatch.setattr(executors, "MIN_SAMPLE_S", 0.0)
    monkeypatch.setattr(executors, "WARM_CHECK_S", 0.0)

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

"""The cross-code reference files of ``../shared/data`` (SWIFT and GADGET-4 snapshots).

A checkout without them skips the tests that compare against the other codes; under CI
(``CI=true`` in the environment, as CI services set it) a missing file fails the test, so
that a CI run cannot pass by comparing against nothing.
"""

import os
from pathlib import Path

import pytest

SHARED = Path(__file__).parents[2] / "shared" / "data"


def shared_file(name: str) -> Path:
    """The path of ``name`` in the shared data; skip (fail under ``CI=true``) when absent."""
    path = SHARED / name
    if not path.exists():
        why = f"shared reference file {path} not available"
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(f"{why} (CI=true: cross-code checks must run)")
        pytest.skip(why)
    return path

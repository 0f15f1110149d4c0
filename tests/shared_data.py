"""The cross-code reference files: SWIFT and GADGET-4 snapshots.

The two small ones are shipped in ``tests/data`` (see its README), so every clone runs the
tests that compare against them; the others are looked up in ``../shared/data``. A checkout
without a file skips its tests; under CI (``CI=true`` in the environment, as CI services set
it) a missing file fails the test, so that a CI run cannot pass by comparing against nothing.
"""

import os
from pathlib import Path

import pytest

SHIPPED = Path(__file__).parent / "data"
SHARED = Path(__file__).parents[2] / "shared" / "data"


def shared_file(name: str) -> Path:
    """The path of ``name`` in ``tests/data``, else in the shared data; skip (fail under
    ``CI=true``) when it is in neither."""
    for folder in (SHIPPED, SHARED):
        path = folder / name
        if path.exists():
            return path
    why = f"reference file {name} is neither in {SHIPPED} nor in {SHARED}"
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(f"{why} (CI=true: cross-code checks must run)")
    pytest.skip(why)

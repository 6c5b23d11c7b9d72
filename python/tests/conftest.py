"""Shared by the tests: whether a GPU adapter is there, and what to do when it is not."""

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))


def require_gpu():
    """True when hermite can open a GPU adapter (lavapipe counts). Without one the test
    fails under HERMITE_REQUIRE_GPU=1 (as in CI) and otherwise skips, saying so."""
    import hermite

    try:
        hermite.Curves([[0.0], [1.0]], [0]).sample(1, backend="gpu")
        return True
    except RuntimeError:
        pass
    if os.environ.get("HERMITE_REQUIRE_GPU") == "1":
        pytest.fail("no GPU adapter, and HERMITE_REQUIRE_GPU=1")
    pytest.skip("SKIPPED: no GPU adapter")
    return False

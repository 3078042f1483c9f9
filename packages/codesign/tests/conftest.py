"""Test setup: helper modules beside the tests, hypothesis profiles, a private cache.

CI runs hypothesis derandomized so that a red build is reproducible; numba kernels need
``deadline=None`` (the first call compiles). The throughput measurements that studies keep
in the user's cache go to a folder of this test session instead (subprocesses inherit it).
"""

import os
import sys
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

sys.path.insert(0, str(Path(__file__).parent))  # helpers beside the tests

os.environ["XDG_CACHE_HOME"] = tempfile.mkdtemp(prefix="codesign-test-cache-")

settings.register_profile("default", deadline=None)
settings.register_profile(
    "ci", deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("ci" if os.environ.get("CI") else "default")


@pytest.fixture(scope="session")
def plan_file(tmp_path_factory):
    """The tiny study plan (helpers.TINY_PLAN) as a file."""
    from helpers import TINY_PLAN

    path = tmp_path_factory.mktemp("plan") / "plan.toml"
    path.write_text(TINY_PLAN)
    return path


@pytest.fixture(scope="session")
def whole(plan_file, tmp_path_factory):
    """An uninterrupted study of the tiny plan on two workers."""
    from helpers import codesign

    folder = tmp_path_factory.mktemp("study") / "whole"
    out = codesign("study", str(plan_file), "--out", str(folder), "--workers", "2", "--quiet")
    assert "4/4 runs finished" in out.stdout
    return folder

"""Test setup: helper modules beside the tests, hypothesis profiles, an early start.

CI runs hypothesis derandomized so that a red build is reproducible; numba kernels need
``deadline=None`` (the first call compiles). The profiling-build test's run, an uncached
compile of about two minutes, starts as soon as that test is collected (test_profiling.py).
"""

import os
import sys
from pathlib import Path

from hypothesis import HealthCheck, settings

sys.path.insert(0, str(Path(__file__).parent))  # reference.py, strategies.py

settings.register_profile("default", deadline=None)
settings.register_profile(
    "ci", deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("ci" if os.environ.get("CI") else "default")


_PROFILING_TEST = "test_profiling_build_times_every_phase_and_changes_no_number"
_profiling_modules = []


def pytest_collection_modifyitems(session, config, items):
    for item in items:
        if item.name == _PROFILING_TEST:
            item.module.start_profiling_run()
            _profiling_modules.append(item.module)


def pytest_sessionfinish(session, exitstatus):
    for module in _profiling_modules:
        module.stop_profiling_run()

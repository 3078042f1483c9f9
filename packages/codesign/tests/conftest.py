"""Test setup: helper modules beside the tests, and hypothesis profiles.

CI runs hypothesis derandomized so that a red build is reproducible; numba kernels need
``deadline=None`` (the first call compiles).
"""

import os
import sys
from pathlib import Path

from hypothesis import HealthCheck, settings

sys.path.insert(0, str(Path(__file__).parent))  # helpers beside the tests

settings.register_profile("default", deadline=None)
settings.register_profile(
    "ci", deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("ci" if os.environ.get("CI") else "default")

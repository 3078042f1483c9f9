"""Test setup: helper modules beside the tests, and hypothesis profiles.

CI runs hypothesis derandomized so that a red build is reproducible; numba kernels need
``deadline=None`` (the first call compiles). The envs step on one numba thread, as in a
training worker: voxelsim's one-thread entry, the one codesign compiles (voxelsim's own
tests check that its parallel entry steps the same bits), so a cold cache compiles the
engine's parallel loop once, in voxelsim's session, not here again.
"""

import os
import sys
from pathlib import Path

import numba
from hypothesis import HealthCheck, settings

numba.set_num_threads(1)

sys.path.insert(0, str(Path(__file__).parent))  # helpers beside the tests

settings.register_profile("default", deadline=None)
settings.register_profile(
    "ci", deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("ci" if os.environ.get("CI") else "default")

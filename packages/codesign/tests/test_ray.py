"""The Ray backend on a real local Ray instance (``nox -s ray``; skipped where Ray is not
installed, an error there when ``CODESIGN_REQUIRE_RAY`` is set): the same exports as the
local backend, a Ray worker killed mid-shard, the study process killed and resumed, and an
unreachable cluster. One Ray instance (2 CPUs, loopback only) serves every test; the study
commands connect to it with ``--address``."""

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from helpers import codesign, command, study_exports

# Ray binds the machine's network address unless told it is not a cluster node; keep every
# connection of these tests on loopback (read when ray is imported; subprocesses inherit it).
os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"

if os.environ.get("CODESIGN_REQUIRE_RAY"):
    import ray
else:
    ray = pytest.importorskip("ray")

pytestmark = pytest.mark.ray


@pytest.fixture(scope="module")
def ray_address():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    address = ray.get_runtime_context().gcs_address
    assert address.startswith("127.0.0.1:")
    yield address
    ray.shutdown()


@pytest.fixture(scope="module")
def local(whole):
    """The tiny study on the local backend (conftest's, which the cluster test reads too), the
    reference for every Ray study."""
    return study_exports(whole)


def ray_study(*args):
    return [*command(), "study", *args, "--backend", "ray"]


def shard_workers() -> list[int]:
    """Pids of Ray worker processes running a training shard (Ray titles them by task)."""
    pids = []
    for proc in Path("/proc").iterdir():
        if proc.name.isdigit():
            try:
                if (proc / "cmdline").read_bytes().startswith(b"ray::_ray_shard"):
                    pids.append(int(proc.name))
            except OSError:
                pass
    return pids


def test_a_ray_study_gives_the_exports_of_the_local_backend(ray_address, plan_file, local,
                                                           tmp_path):  # fmt: skip
    folder = tmp_path / "ray"
    out = subprocess.run(
        ray_study(str(plan_file), "--out", str(folder), "--address", ray_address, "--quiet"),
        capture_output=True, text=True, timeout=900, check=True,
    )  # fmt: skip
    assert "4/4 runs finished" in out.stdout
    assert study_exports(folder) == local


def test_a_ray_worker_killed_mid_shard_changes_nothing(ray_address, plan_file, local, tmp_path):
    folder = tmp_path / "ray"
    proc = subprocess.Popen(
        ray_study(str(plan_file), "--out", str(folder), "--address", ray_address, "--quiet"),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    deadline = time.monotonic() + 300
    while not shard_workers():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no shard ever ran on a Ray worker"
        time.sleep(0.05)
    time.sleep(0.3)  # well inside the shard
    victims = shard_workers()
    os.kill(victims[0], signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=900)
    assert proc.returncode == 0, stderr
    assert "4/4 runs finished" in stdout
    assert study_exports(folder) == local


def test_the_study_process_killed_then_resumed_on_ray(ray_address, plan_file, local, tmp_path):
    folder = tmp_path / "ray"
    proc = subprocess.Popen(
        ray_study(str(plan_file), "--out", str(folder), "--address", ray_address,
                  "--log", "plain"),
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    with proc:
        for line in proc.stderr:
            if "generation 0:" in line:
                break
        time.sleep(0.5)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    out = subprocess.run(
        [*command(), "study", "resume", str(folder), "--backend", "ray", "--address",
         ray_address, "--quiet"],
        capture_output=True, text=True, timeout=900, check=True,
    )  # fmt: skip
    assert "4/4 runs finished" in out.stdout
    assert study_exports(folder) == local


def test_an_unreachable_cluster_is_one_line_and_writes_nothing(plan_file, tmp_path):
    folder = tmp_path / "never"
    out = codesign(
        "study", str(plan_file), "--out", str(folder), "--backend", "ray",
        "--address", "127.0.0.1:9", check=False,
    )  # fmt: skip
    assert out.returncode == 1
    assert "no Ray cluster answers at 127.0.0.1:9" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1
    assert not folder.exists()


def test_a_shard_on_ray_equals_the_shard_in_this_process(ray_address):
    import numpy as np
    import torch

    from codesign.pool import RayPool
    from codesign.training import SegmentJob, member_seed, run_segment

    body = np.array([[3, 3, 3, 3, 3]] * 2 + [[3, 3, 0, 3, 3]] * 3)
    job = SegmentJob("Walker-v0", [7], [body], [member_seed(2, "run", 7)], ["run-7"], [None],
                     -1, 3, {"eval_interval": 2})  # fmt: skip
    with RayPool() as pool:
        assert pool.workers == 2
        remote = pool.submit(job, priority=0).result(timeout=300)
    torch.set_num_threads(1)
    here = run_segment(job)
    assert remote[0]["state"] == here[0]["state"]
    assert remote[0]["curve"] == here[0]["curve"]
    assert ray.is_initialized()  # the pool leaves an instance it did not start alone


@pytest.mark.parametrize("kind", ["registry task", "EvoGym-style env"])
def test_a_study_of_a_task_module_on_ray_equals_the_local_backend(ray_address, tmp_path, kind):
    """A user's task module reaches Ray's workers (they import it from its stored absolute
    path): a task of the registry, and an EvoGymBase env on the general path."""
    from test_gym_envs import TUTORIAL
    from test_task_modules import module_text

    text, task = ((module_text(), "Riser-v0") if kind == "registry task"
                  else (TUTORIAL, "SimpleWalkingEnv-v0"))  # fmt: skip
    mods = tmp_path / "mods"
    mods.mkdir()
    (mods / "my_tasks.py").write_text(text)
    plan = mods / "plan.toml"
    plan.write_text(
        f'[base]\ntask = "{task}"\ntask_module = "my_tasks.py"\nbudget = 5\npopulation = 3\n'
        "L = 4\nU = 8\nI = 2\nc_star = 12.0\neval_interval = 2\ncheckpoint_every = 4\n\n"
        '[[grid]]\nschedule = ["adacontrol", "fixed:4"]\nseed = [0]\n'
    )
    codesign("study", str(plan), "--out", str(tmp_path / "local"), "--workers", "2", "--quiet")
    out = subprocess.run(
        ray_study(str(plan), "--out", str(tmp_path / "ray"), "--address", ray_address,
                  "--quiet"),
        capture_output=True, text=True, timeout=900, check=True,
    )  # fmt: skip
    assert "2/2 runs finished" in out.stdout
    assert study_exports(tmp_path / "ray") == study_exports(tmp_path / "local")

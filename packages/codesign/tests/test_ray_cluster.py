"""A Ray cluster whose nodes share no folder (``nox -s ray``): a head node and a second node
started as separate processes, each with its own working and temporary directory, the study
run from a third directory, the second node killed mid-study, and the exports equal to the
local backend's.

As root, each node sits in a network namespace of its own and they talk over a veth pair,
and the second node's processes see an empty directory where the study's folder is (a
mount namespace of their own), so its shards can only send results back over the network.
Without root, both nodes listen on loopback with distinct ports and the study folder is
merely unused by the second node."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path

import pytest
from helpers import command, study_exports

if not os.environ.get("CODESIGN_REQUIRE_RAY"):
    pytest.importorskip("ray")

pytestmark = pytest.mark.ray

RAY = Path(sys.executable).parent / "ray"
HEAD_PORT = 6391


def _namespaces_work() -> bool:
    if os.geteuid() != 0 or shutil.which("ip") is None:
        return False
    probe = f"cdprobe{os.getpid()}"
    made = subprocess.run(["ip", "netns", "add", probe], capture_output=True).returncode == 0
    if made:
        subprocess.run(["ip", "netns", "del", probe], capture_output=True)
    return made


class Node:
    """One Ray node: its process group, directories and the prefix that runs a command in
    its network namespace (empty on loopback)."""

    def __init__(self, name: str, ip: str, netns: str | None, hidden: Path | None) -> None:
        self.name, self.ip, self.netns, self.hidden = name, ip, netns, hidden
        self.home = Path(tempfile.mkdtemp(prefix=f"cd-{name}-", dir="/tmp"))  # short: sockets
        self.work = self.home / "work"
        self.temp = self.home / "ray"
        self.work.mkdir()
        self.temp.mkdir()
        self.proc: subprocess.Popen | None = None

    def prefix(self) -> list[str]:
        run = ["ip", "netns", "exec", self.netns] if self.netns else []
        if self.hidden:  # an empty tmpfs over it, in a mount namespace of the node's own
            run += [
                "unshare",
                "--mount",
                "--propagation",
                "private",
                "sh",
                "-c",
                'mount -t tmpfs -o size=1m hidden "$0" && exec "$@"',
                str(self.hidden),
            ]
        return run

    def env(self) -> dict[str, str]:
        # the node's own home and caches; multi-node allowed (test_ray.py turns it off)
        return {**os.environ, "HOME": str(self.home), "NUMBA_CACHE_DIR": str(self.home / "nb"),
                "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "1", "TMPDIR": str(self.home)}  # fmt: skip

    def start(self, *args: str) -> None:
        with (self.home / "start.log").open("w") as log:
            self.proc = subprocess.Popen(
                [*self.prefix(), str(RAY), "start", "--block", "--disable-usage-stats",
                 f"--node-ip-address={self.ip}", "--num-cpus=1", f"--temp-dir={self.temp}", *args],
                cwd=self.work, env=self.env(), stdout=log, stderr=subprocess.STDOUT,
                start_new_session=True,
            )  # fmt: skip

    def log_tail(self) -> str:
        """The end of ``ray start``'s output, for a failure's message."""
        path = self.home / "start.log"
        return path.read_text()[-2000:] if path.exists() else "(no output)"

    def pids(self) -> list[int]:
        """Every process of this node: its session, and (in a namespace) all in it."""
        mine = []
        netns = os.stat(f"/run/netns/{self.netns}").st_ino if self.netns else None
        for proc in Path("/proc").iterdir():
            if not proc.name.isdigit():
                continue
            with contextlib.suppress(OSError):
                in_netns = netns is not None and os.stat(proc / "ns" / "net").st_ino == netns
                in_session = self.proc is not None and os.getsid(int(proc.name)) == self.proc.pid
                if in_netns or in_session or str(self.temp).encode() in (
                        proc / "cmdline").read_bytes():  # fmt: skip
                    mine.append(int(proc.name))
        return sorted(set(mine))

    def shard_running(self) -> bool:
        for pid in self.pids():
            with contextlib.suppress(OSError):
                if Path(f"/proc/{pid}/cmdline").read_bytes().startswith(b"ray::_ray_shard"):
                    return True
        return False

    def kill(self) -> None:
        for _ in range(3):  # a dying raylet may still fork a worker
            for pid in self.pids():
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
            time.sleep(0.2)
        if self.proc:
            self.proc.wait(timeout=30)


@pytest.fixture
def driver(tmp_path) -> Path:
    """The study's own directory: neither node's."""
    path = tmp_path / "driver"
    path.mkdir()
    return path


@pytest.fixture(params=["namespaces", "loopback"])
def cluster(request, driver):
    """A head node and a second node: in network namespaces of their own (the second node
    blind to ``driver``), where the machine allows it, or on loopback with distinct ports."""
    isolated = request.param == "namespaces"
    if isolated and not _namespaces_work():
        pytest.skip("network namespaces need root and iproute2 here")
    tag = uuid.uuid4().hex[:6]
    if isolated:
        ns_head, ns_node = f"cdh{tag}", f"cdn{tag}"
        veth_head, veth_node = f"vh{tag}", f"vn{tag}"
        for script in (
            f"netns add {ns_head}", f"netns add {ns_node}",
            f"link add {veth_head} type veth peer name {veth_node}",
            f"link set {veth_head} netns {ns_head}", f"link set {veth_node} netns {ns_node}",
            f"-n {ns_head} addr add 10.231.7.1/24 dev {veth_head}",
            f"-n {ns_node} addr add 10.231.7.2/24 dev {veth_node}",
            f"-n {ns_head} link set lo up", f"-n {ns_node} link set lo up",
            f"-n {ns_head} link set {veth_head} up", f"-n {ns_node} link set {veth_node} up",
        ):  # fmt: skip
            subprocess.run(["ip", *script.split()], check=True, capture_output=True)
        head = Node("head", "10.231.7.1", ns_head, None)
        node = Node("node", "10.231.7.2", ns_node, driver)
    else:
        head = Node("head", "127.0.0.1", None, None)
        node = Node("node", "127.0.0.1", None, None)
    address = f"{head.ip}:{HEAD_PORT}"
    try:
        _share_token(head, node)
        head.start("--head", f"--port={HEAD_PORT}", "--include-dashboard=false")
        _wait_for(lambda: _nodes(head, address) >= 1, head.log_tail)
        node.start(f"--address={address}", "--min-worker-port=20100",
                   "--max-worker-port=20199", "--node-manager-port=20090",
                   "--object-manager-port=20091")  # fmt: skip
        _wait_for(lambda: _nodes(head, address) >= 2, node.log_tail)
        yield head, node, address, isolated
    finally:
        node.kill()
        head.kill()
        if isolated:
            for ns in (head.netns, node.netns):
                subprocess.run(["ip", "netns", "del", ns], capture_output=True)
        for each in (head, node):
            shutil.rmtree(each.home, ignore_errors=True)


def _share_token(head: Node, node: Node) -> None:
    """A cluster's authentication token, made on the head and copied to the other node (what
    an operator does once per cluster; Ray refuses a node without it)."""
    subprocess.run([str(RAY), "get-auth-token", "--generate"], env=head.env(), check=True,
                   capture_output=True)  # fmt: skip
    token = head.home / ".ray" / "auth_token"
    assert token.exists(), "ray get-auth-token --generate wrote no token"
    target = node.home / ".ray"
    target.mkdir(mode=0o700)
    shutil.copy(token, target / "auth_token")


def _nodes(head: Node, address: str) -> int:
    out = subprocess.run(
        [*head.prefix(), str(RAY), "status", f"--address={address}"],
        capture_output=True, text=True, env=head.env(),
    )  # fmt: skip
    if out.returncode != 0:
        return 0
    active = out.stdout.split("Active:", 1)[-1].split("Pending:", 1)[0]
    return sum(1 for line in active.splitlines() if "node_" in line)


def _wait_for(ready, failure, timeout: float = 120) -> None:
    """Wait until ``ready()``; fail with ``failure()`` (the node's output) after ``timeout``."""
    deadline = time.monotonic() + timeout
    while not ready():
        assert time.monotonic() < deadline, failure()
        time.sleep(1)


def test_a_study_on_two_nodes_sharing_no_folder_survives_losing_one(cluster, driver, plan_file,
                                                                    whole):  # fmt: skip
    head, node, address, isolated = cluster
    folder = driver / "study"
    proc = subprocess.Popen(
        [*head.prefix(), *command(), "study", str(plan_file), "--out", str(folder),
         "--backend", "ray", "--address", address, "--quiet"],
        cwd=driver, env=head.env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    deadline = time.monotonic() + 600
    while not node.shard_running():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no shard ever ran on the second node"
        time.sleep(0.05)
    if isolated:  # the second node's processes see no study where the study process does
        assert (folder / "study.json").exists()
        assert node.pids()
        for pid in node.pids():
            assert not Path(f"/proc/{pid}/root{folder}").exists()
    time.sleep(0.3)  # well inside the shard
    node.kill()
    stdout, stderr = proc.communicate(timeout=900)
    assert proc.returncode == 0, stderr
    assert "4/4 runs finished" in stdout
    assert study_exports(folder) == study_exports(whole)

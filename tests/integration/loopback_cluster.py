"""A real two-node Ray cluster on this machine, every server on 127.0.0.1, for the suite.

- The head is a plain ``ray start --head`` whose HOME holds a token (made by ``ray get-auth-token
  --generate``), so Ray turns token authentication on by itself, as on a user's machine. It runs
  with ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0``, which keeps 127.0.0.1 as its address, so it
  listens on loopback only.
- The second node joins with ``ray start --address`` (through ``ray_node.py``, which keeps its
  address 127.0.0.1 too) and ``RAY_AUTH_MODE=token``, with a copy of the head's token in its own
  HOME: the README's two commands.
- Each node has its own HOME, Ray temp dir and TMPDIR (where armstone's ship mode keeps its
  node-local store), and runs in its own mount namespace in which ``hidden`` (the driver's
  folder) is an empty tmpfs: no node can read or write the driver's store.
- :meth:`LoopbackCluster.stop` kills every process of both nodes (their sessions), also after a
  failed start.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import psutil

HERE = Path(__file__).parent
RAY = str(Path(sys.executable).with_name("ray"))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _hiding(hidden: Path) -> list[str]:
    """A command prefix that runs the rest in a mount namespace where ``hidden`` is empty."""
    flags = ["--mount"] if os.geteuid() == 0 else ["--user", "--map-root-user", "--mount"]
    probe = subprocess.run(["unshare", *flags, "true"], capture_output=True, text=True)
    if probe.returncode != 0:
        raise RuntimeError(f"the two-node test hides the driver's folder from the nodes with `unshare {' '.join(flags)}`, "
                           f"which failed here: {probe.stderr.strip()}")
    return ["unshare", *flags, "sh", "-c", f'mount -t tmpfs armstone-hidden "{hidden}" && exec "$@"', "sh"]


class LoopbackCluster:
    """``start()``, then ``address``, ``env_of(node)``; ``stop()`` always (a context manager does)."""

    def __init__(self, root: Path, hidden: Path, cpus: int = 1) -> None:
        self.root, self.hidden, self.cpus = root, hidden, cpus
        self.port = _free_port()
        self.address = f"127.0.0.1:{self.port}"
        self.nodes = {name: root / name for name in ("head", "worker")}
        self.procs: dict[str, subprocess.Popen] = {}

    def __enter__(self) -> LoopbackCluster:
        try:
            self.start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def home(self, node: str) -> Path:
        return self.nodes[node] / "home"

    def tmp(self, node: str) -> Path:
        return self.nodes[node] / "tmp"

    def env_of(self, node: str) -> dict[str, str]:
        env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_") and k != "ARMSTONE_SHIP_DIR"}
        env.update(HOME=str(self.home(node)), TMPDIR=str(self.tmp(node)), MPLCONFIGDIR=str(self.tmp(node) / "mpl"))
        return env

    def start(self) -> None:
        for node in self.nodes:
            self.home(node).mkdir(parents=True, exist_ok=True)
            self.tmp(node).mkdir(parents=True, exist_ok=True)
        subprocess.run([RAY, "get-auth-token", "--generate"], env=self.env_of("head"), check=True, capture_output=True)
        (self.home("worker") / ".ray").mkdir(exist_ok=True)
        shutil.copy(self.home("head") / ".ray" / "auth_token", self.home("worker") / ".ray" / "auth_token")
        common = ["--block", "--disable-usage-stats", f"--num-cpus={self.cpus}", "--object-store-memory=200000000"]
        hide = _hiding(self.hidden)
        self._spawn("head", [*hide, RAY, "start", "--head", f"--port={self.port}", "--include-dashboard=false",
                             f"--temp-dir={self.nodes['head'] / 'ray'}", "--node-name=head", *common],
                    RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER="0")
        self._wait("head")
        self._spawn("worker", [*hide, sys.executable, str(HERE / "ray_node.py"), "start", f"--address={self.address}",
                               "--node-ip-address=127.0.0.1", f"--temp-dir={self.nodes['worker'] / 'ray'}",
                               "--node-name=worker", *common], RAY_AUTH_MODE="token")
        self._wait("worker")

    def _spawn(self, node: str, cmd: list[str], **extra: str) -> None:
        log = (self.nodes[node] / "ray-start.log").open("w")
        self.procs[node] = subprocess.Popen(cmd, env={**self.env_of(node), **extra}, stdout=log, stderr=subprocess.STDOUT,
                                            stdin=subprocess.DEVNULL, start_new_session=True)

    def _wait(self, node: str, timeout_s: float = 120.0) -> None:
        log = self.nodes[node] / "ray-start.log"
        t0 = time.monotonic()
        while "Ray runtime started" not in log.read_text():
            if self.procs[node].poll() is not None or time.monotonic() - t0 > timeout_s:
                raise RuntimeError(f"`ray start` of the {node} did not come up:\n{log.read_text()[-3000:]}")
            time.sleep(0.2)

    def processes(self) -> list[psutil.Process]:
        """Every live process of the cluster (the sessions its two `ray start` commands lead)."""
        sids = {p.pid for p in self.procs.values()}
        out = []
        for proc in psutil.process_iter():
            try:
                if os.getsid(proc.pid) in sids and proc.status() != psutil.STATUS_ZOMBIE:
                    out.append(proc)
            except (ProcessLookupError, PermissionError, psutil.Error):
                continue
        return out

    def listeners(self) -> list[tuple[str, int, str]]:
        """(address, port, process name) of every listening socket of the cluster."""
        pids = {p.pid: p for p in self.processes()}
        out = []
        for c in psutil.net_connections("inet"):
            if c.status == psutil.CONN_LISTEN and c.pid in pids:
                with_name = pids[c.pid].name() if pids[c.pid].is_running() else "?"
                out.append((c.laddr.ip, c.laddr.port, with_name))
        return out

    def stop(self) -> None:
        """Kill both nodes and everything they started; wait until none is left."""
        for p in self.procs.values():
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline:
            left = self.processes()
            if not left:
                break
            for proc in left:
                try:
                    proc.kill()
                except psutil.Error:
                    pass
            time.sleep(0.2)
        for p in self.procs.values():
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                pass
        leftover = self.processes()
        self.procs.clear()
        if leftover:
            raise RuntimeError(f"Ray processes still alive after stop: {[p.pid for p in leftover]}")

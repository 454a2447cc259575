"""Joining a Ray cluster as ``ray start`` makes one, and starting a local one on loopback.

What Ray 2.60 does (read in ``ray/_private/worker.py``, ``ray/_private/authentication/`` and
``ray/scripts/scripts.py`` of the pinned wheel, and tried on this machine):

- ``ray start --head`` turns token authentication on by itself when a token exists
  (``RAY_AUTH_TOKEN``, the file ``RAY_AUTH_TOKEN_PATH`` names, or ``~/.ray/auth_token``, which
  any local ``ray.init()`` writes). A driver that names the address, ``ray.init(address=...)``,
  does not: with ``RAY_AUTH_MODE`` unset it sends no token and gives up after about 20 s with
  ``ConnectionError: Failed to connect to Ray cluster``. :func:`join` asks the cluster first (one
  GCS call, milliseconds) and turns token mode on when the cluster wants a token and one is here.
  A driver in token mode also works with a cluster that has authentication off.
- Ray replaces a loopback address (``127.0.0.1``, ``localhost``) by the machine's outward one, and
  its servers listen on every interface unless the node's address is ``127.0.0.1``. With
  ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` Ray takes the loopback address as the node's: the local
  head :func:`start_local` starts then listens on loopback only, and :func:`join` sets it for a
  head that listens on loopback only (one that no other machine could join anyway).

Every failure to connect or to authenticate is an :class:`~armstone.errors.InputError` on
``--address`` that says what to do (the CLI prints it and exits 2).
"""

from __future__ import annotations

import contextlib
import ipaddress
import os
import socket
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from armstone.errors import InputError

_KEEP_LOOPBACK = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
_TCP_TIMEOUT_S = 5.0
_GCS_TIMEOUT_MS = 5000
_DOCS = "https://docs.ray.io/en/latest/ray-security/token-auth.html"


def _init_kwargs(env: dict[str, str]) -> dict[str, Any]:
    kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False, "logging_level": "ERROR"}
    if env:
        kwargs["runtime_env"] = {"env_vars": env}
    return kwargs


def _error(address: str, message: str) -> InputError:
    return InputError(f"cannot join the Ray cluster at {address}: {message}", file="--address")


def start_local(workers: int, env: dict[str, str]) -> None:
    """Start a Ray instance on this machine for this process, listening on loopback only."""
    if "ray" not in sys.modules:
        os.environ.setdefault(_KEEP_LOOPBACK, "0")
    import ray

    ray.init(address="local", num_cpus=workers, **_init_kwargs(env))


def join(address: str, env: dict[str, str]) -> None:
    """Connect this process to the running cluster at ``address`` (``HOST:PORT`` or ``auto``)."""
    if address.startswith("ray://"):
        raise _error(address, "armstone joins a cluster at its GCS address, HOST:PORT (what `ray start --head` "
                              "prints, port 6379 unless --port says otherwise), not a ray:// client address")
    if address != "auto":
        host, port = _parse(address)
        _check_reachable(address, host, port)
        if _is_loopback(host) and not _reachable_beyond_loopback(port):
            _keep_loopback(address)
    import ray

    if address != "auto":
        _authenticate(address)
    try:
        ray.init(address=address, **_init_kwargs(env))
    except Exception as exc:  # Ray raises ConnectionError, RuntimeError, ValueError...
        raise _error(address, f"{type(exc).__name__}: {_first_line(exc)}. {_hint(exc)}") from exc


# ---- the address ---------------------------------------------------------------------------------
def _parse(address: str) -> tuple[str, int]:
    host, sep, port = address.rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit():
        raise _error(address, "give it as HOST:PORT, such as 192.168.1.10:6379 (what `ray start --head` prints)")
    return host, int(port)


def _check_reachable(address: str, host: str, port: int) -> None:
    try:
        with socket.create_connection((host, port), timeout=_TCP_TIMEOUT_S):
            pass
    except socket.gaierror as exc:
        raise _error(address, f"the host name {host!r} does not resolve ({exc.strerror})") from exc
    except ConnectionRefusedError as exc:
        raise _error(address, f"nothing listens on port {port} of {host}. Start the head there with "
                              f"`ray start --head --port={port}`, or give the address it printed") from exc
    except OSError as exc:  # timeouts, no route
        raise _error(address, f"{host}:{port} did not answer within {_TCP_TIMEOUT_S:.0f} s ({exc}); check the "
                              "address, and that a firewall lets this machine reach that port") from exc


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _outward_ip() -> str | None:
    """The address other machines see this one by (Ray picks its node address the same way)."""
    with contextlib.suppress(OSError), socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.connect(("8.8.8.8", 80))  # a UDP connect sends nothing; it only picks the route
        return s.getsockname()[0]
    return None


def _reachable_beyond_loopback(port: int) -> bool:
    ip = _outward_ip()
    if ip is None or _is_loopback(ip):
        return False
    try:
        with socket.create_connection((ip, port), timeout=2.0):
            return True
    except OSError:
        return False


def _keep_loopback(address: str) -> None:
    if "ray" in sys.modules:
        from ray._private import ray_constants

        if ray_constants.ENABLE_RAY_CLUSTER:
            raise _error(address, "the head listens on loopback only, and Ray, already imported in this process, "
                                  "would use this machine's outward address; run armstone in a fresh process")
        return
    os.environ[_KEEP_LOOPBACK] = "0"


# ---- token authentication ------------------------------------------------------------------------
def token_source() -> str | None:
    """Where Ray would read a token from, in Ray's order; None if there is none."""
    if os.environ.get("RAY_AUTH_TOKEN", "").strip():
        return "RAY_AUTH_TOKEN"
    path = os.environ.get("RAY_AUTH_TOKEN_PATH")
    if path:
        return f"RAY_AUTH_TOKEN_PATH ({path})" if Path(path).is_file() else None
    default = Path.home() / ".ray" / "auth_token"
    return str(default) if default.is_file() and default.read_text().strip() else None


@contextlib.contextmanager
def _quiet_stderr() -> Iterator[None]:
    """Ray's C++ client prints a warning line to stderr for each refused call; armstone says it better."""
    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


def _gcs_refuses_us(address: str) -> bool:
    """True if the cluster's GCS refuses this process's credentials (ray/_private/node.py asks the same way)."""
    from ray._raylet import InnerGcsClient
    from ray.exceptions import AuthenticationError, RpcError

    try:
        with _quiet_stderr():
            InnerGcsClient.standalone(address, None, _GCS_TIMEOUT_MS)
    except AuthenticationError:
        return True
    except RpcError as exc:
        raise _error(address, f"{address} accepts connections but no Ray GCS answered ({_first_line(exc)}). Is it "
                              "the port `ray start --head` printed? Is the same Ray version installed here "
                              f"(requirements.lock pins it)?") from exc
    return False


def _use_token_mode() -> None:
    """What Ray itself does when a local ``ray start --head`` finds a token (authentication_token_setup.py)."""
    from ray._raylet import AuthenticationTokenLoader, Config

    os.environ["RAY_AUTH_MODE"] = "token"
    Config.initialize("")
    AuthenticationTokenLoader.instance().reset_cache()


def _authenticate(address: str) -> None:
    if not _gcs_refuses_us(address):
        return
    mode = os.environ.get("RAY_AUTH_MODE")
    source = token_source()
    fix = ("copy the head's token here: run `ray get-auth-token` on the head and put its output in "
           "~/.ray/auth_token on this machine (or set RAY_AUTH_TOKEN to it)")
    if mode is not None and mode.lower() != "token":
        raise _error(address, f"the cluster uses Ray token authentication and RAY_AUTH_MODE={mode} here; unset "
                              f"RAY_AUTH_MODE (armstone turns token mode on when the cluster wants it) and {fix}")
    if source is None:
        raise _error(address, f"the cluster uses Ray token authentication and this machine has no token; {fix}. "
                              f"See {_DOCS}")
    if mode is None:
        _use_token_mode()
        if not _gcs_refuses_us(address):
            return
    raise _error(address, f"the cluster rejected the token from {source}: it is not the head's. Replace it: {fix}")


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _hint(exc: BaseException) -> str:
    text = str(exc).lower()
    if "version" in text:
        return "Every machine needs the same Ray and Python: install from requirements.lock"
    if "auth" in text or "token" in text:
        return "Check that every node of the cluster has the head's token (`ray get-auth-token` on the head)"
    return "Check that the head is running (`ray status` on it) and that this machine can reach every node"

"""``ray start`` (Ray's own command line) for a node that keeps 127.0.0.1 as its address.

    python ray_node.py start --address=127.0.0.1:PORT --node-ip-address=127.0.0.1 ...

Ray 2.60 replaces a loopback address given to a node (``--node-ip-address`` or the host of
``--address``) by the machine's outward one (``ray._private.services.resolve_ip_for_localhost``),
and its servers then listen on every interface; a joining node also refuses
``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0``, the switch that keeps a head on loopback. The suite's
second node must listen on loopback only, so this one lookup keeps 127.0.0.1 as it is; all else is
``ray start`` unchanged.
"""

from __future__ import annotations

import sys

import ray._private.services as services

_resolve = services.resolve_ip_for_localhost


def _keep_loopback(host: str) -> str:
    return host if host == "127.0.0.1" else _resolve(host)


services.resolve_ip_for_localhost = _keep_loopback

if __name__ == "__main__":
    from ray.scripts.scripts import main

    sys.exit(main())

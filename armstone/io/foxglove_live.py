"""The live view: the Foxglove SDK's WebSocket server, started once per process, off by default.

``armstone pipeline run ... --live`` calls :func:`start_live`; code that has something to show asks
:func:`live_context` for the SDK context the server serves (None when no server runs) and logs into
it. The server listens on loopback unless the user names another address. Foxglove connects to
``ws://HOST:PORT`` ("Open connection" > "Foxglove WebSocket").
"""

from __future__ import annotations

from typing import Any

_LIVE: dict[str, Any] = {}


def start_live(host: str = "127.0.0.1", port: int = 8765, name: str = "armstone") -> int:
    """Start the live server (once; later calls return the running one's port).

    Parameters
    ----------
    host : str
        Address to listen on (loopback by default).
    port : int
        TCP port; 0 picks a free one.

    Returns
    -------
    int
        The port the server listens on.
    """
    if "server" in _LIVE:
        return int(_LIVE["server"].port)
    import foxglove

    context = foxglove.Context()
    server = foxglove.start_server(name=name, host=host, port=port, context=context)
    _LIVE.update(server=server, context=context, host=host)
    return int(server.port)


def live_context() -> Any:
    """The SDK context the live server serves, or None when no server runs."""
    return _LIVE.get("context")


def stop_live() -> None:
    """Stop the live server, if one runs."""
    server = _LIVE.pop("server", None)
    _LIVE.clear()
    if server is not None:
        server.stop()

"""The live view: the Foxglove SDK's WebSocket server, started once per process, off by default.

``armstone pipeline run ... --live`` calls :func:`start_live`; code that has something to show asks
:func:`live_context` for the SDK context the server serves (None when no server runs) and logs into
it. The server listens on loopback unless the user names another address. Foxglove connects to
``ws://HOST:PORT`` ("Open connection" > "Foxglove WebSocket").
"""

from __future__ import annotations

from typing import Any

_LIVE: dict[str, Any] = {}


def start_live(host: str = "127.0.0.1", port: int = 8765, name: str = "armstone", wait_s: float = 0.0) -> int:
    """Start the live server (once; later calls return the running one's port).

    Parameters
    ----------
    host : str
        Address to listen on (loopback by default).
    port : int
        TCP port; 0 picks a free one.
    wait_s : float
        How long what is shown live waits for a client to subscribe before it starts
        (:func:`wait_for_subscriber`; 0: it does not wait).

    Returns
    -------
    int
        The port the server listens on.
    """
    if "server" in _LIVE:
        return int(_LIVE["server"].port)
    import foxglove

    if wait_s < 0:
        raise ValueError(f"wait_s must be >= 0, got {wait_s}")
    context = foxglove.Context()
    listener = _Subscriptions()
    server = foxglove.start_server(name=name, host=host, port=port, context=context, server_listener=listener)
    _LIVE.update(server=server, context=context, host=host, listener=listener, wait_s=float(wait_s))
    return int(server.port)


class _Subscriptions:
    """A server listener that records the topics clients subscribe to (a foxglove ``ServerListener``)."""

    def __init__(self) -> None:
        import threading

        self.topics: set[str] = set()
        self.changed = threading.Condition()

    def on_subscribe(self, client: Any, channel: Any) -> None:
        with self.changed:
            self.topics.add(str(channel.topic))
            self.changed.notify_all()


def wait_for_subscriber(topic: str) -> bool:
    """Wait up to the server's ``wait_s`` for a client to subscribe to ``topic`` (its channel must exist).

    Returns whether one has (True at once when no server runs or it does not wait).
    """
    listener, wait_s = _LIVE.get("listener"), float(_LIVE.get("wait_s", 0.0))
    if listener is None or wait_s <= 0:
        return True
    with listener.changed:
        return listener.changed.wait_for(lambda: topic in listener.topics, timeout=wait_s)


def live_context() -> Any:
    """The SDK context the live server serves, or None when no server runs."""
    return _LIVE.get("context")


def stop_live() -> None:
    """Stop the live server, if one runs."""
    server = _LIVE.pop("server", None)
    _LIVE.clear()
    if server is not None:
        server.stop()

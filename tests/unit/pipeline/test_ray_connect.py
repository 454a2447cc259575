"""Joining a Ray cluster: addresses and tokens checked before Ray is asked (no cluster needed here;
tests/integration/test_sweep_cluster.py joins a real one)."""

from __future__ import annotations

import socket
from pathlib import Path

import pytest

from armstone.errors import InputError
from armstone.pipeline.ray_connect import join, token_source


@pytest.fixture
def user(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    home = tmp_path / "home"
    (home / ".ray").mkdir(parents=True)
    monkeypatch.setenv("HOME", str(home))
    for k in ("RAY_AUTH_TOKEN", "RAY_AUTH_TOKEN_PATH", "RAY_AUTH_MODE"):
        monkeypatch.delenv(k, raising=False)
    return home


def test_the_token_is_looked_for_where_ray_looks_in_ray_s_order(user: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    assert token_source() is None
    (user / ".ray" / "auth_token").write_text("\n")
    assert token_source() is None  # an empty file is no token
    (user / ".ray" / "auth_token").write_text("abc\n")
    assert token_source() == str(user / ".ray" / "auth_token")
    path = user / "elsewhere"
    monkeypatch.setenv("RAY_AUTH_TOKEN_PATH", str(path))
    assert token_source() is None  # Ray reads only the file named, and fails if it is missing
    path.write_text("def")
    assert token_source() == f"RAY_AUTH_TOKEN_PATH ({path})"
    monkeypatch.setenv("RAY_AUTH_TOKEN", "ghi")
    assert token_source() == "RAY_AUTH_TOKEN"


@pytest.mark.parametrize(("address", "says"), [
    ("6379", "give it as HOST:PORT"),
    ("head:", "give it as HOST:PORT"),
    ("ray://head:10001", "not a ray:// client address"),
    ("no-such-host.invalid:6379", "does not resolve"),
])
def test_a_bad_address_is_one_message_on_the_flag(user: Path, address: str, says: str) -> None:
    with pytest.raises(InputError) as info:
        join(address, {})
    assert info.value.file == "--address" and says in info.value.message


def test_a_port_nobody_listens_on_says_how_to_start_a_head(user: Path) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # free once closed
    with pytest.raises(InputError, match=f"nothing listens on port {port}.*ray start --head --port={port}"):
        join(f"127.0.0.1:{port}", {})

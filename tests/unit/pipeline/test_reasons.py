"""How a stage says which config keys changed since its last run."""

from __future__ import annotations

from armstone.pipeline.reasons import config_changes


def test_leaves_nested_keys_and_whole_lists_are_named_once() -> None:
    old = {"mpc": {"base_weights": [2.0, 2.0, 2.0], "mode": "hybrid", "sigma": 25.0}, "layers": [0, 1, 2], "seed": 0}
    new = {"mpc": {"base_weights": None, "mode": "hybrid", "mu": 0.005}, "layers": [0], "seed": 0}
    assert config_changes(old, new) == [
        "config key layers changed ([0, 1, 2] -> [0])",
        "config key mpc.base_weights changed ([2.0, 2.0, 2.0] -> None)",
        "config key mpc.mu added (0.005)",
        "config key mpc.sigma removed (was 25.0)",
    ]


def test_nothing_changed_says_nothing_and_a_mapping_replaced_by_a_value_is_one_change() -> None:
    assert config_changes({"a": {"b": 1}}, {"a": {"b": 1}}) == []
    assert config_changes({"a": {"b": 1}}, {"a": 3}) == ["config key a changed ({'b': 1} -> 3)"]

"""The field-level diff `gate check` prints when a claim gets a new version."""

from __future__ import annotations

from gate_service.cli.spec_diff import spec_diff


def test_only_the_changed_fields_are_listed_in_path_order() -> None:
    old = {"name": "c", "expect": "pass", "n_boot": 1000, "where": {"body": "a1"}}
    new = {"name": "c", "expect": "fail", "n_boot": 1000, "where": {"body": "go1"}}
    assert spec_diff(old, new) == ['expect: "pass" → "fail"', 'where.body: "a1" → "go1"']


def test_added_and_removed_fields_read_unset() -> None:
    assert spec_diff({"a": 1}, {"a": 1, "margin": 0.1}) == ["margin: (unset) → 0.1"]
    assert spec_diff({"a": 1, "where": {"x": [1, 2]}}, {"a": 1}) == ["where.x: [1, 2] → (unset)"]
    assert spec_diff({"m": ["a", "b"]}, {"m": ["b", "a"]}) == ['m: ["a", "b"] → ["b", "a"]']
    assert spec_diff({"a": None}, {"a": None}) == []

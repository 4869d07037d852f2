"""The stealth view's model mapping: defaults by kind and domain, wildcards, a user's file over
the defaults, unknown types counted."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from dynfx.errors import UserError
from dynfx.viewer.entity_models import ModelMapping, load_rules, parse_pattern


@pytest.mark.parametrize(
    ("entity_type", "model"),
    [
        ((1, 1, 225, 1, 1, 3, 0), "land-vehicle"),  # M1A2
        ((1, 2, 222, 20, 2, 0, 0), "helicopter"),  # VR-Forces' attack helicopter
        ((1, 2, 225, 1, 1, 0, 0), "aircraft"),
        ((1, 3, 225, 6, 1, 0, 0), "ship"),
        ((3, 1, 225, 1, 0, 0, 0), "person"),
        ((2, 2, 222, 1, 8, 0, 0), "munition"),
    ],
)
def test_the_defaults_go_by_kind_and_domain(entity_type: tuple[int, ...], model: str) -> None:
    m = ModelMapping()
    assert m.model_for(entity_type) == model  # type: ignore[arg-type]
    assert not m.unknown


def test_a_user_file_overrides_and_unknown_types_are_counted(tmp_path: Path) -> None:
    f = tmp_path / "models.toml"
    f.write_text('default = "ship"\n[models]\n"1.1.225" = "box"\n"1.1.225.1.1.3" = "person"\n')
    m = ModelMapping.from_file(f)
    assert m.model_for((1, 1, 225, 1, 1, 3, 0)) == "person"  # the more specific pattern
    assert m.model_for((1, 1, 225, 2, 0, 0, 0)) == "box"
    assert m.model_for((1, 1, 222, 2, 0, 0, 0)) == "land-vehicle"  # the defaults still apply
    assert m.model_for((7, 0, 0, 0, 0, 0, 0)) == "ship" and m.model_for((7, 0, 0, 0, 0, 0, 0))
    assert m.unknown == {(7, 0, 0, 0, 0, 0, 0)}  # a radio: no pattern, counted once


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ('{"models": {"1.x": "box"}}', "'x' is not * or a number"),
        ('{"models": {"1.1": "tank"}}', "model 'tank' is not one of"),
        ('{"models": {"1.1.1.1.1.1.1.1": "box"}}', "1 to 7"),
        ('{"model": {}}', "unknown key 'model'"),
        ("{not json", "not valid JSON"),
    ],
)
def test_a_bad_file_is_one_user_error(tmp_path: Path, text: str, needle: str) -> None:
    f = tmp_path / "bad.json"
    f.write_text(text)
    with pytest.raises(UserError, match=re.escape(needle)) as err:
        load_rules(f)
    assert "\n" not in str(err.value)


def test_patterns_fill_missing_fields_with_wildcards() -> None:
    assert parse_pattern("1.*.225") == (1, None, 225, None, None, None, None)

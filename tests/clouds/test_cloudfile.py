"""The cloud file: round trip, atomic writes, and errors that name the field and range."""

from __future__ import annotations

import json
import os

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dynfx.clouds import cloudfile as cf
from dynfx.clouds.atmosphere import StratusLayer
from dynfx.clouds.distributions import Distribution
from dynfx.clouds.puff import Light, Material
from dynfx.errors import UserError


def _design() -> cf.CloudDesign:
    d = cf.CloudDesign(puff_count=100, scale=30.0, form="classic").with_distribution(
        Distribution.UNIFORM, 3, 4
    )
    return cf.CloudDesign(
        **{
            **d.__dict__,
            "material": Material(ambient=(0.1, 0.2, 0.3), alpha=0.4),
            "light": Light(quadrant=2),
        }
    )


def test_round_trip(tmp_path):
    d = _design()
    p = cf.save(d, tmp_path / "c.json")
    assert cf.load(p) == d
    doc = json.loads(p.read_text())
    assert doc["format"] == "dynfx-cloud" and doc["version"] == 1
    assert doc["distribution"] == {"kind": "uniform", "rows": 4, "depth": 3}


@settings(max_examples=40)
@given(
    count=st.integers(1, 500),
    scale=st.floats(0.01, 10000),
    alpha=st.sampled_from([i / 10 for i in range(11)]),
    quadrant=st.integers(1, 4),
    shown=st.booleans(),
)
def test_round_trip_any_values(count, scale, alpha, quadrant, shown):
    d = cf.CloudDesign(
        puff_count=count,
        scale=scale,
        material=Material(alpha=alpha),
        light=Light(quadrant=quadrant),
    )
    d = cf.CloudDesign(
        **{**d.__dict__, "atmosphere": d.atmosphere.with_stratus(StratusLayer(shown=shown))}
    )
    assert cf.loads(cf.dumps(d)) == d


def _bad(tmp_path, mutate) -> str:
    doc = cf.to_dict(_design())
    mutate(doc)
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(doc))
    with pytest.raises(UserError) as exc:
        cf.load(p)
    msg = str(exc.value)
    assert str(p) in msg and "\n" not in msg
    return msg


@pytest.mark.parametrize(
    ("mutate", "expected"),
    [
        (
            lambda d: d["material"].__setitem__("alpha", 1.5),
            "material.alpha: expected a number 0..1, got 1.5",
        ),
        (
            lambda d: d["material"]["ambient"].__setitem__(1, -0.1),
            "material.ambient[1]: expected a number 0..1",
        ),
        (
            lambda d: d["material"].__setitem__("ambient", [1, 1]),
            "material.ambient: expected 3 numbers 0..1",
        ),
        (
            lambda d: d["light"].__setitem__("quadrant", 5),
            "light.quadrant: expected a whole number 1..4, got 5",
        ),
        (
            lambda d: d["puffs"].__setitem__("count", 0),
            "puffs.count: expected a whole number 1..100000",
        ),
        (
            lambda d: d["puffs"].__setitem__("count", "100"),
            'puffs.count: expected a whole number 1..100000, got "100"',
        ),
        (
            lambda d: d["puffs"].__setitem__("form", "cube"),
            "puffs.form: expected one of sprite, classic",
        ),
        (
            lambda d: d["distribution"].__setitem__("kind", "gaussian"),
            "distribution.kind: expected one of row, uniform",
        ),
        (
            lambda d: d["distribution"].__setitem__("rows", 11),
            "distribution.rows: expected a whole number 1..10",
        ),
        (
            lambda d: d["distribution"].__setitem__("depth", 4),
            "distribution.depth: expected one of 1, 3, 5, 10",
        ),
        (
            lambda d: d["atmosphere"]["stratus"].__setitem__("top", 100),
            "atmosphere.stratus.top: expected more than bottom",
        ),
        (lambda d: d["material"].__setitem__("alhpa", 0.5), "material.alhpa: unknown field"),
        (lambda d: d.__setitem__("version", 3), "version 3 is newer than this dynfx reads"),
        (lambda d: d.pop("version"), "version: missing"),
        (lambda d: d.__setitem__("format", "other"), "format: expected one of dynfx-cloud"),
        (lambda d: d.__setitem__("light", [1]), "light: expected a JSON object {...}, got a list"),
        (
            lambda d: d["material"].__setitem__("texture_only", 1),
            "material.texture_only: expected true or false",
        ),
    ],
)
def test_hand_edited_file_errors_name_field_and_range(tmp_path, mutate, expected):
    assert expected in _bad(tmp_path, mutate)


def test_depth_limit_in_a_hand_edited_file(tmp_path):
    msg = _bad(tmp_path, lambda d: d["puffs"].__setitem__("count", 15))
    assert "distribution.depth: depth 3 needs at least 20 puffs (the cloud has 15)" in msg


def test_truncated_and_corrupt_files(tmp_path):
    good = cf.dumps(_design())
    p = tmp_path / "t.json"
    for cut in (0, 1, 10, len(good) // 2, len(good) - 3):
        p.write_text(good[:cut])
        with pytest.raises(UserError, match="not a cloud file|expected"):
            cf.load(p)
    p.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(UserError, match="not UTF-8"):
        cf.load(p)
    with pytest.raises(UserError, match="no such cloud file"):
        cf.load(tmp_path / "missing.json")


def test_missing_fields_take_defaults(tmp_path):
    p = tmp_path / "min.json"
    p.write_text('{"format": "dynfx-cloud", "version": 1, "puffs": {"count": 3}}')
    d = cf.load(p)
    assert d.puff_count == 3 and d.material == Material() and d.distribution is Distribution.ROW


def test_save_is_atomic_when_the_write_fails(tmp_path, monkeypatch):
    p = cf.save(_design(), tmp_path / "c.json")
    before = p.read_bytes()

    def broken_fsync(fd: int) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", broken_fsync)
    with pytest.raises(OSError):
        cf.save(cf.CloudDesign(puff_count=7), p)
    assert p.read_bytes() == before  # the old file is whole
    assert [f.name for f in tmp_path.iterdir()] == ["c.json"]  # no temporary left behind


def test_save_into_missing_folder_is_a_user_error(tmp_path):
    with pytest.raises(UserError, match="does not exist"):
        cf.save(_design(), tmp_path / "nope" / "c.json")


@settings(max_examples=300 if os.environ.get("DYNFX_FULL") == "1" else 60, deadline=None)
@given(data=st.data())
def test_any_corruption_gives_a_user_error_or_a_valid_design(tmp_path_factory, data):
    """Truncated, bit-flipped or spliced files never raise anything but UserError."""
    good = cf.dumps(_design()).encode()
    kind = data.draw(st.sampled_from(["truncate", "flip", "splice"]))
    if kind == "truncate":
        bad = good[: data.draw(st.integers(0, len(good) - 1))]
    elif kind == "flip":
        i = data.draw(st.integers(0, len(good) - 1))
        bad = good[:i] + bytes([good[i] ^ data.draw(st.integers(1, 255))]) + good[i + 1 :]
    else:
        i = data.draw(st.integers(0, len(good)))
        bad = good[:i] + data.draw(st.binary(min_size=1, max_size=12)) + good[i:]
    p = tmp_path_factory.mktemp("fuzz") / "c.json"
    p.write_bytes(bad)
    try:
        d = cf.load(p)
    except UserError as exc:
        assert "\n" not in str(exc) and str(p) in str(exc)
    else:
        assert isinstance(d, cf.CloudDesign) and d.puff_count >= 1


def test_not_an_object_and_deep_nesting(tmp_path):
    p = tmp_path / "c.json"
    p.write_text("[1, 2]")
    with pytest.raises(UserError, match="document: expected a JSON object"):
        cf.load(p)
    p.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(UserError, match="not a cloud file"):
        cf.load(p)

"""One layout per record: the object codecs' struct formats and the batch codecs' numpy dtypes are
built from it, so they must agree field by field; and every modelled PDU has a registered JSON
form."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from dynfx.dis import batch, batch_state, destructible, entity_state, point_object, warfare
from dynfx.dis.header import HEADER, HEADER_LAYOUT
from dynfx.dis.layout import LAYOUTS, Field, Layout, define, raw, text, u8, u16
from dynfx.dis.records import BURST, VARIABLE_PARAMETER
from dynfx.dis.registry import BY_CLASS, JSON_BY_CLASS, JSON_BY_NAME
from dynfx.dis.unknown import UnknownPdu

EXPECTED = {
    "header",
    "variable_parameter",
    "burst_descriptor",
    "sequence_record",
    "create_modify_record",
    "deletion",
    "sequence_list_head",
    "reply_object_head",
    "request_object",
    "entity_state",
    "fire",
    "detonation",
    "point_object_state",
}


def _check_agrees(layout: Layout) -> None:
    dt = layout.dtype()
    assert dt.itemsize == layout.struct.size == struct.calcsize(layout.format)
    assert dt.names == tuple(f.name for f in layout.fields)
    offsets = layout.offsets()
    for f in layout.fields:
        sub, at = dt.fields[f.name][:2]  # type: ignore[index]
        assert at == offsets[f.name], (layout.name, f.name)
        assert sub.itemsize == struct.calcsize(">" + f.format), (layout.name, f.name)
        assert sub.base.byteorder in ("|", ">"), (layout.name, f.name)  # explicit big-endian


def test_every_record_is_described() -> None:
    assert set(LAYOUTS) >= EXPECTED


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_numpy_dtype_and_struct_agree(name: str) -> None:
    layout = LAYOUTS[name]
    _check_agrees(layout)


@pytest.mark.parametrize("body", ["entity_state", "fire", "detonation"])
def test_batch_layouts_agree(body: str) -> None:
    _check_agrees(HEADER_LAYOUT + LAYOUTS[body])  # the batch dtypes put the header first


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_the_same_bytes_read_the_same_through_both(name: str) -> None:
    layout = LAYOUTS[name]
    blob = bytes(range(7, 7 + layout.size))
    values = layout.struct.unpack(blob)
    row = np.frombuffer(blob, dtype=layout.dtype())[0]
    i = 0
    for f in layout.fields:
        n = 1 if f.code == "s" else f.count
        got = values[i : i + n]
        i += n
        cell = row[f.name]
        if f.code == "s":
            assert bytes(np.asarray(cell).tobytes()) == got[0]
        elif f.code in "fd":
            np.testing.assert_array_equal(np.atleast_1d(cell), np.asarray(got, dtype=cell.dtype))
        else:
            assert np.atleast_1d(cell).tolist() == list(got)
    assert i == len(values)


def test_codecs_and_batches_use_the_layouts() -> None:
    assert HEADER is HEADER_LAYOUT.struct and HEADER.size == 12
    assert destructible.RECORD is destructible.RECORD_LAYOUT.struct
    assert destructible.RECORD.size == destructible.RECORD_SIZE == 80
    assert destructible.RECORD_LAYOUT.dtype() == batch.WIRE_RECORD
    assert batch._HEAD.size == 16
    assert entity_state.FIXED is entity_state.ENTITY_STATE_LAYOUT.struct
    assert warfare.FIRE is warfare.FIRE_LAYOUT.struct
    assert warfare.DETONATION is warfare.DETONATION_LAYOUT.struct
    assert point_object.POS is point_object.POINT_OBJECT_STATE_LAYOUT.struct
    assert point_object.POINT_OBJECT_STATE_SIZE == 88
    assert BURST.size == 16 and VARIABLE_PARAMETER.size == 16
    for kind, body in (
        (batch_state.ENTITY_STATE, entity_state.ENTITY_STATE_LAYOUT),
        (batch_state.FIRE, warfare.FIRE_LAYOUT),
        (batch_state.DETONATION, warfare.DETONATION_LAYOUT),
    ):
        assert kind.dtype == (HEADER_LAYOUT + body).dtype()
        assert kind.size == 12 + body.size


def test_documented_offsets() -> None:
    # the module docstrings give offsets from the start of the PDU (the header is 12 bytes)
    def at(layout: Layout, *names: str) -> list[int]:
        offsets = layout.offsets()
        return [12 + offsets[n] for n in names]

    es = entity_state.ENTITY_STATE_LAYOUT
    assert at(es, "entity_id", "variable_parameter_count", "location") == [12, 19, 48]
    assert at(es, "dead_reckoning_other_parameters", "marking", "capabilities") == [89, 129, 140]
    cm = destructible.RECORD_LAYOUT
    assert at(cm, "object_id", "location", "orientation", "appearance") == [20, 28, 52, 88]
    det = warfare.DETONATION_LAYOUT
    assert at(det, "variable_parameter_count", "detonation_padding") == [101, 102]
    pos = point_object.POINT_OBJECT_STATE_LAYOUT
    assert at(pos, "location", "requester_id", "receiver_id") == [32, 76, 80]


def test_byte_fields_in_numpy() -> None:
    layout = Layout("t", (u8("a"), raw("b", 3), text("c", 4), u16("d", 2)))
    assert layout.format == ">B3s4s2H"
    descr = [("a", "|u1"), ("b", "|u1", (3,)), ("c", "|S4"), ("d", ">u2", (2,))]
    assert layout.dtype().descr == descr


def test_bad_layouts_are_refused() -> None:
    with pytest.raises(ValueError, match="duplicate"):
        Layout("t", (u8("a"), u16("a")))
    with pytest.raises(ValueError, match="bad code"):
        Field("x", "q")
    with pytest.raises(ValueError, match="already defined"):
        define("header", u8("x"))


def test_every_model_has_a_json_form() -> None:
    for cls, codec in BY_CLASS.items():
        form = JSON_BY_CLASS[cls]
        assert form.name == codec.name == cls.NAME  # type: ignore[attr-defined]
        assert JSON_BY_NAME[form.name] is form
    assert JSON_BY_NAME["unknown"].cls is UnknownPdu

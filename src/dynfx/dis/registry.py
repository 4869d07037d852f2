"""PDU type -> codec, and model / ``pdu_name`` -> JSON form. Decoders look a type up here; anything
absent is kept as UnknownPdu. :mod:`dynfx.dis.jsonio` looks JSON forms up here."""

from __future__ import annotations

from dynfx.dis import (
    destructible,
    entity_state,
    environmental,
    point_object,
    unknown,
    warfare,
)
from dynfx.dis._wire import Codec, JsonForm
from dynfx.dis.errors import FieldError

BY_TYPE: dict[int, Codec] = {}
BY_CLASS: dict[type, Codec] = {}
JSON_BY_CLASS: dict[type, JsonForm] = {}
JSON_BY_NAME: dict[str, JsonForm] = {}


def register_json(form: JsonForm) -> None:
    """Add a JSON form (``register`` does it for a codec that has one)."""
    if form.name in JSON_BY_NAME and JSON_BY_NAME[form.name].cls is not form.cls:
        raise FieldError(
            f"PDU name {form.name!r} already has a JSON form ({JSON_BY_NAME[form.name].cls.__name__})"
        )
    JSON_BY_CLASS[form.cls] = form
    JSON_BY_NAME[form.name] = form


def register(codec: Codec) -> None:
    """Add a codec (a user may teach dynfx a PDU type of their own)."""
    if codec.pdu_type in BY_TYPE and BY_TYPE[codec.pdu_type].cls is not codec.cls:
        raise FieldError(
            f"PDU type {codec.pdu_type} already has a codec ({BY_TYPE[codec.pdu_type].name})"
        )
    form = codec.json_form
    if form is not None:
        register_json(form)
    BY_TYPE[codec.pdu_type] = codec
    BY_CLASS[codec.cls] = codec


for _module in (destructible, entity_state, warfare, point_object, environmental):
    for _codec in _module.CODECS:
        register(_codec)
register_json(unknown.JSON_FORM)

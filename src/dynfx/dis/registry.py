"""PDU type -> codec. Decoders look a type up here; anything absent is kept as UnknownPdu."""

from __future__ import annotations

from dynfx.dis import destructible, entity_state, point_object, warfare
from dynfx.dis._wire import Codec
from dynfx.dis.errors import FieldError

BY_TYPE: dict[int, Codec] = {}
BY_CLASS: dict[type, Codec] = {}


def register(codec: Codec) -> None:
    """Add a codec (a user may teach dynfx a PDU type of their own)."""
    if codec.pdu_type in BY_TYPE and BY_TYPE[codec.pdu_type].cls is not codec.cls:
        raise FieldError(
            f"PDU type {codec.pdu_type} already has a codec ({BY_TYPE[codec.pdu_type].name})"
        )
    BY_TYPE[codec.pdu_type] = codec
    BY_CLASS[codec.cls] = codec


for _module in (destructible, entity_state, warfare, point_object):
    for _codec in _module.CODECS:
        register(_codec)

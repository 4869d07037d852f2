"""Error types of the DIS codec.

Local misuse (building a PDU with a value that cannot be encoded) raises :class:`FieldError`, which
is both a :class:`dynfx.errors.LocalProtocolError` and a :class:`ValueError`. Remote garbage never
raises: :func:`dynfx.dis.decode_datagram` turns it into a :class:`dynfx.dis.bundle.DecodeError`.
"""

from __future__ import annotations

from dynfx.errors import LocalProtocolError


class FieldError(LocalProtocolError, ValueError):
    """A PDU model was given a value that its wire field cannot hold."""


class JsonError(FieldError):
    """A JSON object that does not describe a PDU (names the field and what was expected)."""

"""Error types shared by every package.

Whose fault it was decides the type (h11's habit): a user's bad file, flag or value is a
:class:`UserError` (the CLI prints its one line and exits 2); garbage from the network is never
raised past a decoder, it becomes a counted decode error in :mod:`dynfx.dis`.
"""

from __future__ import annotations


class DynfxError(Exception):
    """Base of every error dynfx raises on purpose."""


class UserError(DynfxError):
    """A user mistake: a bad file, flag or value. The message is one line naming what was wrong."""


class LocalProtocolError(DynfxError):
    """The caller misused an API (a bug in the calling code, not bad remote data)."""

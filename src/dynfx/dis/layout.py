"""Record layouts: one description of a wire record gives both its ``struct`` and its numpy dtype.

A :class:`Layout` is an ordered list of big-endian :class:`Field` s (name, ``struct`` format
character, count). The object codecs unpack with ``layout.struct`` and the batch codecs view the
same bytes through ``layout.dtype()``, so adding a field to a record touches one place. Numpy is
imported only when a dtype is asked for (the object codec does not need it).

Counts: a numeric field of count n is n values in ``struct`` and an (n,) sub-array in numpy; a
``raw`` field of n bytes is one ``bytes`` value (``ns``) in ``struct`` and an (n,) uint8 sub-array
in numpy; a ``text`` field of n bytes is ``ns`` in ``struct`` and ``Sn`` in numpy.
"""

from __future__ import annotations

import functools
import struct
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np

_NUMPY = {"B": "u1", "H": ">u2", "I": ">u4", "f": ">f4", "d": ">f8", "s": "S"}


@dataclass(frozen=True, slots=True)
class Field:
    """One wire field: ``code`` is a ``struct`` format character (B H I f d s), ``count`` the
    number of values (bytes for ``s``); ``bytes_array`` makes an ``s`` field an (n,) uint8 array in
    numpy instead of an ``Sn`` string."""

    name: str
    code: str
    count: int = 1
    bytes_array: bool = False

    def __post_init__(self) -> None:
        if self.code not in _NUMPY or self.count < 1:
            raise ValueError(f"Field {self.name}: bad code {self.code!r} or count {self.count}")

    @property
    def format(self) -> str:
        """This field's ``struct`` format (no byte order)."""
        if self.code == "s" or self.count > 1:
            return f"{self.count}{self.code}"
        return self.code

    @property
    def numpy(self) -> tuple[str, str, tuple[int, ...]]:
        """(name, numpy type, shape) of this field in a structured dtype."""
        if self.code == "s":
            if self.bytes_array:
                return (self.name, "u1", (self.count,))
            return (self.name, f"S{self.count}", ())
        shape = (self.count,) if self.count > 1 else ()
        return (self.name, _NUMPY[self.code], shape)


def u8(name: str, n: int = 1) -> Field:
    return Field(name, "B", n)


def u16(name: str, n: int = 1) -> Field:
    return Field(name, "H", n)


def u32(name: str, n: int = 1) -> Field:
    return Field(name, "I", n)


def f32(name: str, n: int = 1) -> Field:
    return Field(name, "f", n)


def f64(name: str, n: int = 1) -> Field:
    return Field(name, "d", n)


def raw(name: str, n: int) -> Field:
    """n bytes kept raw: one ``bytes`` value in ``struct``, an (n,) uint8 array in numpy."""
    return Field(name, "s", n, bytes_array=True)


def text(name: str, n: int) -> Field:
    """n bytes of text: one ``bytes`` value in ``struct``, an ``Sn`` string in numpy."""
    return Field(name, "s", n)


@dataclass(frozen=True)
class Layout:
    """An ordered, packed, big-endian record (no alignment, as on the wire)."""

    name: str
    fields: tuple[Field, ...]

    def __post_init__(self) -> None:
        names = [f.name for f in self.fields]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"Layout {self.name}: duplicate field names {dup}")

    def __add__(self, other: Layout) -> Layout:
        return Layout(f"{self.name}+{other.name}", self.fields + other.fields)

    @property
    def format(self) -> str:
        return ">" + "".join(f.format for f in self.fields)

    @functools.cached_property
    def struct(self) -> struct.Struct:
        return struct.Struct(self.format)

    @property
    def size(self) -> int:
        return self.struct.size

    def offsets(self) -> dict[str, int]:
        """Byte offset of every field from the start of the record."""
        out, at = {}, 0
        for f in self.fields:
            out[f.name] = at
            at += struct.calcsize(">" + f.format)
        return out

    def numpy_fields(self) -> list[tuple[str, str, tuple[int, ...]]]:
        return [f.numpy for f in self.fields]

    def dtype(self) -> np.dtype[np.void]:
        """The wire dtype (explicit big-endian fields; numpy is imported here)."""
        return _dtype(self.fields)


@functools.cache
def _dtype(fields: tuple[Field, ...]) -> np.dtype[np.void]:
    import numpy as np

    return np.dtype([(n, c, s) if s else (n, c) for n, c, s in (f.numpy for f in fields)])


LAYOUTS: dict[str, Layout] = {}


def define(name: str, *fields: Field) -> Layout:
    """A named layout, listed in :data:`LAYOUTS` (tests check every one against numpy)."""
    layout = Layout(name, fields)
    if name in LAYOUTS and LAYOUTS[name] != layout:
        raise ValueError(f"layout {name} is already defined differently")
    LAYOUTS[name] = layout
    return layout

"""Batch decoding and encoding of Entity State, Fire and Detonation PDUs into structure-of-arrays.

A receiver with thousands of entities decodes a frame's datagrams at once: the PDU boundaries of
every datagram (bundles included) are found with vectorised header reads, each PDU is checked as
:func:`dynfx.dis.decode_datagram` checks it (version, length, count), and the fixed parts are viewed
through a numpy structured dtype with explicit big-endian fields (built from the object codecs'
layouts, :mod:`dynfx.dis.layout`), then copied to native arrays
(``batch["location"]`` is an (n, 3) float64 array, ready for :func:`dynfx.dis.deadreckon.extrapolate`).

Variable parameter records of Entity State and Detonation are not part of the arrays (their count
is, as ``variable_parameter_count``; decode such PDUs with the object decoder when you need them).
"""

from __future__ import annotations

import dataclasses
import functools
import struct
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from numpy.typing import NDArray

from dynfx.dis.bundle import DecodeError, decode_datagram
from dynfx.dis.entity_state import ENTITY_STATE_LAYOUT
from dynfx.dis.errors import FieldError
from dynfx.dis.header import HEADER_LAYOUT, HEADER_SIZE, MAX_VERSION, MIN_VERSION
from dynfx.dis.records import ENTITY_TYPE_NAMES
from dynfx.dis.warfare import DETONATION_LAYOUT, FIRE_LAYOUT

Arr = NDArray[np.generic]

# The wire layouts are the object codecs' (header + fixed part), so both read the same bytes.
_ENTITY_STATE = HEADER_LAYOUT + ENTITY_STATE_LAYOUT
_FIRE = HEADER_LAYOUT + FIRE_LAYOUT
_DETONATION = HEADER_LAYOUT + DETONATION_LAYOUT
ENTITY_STATE_FIELDS = _ENTITY_STATE.numpy_fields()
FIRE_FIELDS = _FIRE.numpy_fields()
DETONATION_FIELDS = _DETONATION.numpy_fields()


@dataclass(frozen=True)
class Kind:
    name: str
    pdu_type: int
    family: int
    dtype: np.dtype[np.void]
    count_field: str | None  # variable parameter count (16-byte records after the fixed part)

    @property
    def size(self) -> int:
        return int(self.dtype.itemsize)


ENTITY_STATE = Kind("entity_state", 1, 1, _ENTITY_STATE.dtype(), "variable_parameter_count")
FIRE = Kind("fire", 2, 2, _FIRE.dtype(), None)
DETONATION = Kind("detonation", 3, 2, _DETONATION.dtype(), "variable_parameter_count")
assert (ENTITY_STATE.size, FIRE.size, DETONATION.size) == (144, 96, 104)


@dataclass
class Batch:
    """n PDUs of one kind as native arrays.

    ``batch["location"]`` is an (n, 3) float64 view of ``records`` (one native-order structured
    copy of the wire bytes; writing to a view changes what :func:`encode_batch` writes); entity
    types (``entity_type``, ``alternative_entity_type``, ``munition_type``) come out as (n, 7)
    uint16 arrays; ``datagram`` / ``offset`` say where each PDU came from.
    """

    kind: Kind
    records: NDArray[np.void]
    datagram: NDArray[np.int64]
    offset: NDArray[np.int64]
    errors: list[DecodeError] = field(default_factory=list)

    def __len__(self) -> int:
        return int(self.records.shape[0])

    def __getitem__(self, name: str) -> Arr:
        names = self.records.dtype.names or ()
        if name in names:
            return self.records[name]
        if f"{name}.kind" in names:
            return np.stack(
                [self.records[f"{name}.{t}"].astype(np.uint16) for t in ENTITY_TYPE_NAMES], axis=-1
            )
        raise KeyError(name)

    @property
    def names(self) -> list[str]:
        seen: list[str] = []
        for n in self.records.dtype.names or ():
            base = n.split(".")[0]
            if base not in seen:
                seen.append(base)
        return seen


@dataclass
class PduIndex:
    """Where every PDU of a list of datagrams lies in their concatenation."""

    joined: bytes
    start: NDArray[np.int64]
    length: NDArray[np.int64]
    pdu_type: NDArray[np.uint8]
    datagram: NDArray[np.int64]
    dgram_start: NDArray[np.int64]
    errors: list[DecodeError]


def index_datagrams(datagrams: Sequence[bytes]) -> PduIndex:
    """Split every datagram on its length fields, vectorised across datagrams (one round per
    bundle position). Headers that cannot be trusted end their datagram with a DecodeError."""
    n = len(datagrams)
    sizes = np.fromiter(map(len, datagrams), dtype=np.int64, count=n)
    joined = b"".join(datagrams)
    buf = np.frombuffer(joined, dtype=np.uint8)
    dstart = np.cumsum(sizes) - sizes
    dend = dstart + sizes
    cur, active = dstart.copy(), np.arange(n)
    starts, lengths, types, owners = [], [], [], []
    bad: list[tuple[int, int]] = []
    while active.size:
        rem = dend[active] - cur[active]
        bad += [
            (int(d), int(o))
            for d, o in zip(
                active[(rem > 0) & (rem < HEADER_SIZE)],
                cur[active][(rem > 0) & (rem < HEADER_SIZE)],
                strict=True,
            )
        ]
        keep = rem >= HEADER_SIZE
        active, rem = active[keep], rem[keep]
        at = cur[active]
        v, t = buf[at], buf[at + 2]
        ln = buf[at + 8].astype(np.int64) << 8 | buf[at + 9]
        ok = (v >= MIN_VERSION) & (v <= MAX_VERSION) & (ln >= HEADER_SIZE) & (ln <= rem)
        bad += [(int(d), int(o)) for d, o in zip(active[~ok], at[~ok], strict=True)]
        active, at, ln = active[ok], at[ok], ln[ok]
        starts.append(at)
        lengths.append(ln)
        types.append(t[ok])
        owners.append(active)
        cur[active] = at + ln
    errors = []
    for d, o in bad:  # rare: reuse the object decoder for its exact message
        off = o - int(dstart[d])
        err = decode_datagram(datagrams[d][off:])[0]
        assert isinstance(err, DecodeError)
        errors.append(dataclasses.replace(err, offset=off))
    cat = np.concatenate
    return PduIndex(
        joined,
        cat(starts) if starts else np.zeros(0, np.int64),
        cat(lengths) if lengths else np.zeros(0, np.int64),
        cat(types) if types else np.zeros(0, np.uint8),
        cat(owners) if owners else np.zeros(0, np.int64),
        dstart,
        errors,
    )


def made_of(datagrams: Sequence[bytes], idx: PduIndex, fit: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Per datagram: whether every byte of it lies in PDUs that ``fit`` (one flag per PDU of
    ``idx``, the index of ``datagrams``) passes; an empty datagram passes nothing."""
    n = len(datagrams)
    sizes = np.fromiter(map(len, datagrams), dtype=np.int64, count=n)
    covered = np.bincount(idx.datagram, weights=fit * idx.length, minlength=n)
    out: NDArray[np.bool_] = (covered == sizes) & (sizes > 0)
    return out


def native_dtype(wire: np.dtype[np.void]) -> np.dtype[np.void]:
    """The same fields in native byte order (one ``astype`` converts a whole batch)."""
    fields = []
    for name in wire.names or ():
        dt = wire.fields[name][0]  # type: ignore[index]
        base, shape = dt.base, dt.shape
        native = base if base.kind == "S" else base.newbyteorder("=")
        fields.append((name, native, shape) if shape else (name, native))
    return np.dtype(fields)


def decode_batch(datagrams: Sequence[bytes], kind: Kind, index: PduIndex | None = None) -> Batch:
    """Every PDU of ``kind`` in the datagrams, as native arrays; malformed ones become errors."""
    idx = index_datagrams(datagrams) if index is None else index
    sel = np.flatnonzero(idx.pdu_type == kind.pdu_type)
    start, length = idx.start[sel], idx.length[sel]
    buf = np.frombuffer(idx.joined, dtype=np.uint8)
    expected = np.full(sel.shape, kind.size, dtype=np.int64)
    fits = length >= kind.size
    if kind.count_field is not None:
        off = kind.dtype.fields[kind.count_field][1]  # type: ignore[index]
        counts = np.zeros(sel.shape, dtype=np.int64)
        counts[fits] = buf[start[fits] + off]
        expected += 16 * counts
    ok = fits & (length == expected)
    errors = list(idx.errors)
    for i in np.flatnonzero(~ok):  # the object decoder words the reason
        d = int(idx.datagram[sel[i]])
        o = int(start[i] - idx.dgram_start[d])
        err = decode_datagram(datagrams[d][o : o + int(length[i])])[0]
        if isinstance(err, DecodeError):
            errors.append(dataclasses.replace(err, offset=o))
    start, good = start[ok], sel[ok]
    n = int(start.shape[0])
    if n and n * kind.size == len(idx.joined) and np.array_equal(start, np.arange(n) * kind.size):
        raw = np.frombuffer(idx.joined, dtype=kind.dtype)  # already back to back: no gather
    elif n:
        raw = sliding_window_view(buf, kind.size)[start].reshape(-1).view(kind.dtype)
    else:
        raw = np.zeros(0, dtype=kind.dtype)
    dg = idx.datagram[good]
    return Batch(
        kind, raw.astype(native_dtype(kind.dtype)), dg, start - idx.dgram_start[dg], errors
    )


def decode_entity_states(datagrams: Sequence[bytes]) -> Batch:
    return decode_batch(datagrams, ENTITY_STATE)


def decode_fires(datagrams: Sequence[bytes]) -> Batch:
    return decode_batch(datagrams, FIRE)


def decode_detonations(datagrams: Sequence[bytes]) -> Batch:
    return decode_batch(datagrams, DETONATION)


def encode_batch(batch: Batch) -> list[bytes]:
    """One PDU per row (header fields from the arrays, length and type filled in). Rows with
    variable parameters cannot be encoded from arrays alone (they carry only the count)."""
    kind = batch.kind
    if kind.count_field is not None and np.any(batch[kind.count_field]):
        raise FieldError(
            f"encode_batch: {kind.name} rows with variable parameters need the object encoder"
        )
    wire = batch.records.astype(kind.dtype)
    return split_pdus(wire.view(np.uint8), kind.size)  # no intermediate bytes copy


_CHUNK = 512


@functools.lru_cache(maxsize=64)
def _splitter(size: int, count: int) -> struct.Struct:
    return struct.Struct(f"{size}s" * count)


def split_pdus(blob: bytes | NDArray[np.uint8], size: int) -> list[bytes]:
    """Cut back-to-back fixed-size PDUs apart (struct does it in C, a chunk at a time); ``blob``
    may be any contiguous buffer."""
    buf = memoryview(blob).cast("B")  # type: ignore[arg-type]  # ndarray exports the buffer protocol
    n = len(buf) // size
    out: list[bytes] = []
    step = _CHUNK * size
    whole = n - n % _CHUNK
    chunk = _splitter(size, _CHUNK)
    for i in range(0, whole * size, step):
        out += chunk.unpack_from(buf, i)
    if n % _CHUNK:
        out += _splitter(size, n % _CHUNK).unpack_from(buf, whole * size)
    return out

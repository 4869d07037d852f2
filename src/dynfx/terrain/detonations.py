"""A receive round's Detonation PDUs as arrays: the terrain manager's hot path.

Under fire the terrain manager's input is datagrams of nothing but Detonation PDUs. Those are
decoded in one step with :func:`dynfx.dis.batch_state.decode_batch` and converted to the local
frame as arrays; any other datagram (another PDU type, variable parameters, anything malformed)
goes through the object decoder, so each malformed PDU is still one counted ``decode_error``
worded as :func:`dynfx.dis.decode_datagram` words it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dynfx.dis.batch_state import DETONATION, PduIndex, decode_batch, made_of
from dynfx.dis.enums import PduType
from dynfx.terrain.frame import Frame
from dynfx.terrain.matrix import HostKey

_COUNT_AT = 101  # byte of a Detonation's variable parameter count (dynfx.dis.warfare)


def detonations_only(datagrams: Sequence[bytes], idx: PduIndex) -> NDArray[np.bool_]:
    """Per datagram: whether it holds only well-formed Detonation PDUs without variable
    parameters (so the batch decoder reads it exactly as the object decoder would); ``idx`` is
    the datagrams' :func:`dynfx.dis.batch_state.index_datagrams`."""
    buf = np.frombuffer(idx.joined, dtype=np.uint8)
    fit = (idx.pdu_type == PduType.DETONATION) & (idx.length == DETONATION.size)
    fit[fit] = buf[idx.start[fit] + _COUNT_AT] == 0
    return made_of(datagrams, idx, fit)


@dataclass
class DetonationRun:
    """Detonation PDUs of one exercise, in arrival order, as arrays and lists.

    point : (n, 3) float64, the detonation's location in the local frame (ENU metres), and
    location : (n, 3) float64 as the PDU gave it (ECEF);
    owner : the firing host of each; munition_id : (site, host, entity) of each munition;
    target : (site, application, entity) of each target entity (0, 0, 0: none);
    result : (n,) detonation results; burst : (munition type 7-tuple, warhead, quantity) of each.
    ``other_exercise``: PDUs of other exercises left out.
    """

    point: NDArray[np.float64]
    location: NDArray[np.float64]
    owner: list[HostKey]
    munition_id: list[tuple[int, int, int]]
    target: list[tuple[int, int, int]]
    result: list[int]
    burst: list[tuple[tuple[int, ...], int, int]]
    other_exercise: int

    def __len__(self) -> int:
        return len(self.owner)

    def ecef(self, n: int) -> tuple[float, float, float]:
        x, y, z = self.location[n].tolist()
        return (x, y, z)


def local_points(frame: Frame, ecef: NDArray[np.float64]) -> NDArray[np.float64]:
    """(n, 3) ENU points of ECEF points, bit for bit what :meth:`Frame.point_from_ecef` gives
    for each (the same operations in the same order, not a matrix product)."""
    d = ecef - frame.origin
    r = frame.rot
    out: NDArray[np.float64] = np.empty_like(d)
    for k in range(3):
        out[:, k] = d[:, 0] * r[k, 0] + d[:, 1] * r[k, 1] + d[:, 2] * r[k, 2]
    return out


def decode_run(
    datagrams: Sequence[bytes], frame: Frame, exercise_id: int, index: PduIndex | None = None
) -> DetonationRun:
    """The Detonations of datagrams that :func:`detonations_only` passed (``index``: theirs,
    if made already)."""
    b = decode_batch(datagrams, DETONATION, index)
    order = np.lexsort((b.offset, b.datagram))  # arrival order (the batch is by bundle position)
    b.records = b.records[order]
    mine = b["exercise_id"] == exercise_id
    firing = b["firing_entity_id"][mine]
    bursts = np.column_stack(
        [b["munition_type"][mine], b["warhead"][mine], b["quantity"][mine]]
    ).tolist()
    ecef = b["location"][mine]
    return DetonationRun(
        point=local_points(frame, ecef),
        location=ecef,
        owner=[(s, h) for s, h, _ in firing.tolist()],
        munition_id=[(s, h, e) for s, h, e in b["munition_id"][mine].tolist()],
        target=[(s, h, e) for s, h, e in b["target_entity_id"][mine].tolist()],
        result=b["detonation_result"][mine].tolist(),
        burst=[(tuple(v[:7]), v[7], v[8]) for v in bursts],
        other_exercise=int(len(mine) - mine.sum()),
    )

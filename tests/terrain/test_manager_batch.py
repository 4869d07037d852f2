"""The terrain manager's receive rounds in batch (``receive_datagrams``) against the one-datagram
path, and its footprint index against a scan of every record."""

from __future__ import annotations

import random
import sqlite3
from pathlib import Path

import numpy as np
import pytest

from dynfx.dis import Detonation, EntityState, Header, RequestId, encode_pdu
from dynfx.dis.records import BurstDescriptor, VariableParameter
from dynfx.sansio import Addr
from dynfx.terrain.footprints import FootprintIndex, holds
from dynfx.terrain.frame import Frame
from dynfx.terrain.heightfield import HeightField
from dynfx.terrain.manager import ManagerConfig, TerrainManager
from dynfx.terrain.matrix import Record
from dynfx.terrain.recorder import Recorder

PEER: Addr = ("127.0.0.9", 3000)


def _datagrams(frame: Frame, n: int, seed: int) -> list[bytes]:
    """Bundles of Detonations (craters in clusters, so later ones fall on earlier ones' cells;
    entity impacts; duds; points outside the ground and NaN) with other traffic between."""
    rng = random.Random(seed)
    h, other = Header(), Header(exercise_id=2)
    dets = []
    for i in range(n):
        x, y = rng.uniform(0.0, 400.0), rng.uniform(0.0, 400.0)
        if i % 3 == 0:
            x, y = 200.0 + rng.uniform(-4, 4), 120.0 + rng.uniform(-4, 4)
        if i % 29 == 0:
            x = 5000.0  # outside the ground
        loc = frame.point_to_ecef((x, y, 0.0))
        if i % 41 == 0:
            loc = (float("nan"), 0.0, 0.0)
        pdu = Detonation(
            firing_entity_id=(1, 10 + i % 5, 1),
            munition_id=(1, 10 + i % 5, 100 + i),
            location=loc,
            detonation_result=rng.choice([3, 3, 4, 1, 5, 0]),
            burst_descriptor=BurstDescriptor((2, 9, 225, 1, 0, 0, 0), 1000, 0, rng.choice([1, 8])),
        )
        dets.append(encode_pdu(pdu, other if i % 37 == 0 else h))
    out = [b"".join(dets[i : i + rng.randint(1, 14)]) for i in range(0, n, 9)]
    with_params = Detonation(
        firing_entity_id=(1, 12, 1),
        location=frame.point_to_ecef((50.0, 50.0, 0.0)),
        variable_parameters=(VariableParameter(0, b"\x00" * 15),),
    )
    es = EntityState(entity_id=(1, 12, 100))
    out[3:3] = [encode_pdu(RequestId(), h)]
    out[6:6] = [b"\x06\x01\x03garbage", encode_pdu(with_params, h)]
    out[10:10] = [encode_pdu(es, h) + dets[0], b""]
    return out


def _manager(tmp: Path, name: str) -> tuple[TerrainManager, HeightField]:
    ground = HeightField(np.zeros((21, 21), np.float32), 0.0, 0.0, 20.0)
    tm = TerrainManager(
        ManagerConfig(1, 1, point_objects=True),
        wall=lambda: 1.7e9,
        recorder=Recorder(tmp / f"{name}.db"),
        ground=ground,
    )
    rng = random.Random(1)
    for _ in range(12):  # buildings for the impacts, overlapping
        tm.create_modify(
            (1, 1), object_type=4, location=(rng.uniform(0, 400), rng.uniform(0, 400), 0.0),
            length=(-60.0, 60.0), width=(-40.0, 40.0),
        )  # fmt: skip
    tm.datagrams_to_send(0.0)
    return tm, ground


def _run(tm: TerrainManager, datagrams: list[bytes], per_round: int, batch: bool) -> list[bytes]:
    """Receive rounds of ``per_round`` datagrams, each followed by what is sent."""
    out: list[bytes] = []
    for k in range(0, len(datagrams), per_round):
        chunk = [(d, PEER) for d in datagrams[k : k + per_round]]
        if batch:
            tm.receive_datagrams(chunk, 0.0)
        else:
            for d, a in chunk:
                tm.receive_datagram(d, a, 0.0)
        out += [d for d, _ in tm.datagrams_to_send(0.0)]
    return out


def _events(tm: TerrainManager) -> list[object]:
    return list(tm.events)


@pytest.mark.parametrize("rounds", [1, 8, 50, 1000])
def test_a_round_in_batch_does_what_the_datagrams_do_one_by_one(
    tmp_path: Path, rounds: int
) -> None:
    one, ground_one = _manager(tmp_path, "one")
    many, ground_many = _manager(tmp_path, "many")
    datagrams = _datagrams(one.frame, 400, seed=4)
    sent_one = _run(one, datagrams, rounds, batch=False)
    sent_many = _run(many, datagrams, rounds, batch=True)
    assert one.craters > 50  # craters on craters, impacts and the rest really happened
    assert one.stats.drops["outside_extent"] and one.stats.drops["bad_location"]
    assert one.stats.drops["other_exercise"] and one.stats.drops["decode_error"]
    assert sent_many == sent_one  # the same bytes, bundled the same way, in the same order
    assert many.matrix.digest() == one.matrix.digest()
    assert ground_many.digest() == ground_one.digest()
    assert many.stats.to_json() == one.stats.to_json()
    assert _events(many) == _events(one)
    assert one.recorder is not None and many.recorder is not None
    one.recorder.close()
    many.recorder.close()

    def table(name: str, what: str) -> list[tuple[object, ...]]:
        with sqlite3.connect(tmp_path / f"{name}.db") as db:
            return db.execute(what).fetchall()

    for what in ("SELECT * FROM records ORDER BY 1, 2, 3", "SELECT * FROM hosts ORDER BY 1, 2",
                 "SELECT direction, peer, data FROM pdu_log ORDER BY id"):  # fmt: skip
        assert table("many", what) == table("one", what)


def test_the_round_is_committed_before_any_of_its_datagrams_is_released(tmp_path: Path) -> None:
    tm, _ = _manager(tmp_path, "tm")
    assert tm.recorder is not None
    commits = tm.recorder.commits
    tm.receive_datagrams([(d, PEER) for d in _datagrams(tm.frame, 60, seed=2)], 0.0)
    assert tm.recorder.pending
    out = tm.datagrams_to_send(0.0)
    assert out and not tm.recorder.pending
    assert tm.recorder.commits == commits + 1  # one transaction for the whole round


def _scan(records: list[Record], x: float, y: float) -> Record | None:
    best = None
    for r in records:
        if r.deleted or r.object_type == 1:
            continue
        if holds(r, x, y) and (best is None or r.seq > best.seq):
            best = r
    return best


def test_the_footprint_index_finds_what_a_scan_of_every_record_finds() -> None:
    rng = random.Random(8)
    index = FootprintIndex()
    current: dict[tuple[tuple[int, int], int], Record] = {}
    for seq in range(1, 600):
        oid = rng.randint(1, 120)
        half = rng.choice([2.0, 30.0, 700.0])  # small, large, and over MAX_CELLS cells
        rec = Record(
            (1, 1 + oid % 3), seq, oid, object_type=rng.choice([1, 4, 4, 5]),
            location=(rng.uniform(-500, 500), rng.uniform(-500, 500), 0.0),
            length=(-half, rng.uniform(0, half)), width=(-rng.uniform(0, half), half),
            appearance=rng.choice([0, 1, 1, 2]),
        )  # fmt: skip
        current[(rec.owner, oid)] = rec
        index.update(rec)
    records = list(current.values())
    assert len(index) == sum(1 for r in records if not r.deleted and r.object_type != 1)
    for _ in range(2000):
        x, y = rng.uniform(-800, 800), rng.uniform(-800, 800)
        assert index.object_at(x, y) == _scan(records, x, y)
    assert index.object_at(float("nan"), 0.0) is None


def test_reply_object_pages_encoded_in_batch_are_the_object_encoders_bytes() -> None:
    from dynfx.dis import ReplyObject, RequestObject, SequenceRecord
    from dynfx.terrain.wire import overlapping_pages, to_create_modify

    tm = TerrainManager(ManagerConfig(1, 1), wall=lambda: 1.7e9)
    rng = random.Random(3)
    for i in range(300):
        tm.create_modify(
            (1, 10), location=(rng.uniform(0, 1e4), rng.uniform(0, 1e4), 0.0),
            orientation=(0.1 * i, 0.0, -0.2), height=(-1.5, 0.25), length=(-3.0, 3.0),
            width=(-2.0, 2.0), appearance=i % 7,
        )  # fmt: skip
        if i % 50 == 0:
            tm.delete((1, 10), rng.randint(1, i + 1))
    tm.datagrams_to_send(0.0)
    req = RequestObject(SequenceRecord(1, 10, 40), SequenceRecord(1, 10, 290))
    tm.receive_datagram(encode_pdu(req, Header()), PEER, 0.0)
    sent = [d for d, dest in tm.datagrams_to_send(0.0) if dest == PEER]
    got = tm.reply_chain(req)
    assert got is not None
    pages = overlapping_pages(got[1], tm.records_per_page)
    header = Header(timestamp=tm.header().timestamp)
    want = [
        encode_pdu(ReplyObject(tuple(to_create_modify(r) for r in page)), header) for page in pages
    ]
    assert len(sent) == len(want) > 10
    assert sent == want

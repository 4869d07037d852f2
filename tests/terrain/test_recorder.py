"""The recorder: written before sent, restart with the same state and sequence numbers."""

from __future__ import annotations

import io
import sqlite3
from pathlib import Path

import dpkt
import pytest

from dynfx.dis import CreateModify, decode_datagram
from dynfx.errors import UserError
from dynfx.terrain.manager import ManagerConfig, TerrainManager
from dynfx.terrain.recorder import Recorder, export_pcap, read_matrix

TM = (1, 1)


def wall() -> float:
    """A fixed wall clock: the DIS timestamps do not matter here."""
    return 0.0


def _tm(db: Path) -> TerrainManager:
    return TerrainManager(ManagerConfig(*TM), wall=wall, recorder=Recorder(db))


def test_each_change_is_committed_before_its_pdu_is_released(tmp_path: Path) -> None:
    db = tmp_path / "t.db"
    tm = _tm(db)
    tm.create_modify((1, 10), location=(1.0, 2.0, 0.0))
    reader = sqlite3.connect(db)
    assert reader.execute("SELECT count(*) FROM records").fetchone()[0] == 0  # not yet committed
    out = tm.datagrams_to_send(0.0)
    assert len(out) == 1  # ... and not yet sent either
    assert reader.execute("SELECT count(*) FROM records").fetchone()[0] == 1
    reader.close()


def test_restart_resumes_the_same_matrix_sequence_numbers_and_object_ids(tmp_path: Path) -> None:
    db = tmp_path / "t.db"
    tm = _tm(db)
    for i in range(30):
        tm.create_modify((1, 10 + i % 3), location=(float(i), 0.0, 0.0))
    tm.delete((1, 10), 2)
    tm.create_modify((1, 11), object_id=3, appearance=6)
    tm.datagrams_to_send(0.0)
    before = tm.matrix.to_json()
    heads = dict(tm.matrix.heads())
    tm.recorder.close()  # type: ignore[union-attr]
    again = _tm(db)
    assert again.matrix.to_json() == before
    rec = again.create_modify((1, 10), location=(99.0, 0.0, 0.0))
    assert rec is not None
    assert rec.seq == heads[(1, 10)] + 1  # continues, never reuses
    assert rec.object_id == 11  # IDs 1..10 were handed out to (1, 10) before the restart
    assert read_matrix(db).to_json() == before  # not committed yet (nothing was sent)...
    again.datagrams_to_send(0.0)
    assert read_matrix(db).to_json() == again.matrix.to_json()  # ... now


def test_dump_reads_while_the_terrain_manager_holds_the_database(tmp_path: Path) -> None:
    db = tmp_path / "t.db"
    tm = _tm(db)
    tm.create_modify((1, 10), location=(1.0, 2.0, 0.0))
    tm.datagrams_to_send(0.0)
    assert read_matrix(db).to_json() == tm.matrix.to_json()
    tm.recorder.close()  # type: ignore[union-attr]


def test_a_second_terrain_manager_on_the_same_database_is_a_user_error(tmp_path: Path) -> None:
    db = tmp_path / "t.db"
    first = Recorder(db)
    with pytest.raises(UserError, match="locked"):
        Recorder(db)
    first.close()
    Recorder(db).close()


def test_a_corrupt_database_is_a_user_error_and_is_left_untouched(tmp_path: Path) -> None:
    db = tmp_path / "bad.db"
    junk = b"this is not sqlite" * 100
    db.write_bytes(junk)
    with pytest.raises(UserError, match="--db .*bad.db"):
        Recorder(db)
    assert db.read_bytes() == junk
    with pytest.raises(UserError):
        read_matrix(db)
    with pytest.raises(UserError, match="no such file"):
        read_matrix(tmp_path / "missing.db")


def test_pdu_log_exports_as_pcap_with_the_sent_pdus(tmp_path: Path) -> None:
    db = tmp_path / "t.db"
    tm = _tm(db)
    for i in range(5):
        tm.create_modify((1, 10), location=(float(i), 0.0, 0.0))
        tm.datagrams_to_send(0.0)
    tm.recorder.close()  # type: ignore[union-attr]
    buf = io.BytesIO()
    assert export_pcap(db, buf) == 5
    buf.seek(0)
    seqs = []
    for _ts, frame in dpkt.pcap.Reader(buf):
        udp = dpkt.ethernet.Ethernet(frame).data.data
        assert udp.sport == 3000
        for it in decode_datagram(bytes(udp.data)):
            assert isinstance(it.pdu, CreateModify)  # type: ignore[union-attr]
            seqs.append(it.pdu.sequence.number)  # type: ignore[union-attr]
    assert seqs == [1, 2, 3, 4, 5]


def test_one_round_is_one_commit_through_flush_recorder(tmp_path: Path) -> None:
    from dynfx.dis import Detonation, Header, encode_pdu
    from dynfx.terrain.recorder import read_log

    db = tmp_path / "t.db"
    tm = _tm(db)
    rec = tm.recorder
    assert rec is not None
    for i in range(5):
        tm.create_modify((1, 10), location=(float(i), 0.0, 0.0))
    assert rec.commits == 0
    out = tm.datagrams_to_send(0.0)
    assert rec.commits == 1 and read_matrix(db).to_json() == tm.matrix.to_json()
    tm.datagrams_to_send(0.0)
    assert rec.commits == 1  # nothing new: no empty transaction
    dets = [
        encode_pdu(
            Detonation(firing_entity_id=(1, 11, 1), location=tm.frame.point_to_ecef((x, x, 0.0))),
            Header(),
        )
        for x in (100.0, 200.0, 300.0)
    ]
    for d in dets:
        tm.receive_datagram(d, ("127.0.0.11", 3000), 1.0)
    tm.flush_recorder()  # the step itself: committed before anything is released
    assert rec.commits == 2 and len(read_matrix(db).hosts[(1, 11)].by_object) == 3
    out += tm.datagrams_to_send(1.0)  # taken again: nothing is logged twice
    assert rec.commits == 2
    log = list(read_log(db))
    assert [p.direction for p in log] == ["out"] * 1 + ["in"] * 3 + ["out"]
    assert [p.data for p in log if p.direction == "in"] == dets
    assert [p.data for p in log if p.direction == "out"] == [d for d, _ in out]

"""pcap/pcapng reading: any port, link types, damage reported precisely."""

from __future__ import annotations

import io
import struct

import dpkt

from dynfx.dis import Deletion, SequenceRecord, decode_datagram, encode_pdu
from dynfx.dis.pcap import frame_for, read_capture, write_pcap

PDU = encode_pdu(Deletion(SequenceRecord(1, 2, 3), 4, (1.0, 2.0, 3.0)))


def udp_frame(payload: bytes, sport: int, dport: int) -> bytes:
    udp = dpkt.udp.UDP(sport=sport, dport=dport, data=payload)
    udp.ulen = len(udp)
    ip = dpkt.ip.IP(src=b"\x7f\0\0\2", dst=b"\x7f\0\0\3", p=17, data=udp)
    ip.len = len(ip)
    return bytes(dpkt.ethernet.Ethernet(src=b"\1" * 6, dst=b"\2" * 6, type=0x0800, data=ip))


def test_pcapng_any_port_and_non_udp_frames_skipped() -> None:
    buf = io.BytesIO()
    w = dpkt.pcapng.Writer(buf)
    w.writepkt(udp_frame(PDU, 40000, 3001), ts=10.5)
    arp = bytes(dpkt.ethernet.Ethernet(type=0x0806, data=b"\0" * 28))
    w.writepkt(arp, ts=11.0)
    w.writepkt(udp_frame(PDU + PDU, 5, 62040), ts=12.0)
    cap = read_capture(buf.getvalue())
    assert cap.problems == [] and cap.frames == 3 and cap.skipped == 1
    assert [d.payload for d in cap.datagrams] == [PDU, PDU + PDU]
    assert cap.datagrams[0].src == ("127.0.0.2", 40000) and cap.datagrams[1].dst == (
        "127.0.0.3",
        62040,
    )
    assert abs(cap.datagrams[0].time - 10.5) < 1e-6 and cap.datagrams[1].frame == 3
    assert len(decode_datagram(cap.datagrams[1].payload)) == 2


def test_truncated_pcapng_keeps_what_came_before() -> None:
    buf = io.BytesIO()
    w = dpkt.pcapng.Writer(buf)
    w.writepkt(udp_frame(PDU, 3000, 3000), ts=1.0)
    w.writepkt(udp_frame(PDU, 3000, 3000), ts=2.0)
    data = buf.getvalue()[:-20]
    cap = read_capture(data)
    assert [d.payload for d in cap.datagrams] == [PDU]
    assert cap.problems and "frame 2" in cap.problems[0]


def test_truncated_pcap_record_header_and_body() -> None:
    buf = io.BytesIO()
    write_pcap(buf, [(1.0, PDU), (2.0, PDU)])
    full = buf.getvalue()
    for cut, text in (
        (len(full) - 5, "frame 2 needs"),
        (24 + 16 + len(frame_for(PDU)) + 7, "record header has 7 of 16"),
    ):
        cap = read_capture(full[:cut])
        assert [d.payload for d in cap.datagrams] == [PDU] and text in cap.problems[0]
    cap = read_capture(full[:20])
    assert cap.datagrams == [] and "global header" in cap.problems[0]


def test_big_endian_nanosecond_pcap_and_raw_ip_link() -> None:
    ip = frame_for(PDU)[14:]
    head = struct.pack(">IHHiIII", 0xA1B23C4D, 2, 4, 0, 0, 65535, 101)
    rec = struct.pack(">IIII", 5, 250_000_000, len(ip), len(ip))
    cap = read_capture(head + rec + ip)
    assert cap.problems == [] and cap.datagrams[0].payload == PDU
    assert abs(cap.datagrams[0].time - 5.25) < 1e-9


def test_ethernet_padding_is_trimmed_by_udp_length() -> None:
    short = PDU[:0] + b"\x06\x01\xe7\x00" + bytes(8)  # a 12-byte payload, padded to 60-byte frame
    frame = frame_for(short) + bytes(60 - len(frame_for(short)))
    buf = io.BytesIO()
    buf.write(struct.pack("<IHHiIII", 0xA1B2C3D4, 2, 4, 0, 0, 65535, 1))
    buf.write(struct.pack("<IIII", 0, 0, len(frame), len(frame)) + frame)
    cap = read_capture(buf.getvalue())
    assert cap.datagrams[0].payload == short

"""The exercise report: ``report.json`` (every figure) and ``report.html`` (the same, for people).

The report is built from plain data the orchestrator collected — host summaries, the captured
datagrams and the battlefield view's frame statistics — so it can be tested without running anything.
Plots are drawn with matplotlib (imported lazily, Agg backend).
"""

from __future__ import annotations

import html
import json
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dynfx.sansio import Addr

#: Ethernet II framing around one UDP/IPv4 datagram as it occupies the wire: 8 preamble + SFD,
#: 14 MAC header, 20 IPv4, 8 UDP, 4 FCS, 12 inter-frame gap. The thesis measured utilisation of a
#: 10 Mbit/s Ethernet; counting the whole slot a frame takes is what that utilisation means.
WIRE_OVERHEAD_BYTES = 8 + 14 + 20 + 8 + 4 + 12
#: An Ethernet frame carries at least 46 bytes of IP packet; shorter ones are padded.
MIN_IP_PACKET = 46


@dataclass(frozen=True)
class Datagram:
    """One captured datagram: wall time (s since the exercise start), source, destination, payload."""

    t: float
    src: Addr
    dst: Addr
    payload: bytes


def wire_bytes(payload_len: int) -> int:
    """Bytes one UDP datagram of ``payload_len`` occupies on an Ethernet wire (framing and gap)."""
    ip_packet = max(payload_len + 28, MIN_IP_PACKET)
    return ip_packet - 28 + WIRE_OVERHEAD_BYTES


def traffic_summary(
    datagrams: Sequence[Datagram], duration_s: float, pdu_names: Iterable[Sequence[str]]
) -> dict[str, Any]:
    """PDUs by type, bytes on the wire and their share of 10 Mbit/s and 1 Gbit/s Ethernet.

    ``pdu_names`` gives, for each datagram, the names of the PDUs it carried (bundles carry several).
    """
    by_type: Counter[str] = Counter()
    per_second: dict[int, Counter[str]] = {}
    for d, names in zip(datagrams, pdu_names, strict=True):
        by_type.update(names)
        per_second.setdefault(int(d.t), Counter()).update(names)
    payload = sum(len(d.payload) for d in datagrams)
    wire = sum(wire_bytes(len(d.payload)) for d in datagrams)
    duration = max(duration_s, 1e-9)
    bps = wire * 8 / duration
    seconds = range(int(duration) + 1)
    return {
        "datagrams": len(datagrams),
        "pdus": sum(by_type.values()),
        "pdus_by_type": dict(sorted(by_type.items())),
        "bytes_udp_payload": payload,
        "bytes_on_wire": wire,
        "wire_overhead_bytes_per_datagram": WIRE_OVERHEAD_BYTES,
        "duration_s": duration_s,
        "mean_bits_per_s": bps,
        "share_10mbit_percent": 100.0 * bps / 10e6,
        "share_1gbit_percent": 100.0 * bps / 1e9,
        "pdu_rate": {
            "second": list(seconds),
            "by_type": {
                name: [per_second.get(s, Counter()).get(name, 0) for s in seconds]
                for name in sorted(by_type)
            },
        },
    }


def plot_frame_times(frames: Sequence[Mapping[str, Any]], path: Path) -> Path | None:
    """Frame time over the run, with the network/simulate/sync/draw split stacked (network: the
    view host's traffic, and the explosions it starts and steps), and the processor time each
    frame took (every thread of the view's process) where the frames have it: a frame far
    above its processor time waited for a core."""
    if not frames:
        return None
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 3.2), dpi=100)
    x = [f.get("wall_s", f["frame"]) for f in frames]
    ax.plot(x, [f["frame_ms"] for f in frames], lw=1.2, color="black", label="frame")
    bottom = [0.0] * len(frames)
    phases = (("network", "#dd8452"), ("simulate", "#4c72b0"), ("sync", "#55a868"),
              ("draw", "#c44e52"))  # fmt: skip
    for phase, colour in phases:
        values = [f.get(f"{phase}_ms", 0.0) for f in frames]
        top = [b + v for b, v in zip(bottom, values, strict=True)]
        ax.fill_between(x, bottom, top, step="mid", alpha=0.35, color=colour, label=phase)
        bottom = top
    if all("cpu_ms" in f for f in frames):
        cpu = [f["cpu_ms"] for f in frames]
        ax.plot(x, cpu, lw=0.8, color="#937860", ls=":", label="processor time")
    shots = [(xi, f["frame_ms"]) for xi, f in zip(x, frames, strict=True) if f.get("screenshot")]
    if shots:
        ax.scatter(
            *zip(*shots, strict=True),
            marker="v",
            color="#8172b2",
            zorder=3,
            label="screenshot saved",
        )
    ax.axhline(100.0, color="grey", ls="--", lw=0.8)
    ax.text(x[0], 102.0, "10 frames/s (the thesis's real-time floor)", fontsize=7, color="grey")
    ax.set_xlabel("exercise time (s)" if "wall_s" in frames[0] else "frame")
    ax.set_ylabel("ms per frame")
    ax.set_title("Battlefield view: frame time")
    ax.legend(fontsize=7, ncol=4, loc="upper right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_pdu_rate(traffic: Mapping[str, Any], path: Path) -> Path | None:
    """PDUs per second over the run, one line per PDU type."""
    rate = traffic.get("pdu_rate", {})
    if not rate.get("by_type"):
        return None
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 3.2), dpi=100)
    for name, counts in rate["by_type"].items():
        ax.plot(rate["second"], counts, lw=1.2, label=name, drawstyle="steps-mid")
    ax.set_xlabel("exercise time (s)")
    ax.set_ylabel("PDUs per second")
    ax.set_title("DIS traffic by PDU type")
    ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_report(doc: dict[str, Any], out: Path) -> tuple[Path, Path]:
    """Write ``report.json`` and ``report.html`` (and plots) into ``out``; returns both paths."""
    out.mkdir(parents=True, exist_ok=True)
    plots: dict[str, str] = {}
    frames = doc.get("frames", {}).get("samples", [])
    if p := plot_frame_times(frames, out / "frame_time.png"):
        plots["frame_time"] = p.name
    if p := plot_pdu_rate(doc.get("traffic", {}), out / "pdu_rate.png"):
        plots["pdu_rate"] = p.name
    doc = {**doc, "plots": plots}
    json_path = out / "report.json"
    json_path.write_text(json.dumps(doc, indent=2, default=str))
    html_path = out / "report.html"
    html_path.write_text(render_html(doc))
    return json_path, html_path


def _table(rows: Iterable[Sequence[Any]], head: Sequence[str]) -> str:
    h = "".join(f"<th>{html.escape(str(c))}</th>" for c in head)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(_fmt(c))}</td>" for c in row) + "</tr>" for row in rows
    )
    return f"<table><tr>{h}</tr>{body}</table>"


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return "yes" if v else "NO"
    if isinstance(v, float):
        return f"{v:,.3f}" if abs(v) < 100 else f"{v:,.1f}"
    if isinstance(v, int):
        return f"{v:,}"
    return str(v)


def render_html(doc: Mapping[str, Any]) -> str:
    """The report page: verdicts first, then traffic, reconciliation, frame rate, pictures."""
    ex = doc.get("exercise", {})
    verdict = doc.get("verdict", {})
    traffic = doc.get("traffic", {})
    late = doc.get("late_joiner", {})
    frames = doc.get("frames", {}).get("summary", {})
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>dynfx exercise report</title>",
        "<style>body{font-family:sans-serif;max-width:1000px;margin:2em auto;color:#222}"
        "table{border-collapse:collapse;margin:.5em 0 1.5em}td,th{border:1px solid #bbb;"
        "padding:3px 8px;text-align:right}th{background:#eee}td:first-child{text-align:left}"
        ".ok{color:#070}.bad{color:#b00;font-weight:bold}img{max-width:100%;border:1px solid #999}"
        "figure{display:inline-block;width:48%;margin:.5%}figcaption{font-size:.9em}</style>",
        "</head><body><h1>dynfx exercise report</h1>",
        _table(sorted((k, v) for k, v in ex.items()), ("setting", "value")),
        "<h2>Verdict</h2>",
        _table(
            [(k, v) for k, v in verdict.items()],
            ("check", "result"),
        ),
        "<h2>Hosts</h2>",
        _table(
            [
                (
                    h.get("name"),
                    h.get("address"),
                    h.get("late", False),
                    h.get("objects", ""),
                    h.get("terrain_digest", "")[:16],
                    (h.get("heightfield_digest") or "")[:16],
                    h.get("explosions", ""),
                    h.get("pdus_sent", ""),
                    h.get("pdus_received", ""),
                )
                for h in doc.get("hosts", [])
            ],
            (
                "host",
                "address",
                "late",
                "objects",
                "terrain digest",
                "ground digest",
                "explosions",
                "PDUs out",
                "PDUs in",
            ),
        ),
        "<h2>Traffic</h2>",
        _table(
            [
                ("datagrams", traffic.get("datagrams", 0)),
                ("PDUs", traffic.get("pdus", 0)),
                ("UDP payload bytes", traffic.get("bytes_udp_payload", 0)),
                ("bytes on the wire", traffic.get("bytes_on_wire", 0)),
                ("share of 10 Mbit/s Ethernet (%)", traffic.get("share_10mbit_percent", 0.0)),
                ("share of 1 Gbit/s Ethernet (%)", traffic.get("share_1gbit_percent", 0.0)),
            ],
            ("", "value"),
        ),
        _table(sorted(traffic.get("pdus_by_type", {}).items()), ("PDU type", "count")),
        "<h2>Late joiner</h2>",
        _table(sorted(late.items()), ("", "value")),
        "<h2>Frame rate (battlefield view)</h2>",
        _table(sorted(frames.items()), ("", "value")),
    ]
    plots = doc.get("plots", {})
    for name in ("frame_time", "pdu_rate"):
        if name in plots:
            parts.append(f"<p><img src='{html.escape(plots[name])}' alt='{name}'></p>")
    shots = doc.get("screenshots", {})
    if shots:
        parts.append("<h2>Screenshots</h2>")
        for caption, file in shots.items():
            parts.append(
                f"<figure><img src='{html.escape(file)}' alt='{html.escape(caption)}'>"
                f"<figcaption>{html.escape(caption)}</figcaption></figure>"
            )
    parts.append("</body></html>")
    return "\n".join(parts)

"""SimNet, Hub and via with tiny fake engines: delivery, broadcast, faults, timers, hooks."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from dynfx.netsim.faults import FaultSpec
from dynfx.netsim.simnet import Hub, SimNet, via
from dynfx.sansio import Addr, Outgoing

A: Addr = ("10.0.0.1", 3000)
B: Addr = ("10.0.0.2", 3000)
C: Addr = ("10.0.0.3", 3000)
H: Addr = ("10.0.0.100", 4000)


class Node:
    """A minimal sans-IO engine: records what it receives and when its timers fire; sends what it
    is told to, and (optionally) answers each datagram or timer through a callback."""

    def __init__(self, timers: list[float] | None = None) -> None:
        self.inbox: list[tuple[bytes, Addr, float]] = []
        self.outbox: list[Outgoing] = []
        self.timers = sorted(timers or [])
        self.fired: list[float] = []
        self.on_receive: Callable[[bytes, Addr, float], None] | None = None
        self.on_timer: Callable[[float], None] | None = None

    def send(self, data: bytes, dest: Addr | None = None) -> None:
        self.outbox.append((data, dest))

    def receive_datagram(self, data: bytes, addr: Addr, now: float) -> None:
        self.inbox.append((data, addr, now))
        if self.on_receive is not None:
            self.on_receive(data, addr, now)

    def datagrams_to_send(self, now: float) -> list[Outgoing]:
        out, self.outbox = self.outbox, []
        return out

    def next_timer(self) -> float | None:
        return self.timers[0] if self.timers else None

    def handle_timer(self, now: float) -> None:
        while self.timers and self.timers[0] <= now:
            self.timers.pop(0)
            self.fired.append(now)
            if self.on_timer is not None:
                self.on_timer(now)


class Stuck(Node):
    """A timer that is always due and never moves on."""

    def next_timer(self) -> float | None:
        return 0.1

    def handle_timer(self, now: float) -> None:
        pass


def _net(*addrs: Addr, **kw: object) -> tuple[SimNet, dict[Addr, Node]]:
    net = SimNet(**kw)  # type: ignore[arg-type]
    nodes = {a: Node() for a in addrs}
    for a, n in nodes.items():
        net.add(a, n)
    return net, nodes


def test_a_datagram_arrives_after_the_latency_and_an_answer_comes_back() -> None:
    net, n = _net(A, B, latency=0.25)
    n[B].on_receive = lambda data, src, now: n[B].send(b"pong:" + data, src)
    n[A].send(b"ping", B)
    net.run(2.0)
    assert n[B].inbox == [(b"ping", A, 0.25)]
    assert n[A].inbox == [(b"pong:ping", B, 0.5)]
    assert net.now == 2.0


def test_nothing_arrives_before_the_latency_has_passed() -> None:
    net, n = _net(A, B, latency=0.25)
    n[A].send(b"x", B)
    net.run(0.2)
    assert n[B].inbox == [] and net.now == 0.2
    net.run_for(0.05)
    assert n[B].inbox == [(b"x", A, 0.25)]


def test_a_broadcast_reaches_every_other_node() -> None:
    net, n = _net(A, B, C)
    n[A].send(b"all", None)
    net.run(1.0)
    assert [src for _, src, _ in n[B].inbox] == [A]
    assert [src for _, src, _ in n[C].inbox] == [A]
    assert n[A].inbox == []


def test_a_down_node_neither_sends_nor_receives_nor_runs_timers() -> None:
    net, n = _net(A, B, C)
    n[C].timers = [0.5]
    n[C].send(b"from c", None)
    net.down.add(C)
    n[A].send(b"from a", None)
    net.run(1.0)
    assert [d for d, _, _ in n[B].inbox] == [b"from a"]
    assert n[C].inbox == [] and n[C].fired == []
    assert n[C].outbox == [(b"from c", None)]  # never taken from it
    # back up: its timer fires (late, at once) and what it held is sent
    net.down.discard(C)
    net.run(2.0)
    assert n[C].fired == [1.0]
    assert [(d, src) for d, src, _ in n[A].inbox] == [(b"from c", C)]


def test_what_arrives_while_a_node_is_down_is_lost() -> None:
    net, n = _net(A, B, latency=0.01)
    n[A].send(b"in flight", B)
    net.run(0.005)  # sent, not yet arrived
    net.down.add(B)
    net.run(0.02)
    net.down.discard(B)
    net.run(1.0)
    assert n[B].inbox == [] and net.delivered == 0
    n[A].send(b"after", B)
    net.run(2.0)
    assert n[B].inbox == [(b"after", A, 1.01)]


def test_a_removed_node_gets_nothing() -> None:
    net, n = _net(A, B, C)
    net.remove(C)
    n[A].send(b"all", None)
    n[A].send(b"to c", C)
    net.run(1.0)
    assert len(n[B].inbox) == 1 and n[C].inbox == []


def test_a_link_has_its_own_faults_in_its_own_direction() -> None:
    net, n = _net(A, B, C, latency=0.001)
    net.set_link(A, B, FaultSpec(loss=1.0))
    net.set_link(A, C, FaultSpec(delay=0.5))
    n[A].send(b"all", None)
    n[B].send(b"b to a", A)
    net.run(1.0)
    assert n[B].inbox == []
    assert n[C].inbox == [(b"all", A, 0.5 + 0.001)]  # its delay, then the latency
    assert n[A].inbox == [(b"b to a", B, 0.001)]  # B -> A keeps the (clean) default


def test_a_duplicating_link_delivers_twice() -> None:
    net, n = _net(A, B)
    net.set_link(A, B, FaultSpec(duplicate=1.0))
    n[A].send(b"twice", B)
    net.run(1.0)
    assert [d for d, _, _ in n[B].inbox] == [b"twice", b"twice"]
    assert net.delivered == 2 and net.wire_datagrams == 1


def test_timers_fire_at_their_exact_fake_time() -> None:
    net, n = _net(A, B)
    n[A].timers = [0.125, 0.5, 3.75]
    n[A].on_timer = lambda now: n[A].send(f"{now}".encode(), B)
    net.run(1.0)
    assert n[A].fired == [0.125, 0.5]
    assert [(d, t) for d, _, t in n[B].inbox] == [(b"0.125", 0.126), (b"0.5", 0.501)]
    net.run(10.0)
    assert n[A].fired == [0.125, 0.5, 3.75]


def test_run_raises_on_a_timer_that_never_advances() -> None:
    net = SimNet()
    net.add(A, Stuck())
    with pytest.raises(RuntimeError, match="never advances"):
        net.run(1.0)


def test_wire_and_delivery_counters() -> None:
    net, n = _net(A, B, C)
    n[A].send(b"abc", B)
    n[A].send(b"hello", None)
    net.run(1.0)
    assert net.wire_datagrams == 2
    assert net.wire_bytes == 8  # a broadcast is on the wire once
    assert net.delivered == 3
    net.set_link(B, A, FaultSpec(loss=1.0))
    n[B].send(b"lost", A)
    net.run(2.0)
    assert (net.wire_datagrams, net.wire_bytes, net.delivered) == (3, 12, 3)


def test_tap_sees_each_delivery() -> None:
    net, n = _net(A, B, C, latency=0.5)
    seen: list[tuple[float, Addr, Addr, bytes]] = []
    net.tap = lambda now, src, dst, data: seen.append((now, src, dst, data))
    n[A].send(b"x", None)
    net.set_link(B, C, FaultSpec(loss=1.0))
    n[B].send(b"lost", C)
    net.run(1.0)
    assert sorted(seen) == [(0.5, A, B, b"x"), (0.5, A, C, b"x")]


def test_send_tap_sees_each_datagram_once_as_sent() -> None:
    net, n = _net(A, B, C)
    sent: list[tuple[float, Addr, Addr | None, bytes]] = []
    net.send_tap = lambda now, src, dst, data: sent.append((now, src, dst, data))
    net.set_link(A, B, FaultSpec(loss=1.0))
    n[A].send(b"all", None)
    n[B].timers = [0.25]
    n[B].on_timer = lambda now: n[B].send(b"b", A)
    net.run(1.0)
    assert sent == [(0.0, A, None, b"all"), (0.25, B, A, b"b")]


def test_drop_loses_the_chosen_datagrams_per_destination() -> None:
    asked: list[tuple[float, Addr, Addr, bytes]] = []

    def drop(now: float, src: Addr, dst: Addr, data: bytes) -> bool:
        asked.append((now, src, dst, data))
        return dst == B and data == b"all"

    net, n = _net(A, B, C, drop=drop)
    n[A].send(b"all", None)
    n[A].send(b"to b", B)
    net.run(1.0)
    assert sorted(asked) == [(0.0, A, B, b"all"), (0.0, A, B, b"to b"), (0.0, A, C, b"all")]
    assert [d for d, _, _ in n[B].inbox] == [b"to b"]
    assert [d for d, _, _ in n[C].inbox] == [b"all"]
    assert net.dropped == 1 and net.delivered == 2
    assert net.wire_datagrams == 2  # it was sent; the link lost it


def test_drop_can_be_set_later_and_cleared() -> None:
    net, n = _net(A, B)
    net.drop = lambda now, src, dst, data: True
    n[A].send(b"1", B)
    net.run(1.0)
    net.drop = None
    n[A].send(b"2", B)
    net.run(2.0)
    assert [d for d, _, _ in n[B].inbox] == [b"2"] and net.dropped == 1


def _log(drop: bool | None) -> tuple[list[tuple[float, Addr, Addr, bytes]], SimNet]:
    faults = FaultSpec(loss=0.3, duplicate=0.2, reorder=0.3, jitter=0.01, seed=11)
    net, n = _net(A, B, C, faults=faults)
    if drop is not None:
        net.drop = lambda now, src, dst, data: drop
    log: list[tuple[float, Addr, Addr, bytes]] = []
    net.tap = lambda now, src, dst, data: log.append((now, src, dst, data))
    for addr, node in n.items():
        node.timers = [i * 0.01 for i in range(1, 60)]
        node.on_timer = lambda now, node=node, addr=addr: node.send(f"{addr[0]}@{now}".encode())
    net.run(2.0)
    return log, net


def test_a_drop_that_keeps_everything_changes_nothing_and_a_dropped_datagram_draws_no_rng() -> None:
    plain, _ = _log(None)
    kept, _ = _log(False)
    assert plain and kept == plain  # same deliveries, same times, same order: same RNG draws
    dropped, net = _log(True)
    assert dropped == [] and net.dropped == net.wire_datagrams * 2
    assert net.default.passed == net.default.lost == 0  # the faults never saw one


def test_a_seeded_faulty_network_replays_exactly() -> None:
    first, _ = _log(None)
    again, _ = _log(None)
    assert first == again
    assert len(first) != 2 * 3 * 59  # and the faults did something


def test_a_hub_forwards_what_one_member_sends_to_every_other_member() -> None:
    net = SimNet(latency=0.25)
    net.add(H, Hub([A, B, C], FaultSpec()))
    n = {a: Node() for a in (A, B, C)}
    for a, node in n.items():
        net.add(a, via(node, H))
    n[A].send(b"all", None)
    n[B].send(b"meant for c", C)  # via sends everything to the hub
    net.run(2.0)
    assert n[A].inbox == [(b"meant for c", H, 0.5)]
    assert n[B].inbox == [(b"all", H, 0.5)]
    assert sorted(d for d, _, _ in n[C].inbox) == [b"all", b"meant for c"]
    assert net.wire_datagrams == 2 + 4  # two to the hub, each forwarded to two members


def test_a_hub_applies_its_faults_to_each_copy() -> None:
    net = SimNet(latency=0.25)
    net.add(H, Hub([A, B, C], FaultSpec(duplicate=1.0, delay=1.0)))
    n = {a: Node() for a in (A, B, C)}
    for a, node in n.items():
        net.add(a, via(node, H))
    n[A].send(b"x", None)
    net.run(5.0)
    for other in (B, C):
        assert n[other].inbox == [(b"x", H, 1.5), (b"x", H, 1.5)]  # 0.25 + 1.0 held + 0.25
    assert n[A].inbox == []


def test_via_passes_timers_and_receives_through() -> None:
    net = SimNet()
    net.add(H, Hub([A, B], FaultSpec()))
    a, b = Node(timers=[0.75]), Node()
    a.on_timer = lambda now: a.send(b"tick", B)
    net.add(A, via(a, H))
    net.add(B, via(b, H))
    net.run(1.0)
    assert a.fired == [0.75]
    assert [(d, src) for d, src, _ in b.inbox] == [(b"tick", H)]
    assert b.inbox[0][2] == pytest.approx(0.752)


def test_inbound_faults_act_on_everything_one_node_receives_and_count_it() -> None:
    net, n = _net(A, B, C)
    inj = net.set_inbound(B, FaultSpec(loss=1.0))
    n[A].send(b"all", None)
    n[C].send(b"c to b", B)
    n[B].send(b"b to a", A)
    net.run(1.0)
    assert n[B].inbox == [] and inj.lost == 2
    assert [d for d, _, _ in n[C].inbox] == [b"all"] and [d for d, _, _ in n[A].inbox] == [
        b"b to a"
    ]
    # a link's own faults come first
    net.set_link(A, B, FaultSpec())
    n[A].send(b"again", B)
    net.run(2.0)
    assert [d for d, _, _ in n[B].inbox] == [b"again"]


def test_a_crashed_node_takes_what_it_had_on_the_wire_and_what_was_coming_to_it() -> None:
    net, n = _net(A, B, C, latency=0.01)
    n[A].send(b"from a", None)
    n[B].send(b"to a", A)
    net.run(0.005)  # sent, not yet arrived
    net.crash(A)
    net.run(1.0)
    assert n[B].inbox == [] and n[C].inbox == [], "what A had sent never arrives"
    assert n[A].inbox == [], "nor what was on its way to A"
    assert A not in net.nodes
    net.add(A, fresh := Node())  # restarted on the same address
    n[B].send(b"hello again", A)
    net.run(2.0)
    assert [d for d, _, _ in fresh.inbox] == [b"hello again"]

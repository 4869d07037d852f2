"""Every host's ground holds the same craters: a terrain manager and players, each with its own
copy of one synthetic elevation grid, on the in-memory network (dynfx.netsim.simnet)."""

from __future__ import annotations

import random

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from dynfx.dis import Detonation, Header, encode_pdu
from dynfx.netsim.faults import FaultSpec
from dynfx.netsim.simnet import SimNet
from dynfx.sansio import Addr, Outgoing
from dynfx.terrain.craters import crater_key, crater_shape
from dynfx.terrain.events import Reset
from dynfx.terrain.frame import Frame
from dynfx.terrain.heightfield import HeightField
from dynfx.terrain.manager import ManagerConfig, TerrainManager
from dynfx.terrain.matrix import HostMatrix, Record, tombstone
from dynfx.terrain.player import Player, PlayerConfig

TM_ADDR = ("127.0.0.1", 3000)
TM = (1, 1)
GUN_ADDR = ("127.0.0.50", 3000)
SHOOTER = (1, 50)
BOX = (0.0, 0.0, 6000.0, 6000.0)  # the DEM: smaller than the 10 km world, so shots can miss it


def dem() -> HeightField:
    """A synthetic DEM: hills 40 .. 160 m on 50 m cells, and noise, over 6 km x 6 km."""
    rng = np.random.default_rng(42)
    g = np.arange(121) * 50.0
    z = 100.0 + 50.0 * np.sin(g[None, :] / 700.0) * np.cos(g[:, None] / 900.0)
    return HeightField(z + rng.uniform(-2.0, 2.0, z.shape), 0.0, 0.0, 50.0)


class Gun:
    """A bare sans-IO node that broadcasts the Detonation PDUs it is told to (a shooter host)."""

    def __init__(self, frame: Frame) -> None:
        self.frame = frame
        self.out: list[Outgoing] = []
        self.event = 0

    def fire_at(self, x: float, y: float, result: int = 3) -> None:
        self.event += 1
        det = Detonation(
            firing_entity_id=(*SHOOTER, 1),
            munition_id=(*SHOOTER, 1 + self.event),
            event_id=(*SHOOTER, self.event),
            location=self.frame.point_to_ecef((x, y, 0.0)),
            detonation_result=result,
        )
        self.out.append((encode_pdu(det, Header()), None))

    def receive_datagram(self, data: bytes, addr: Addr, now: float) -> None:
        pass

    def datagrams_to_send(self, now: float) -> list[Outgoing]:
        out, self.out = self.out, []
        return out

    def next_timer(self) -> float | None:
        return None

    def handle_timer(self, now: float) -> None:
        pass


def setup(net: SimNet, **tm_kw: object) -> tuple[TerrainManager, Gun]:
    tm = TerrainManager(ManagerConfig(*TM, **tm_kw), wall=lambda: net.now, ground=dem())  # type: ignore[arg-type]
    net.add(TM_ADDR, tm)
    gun = Gun(tm.frame)
    net.add(GUN_ADDR, gun)  # type: ignore[arg-type]
    return tm, gun


def player(net: SimNet, host: int, **kw: object) -> Player:
    cfg = PlayerConfig(1, host, TM, reconcile_interval=5.0, seed=host, **kw)  # type: ignore[arg-type]
    return net.add((f"127.0.0.{host}", 3000), Player(cfg, wall=lambda: net.now, ground=dem()))  # type: ignore[return-value]


def same_ground(tm: TerrainManager, *ps: Player) -> bool:
    d = tm.ground_digest()
    return d is not None and all(p.ground_digest() == d for p in ps)


def shell(gun: Gun, net: SimNet, points: list[tuple[float, float]]) -> None:
    for x, y in points:
        gun.fire_at(x, y)
        net.run_for(0.05)


def targets(seed: int, n: int) -> list[tuple[float, float]]:
    rng = random.Random(seed)
    out = [(rng.uniform(100, 5900), rng.uniform(100, 5900)) for _ in range(n)]
    # at the edges and a corner (not on them: the ECEF round trip moves a point by ~1e-9 m)
    return out + [(0.001, 3000.0), (5999.999, 5999.999), (5999.0, 12.0)]


def test_craters_of_detonations_deform_every_hosts_ground_alike() -> None:
    net = SimNet()
    tm, gun = setup(net)
    early = player(net, 10)
    net.run(1.0)
    pristine = tm.ground_digest()
    assert early.ground_digest() == pristine
    pts = targets(1, 12)
    shell(gun, net, pts)
    net.run_for(1.0)
    assert tm.craters == len(pts)
    assert tm.ground is not None and early.ground is not None
    assert len(tm.ground.craters) == len(pts) and tm.ground_digest() != pristine
    assert early.matrix.digest() == tm.matrix.digest()
    assert same_ground(tm, early)
    # every crater sits at its detonation, at the ground's height there
    for (x, y), rec in zip(pts, sorted(tm.matrix.visible(), key=lambda r: r.seq), strict=True):
        assert abs(rec.location[0] - x) < 1e-6 and abs(rec.location[1] - y) < 1e-6
        assert rec.location[2] == float(dem().height([rec.location[0]], [rec.location[1]])[0])
        assert tm.ground.craters[crater_key(rec.owner, rec.object_id)] == crater_shape(rec)
        # the player's ground there: a crater depth below the DEM (within the fine grid's
        # interpolation of the bowl, A fine^2 / 2 for its curvature A = 11 d / (8 r^2))
        cx, cy = rec.location[0], rec.location[1]
        drop = float(dem().height([cx], [cy])[0] - early.ground.height([cx], [cy])[0])
        d, r = -rec.height[0], rec.length[1]
        assert d - 11 * d / (8 * r * r) * early.ground.fine**2 / 2 - 1e-3 <= drop <= d + 1e-3

    late = player(net, 20)  # joins after the craters: catches up by Request ID / Reply Object
    assert late.ground_digest() == pristine
    net.run_for(2.0)
    assert late.stats.pdus_out["request_object"] >= 1
    assert same_ground(tm, early, late)
    cratered = tm.ground_digest()

    victim = max(tm.matrix.visible(), key=lambda r: r.seq)
    assert tm.delete(victim.owner, victim.object_id) is not None
    net.run_for(1.0)
    assert same_ground(tm, early, late)
    assert tm.ground_digest() != cratered
    assert crater_key(victim.owner, victim.object_id) not in tm.ground.craters
    # the same as a fresh copy of the DEM rebuilt from the matrix, and as never having had it
    fresh = dem()
    fresh.rebuild(tm.matrix.records())
    assert fresh.digest() == tm.ground_digest()
    alone = dem()
    for r in tm.matrix.visible():
        alone.set_crater(crater_key(r.owner, r.object_id), crater_shape(r))
    assert alone.digest() == tm.ground_digest()


def test_a_detonation_outside_the_ground_is_dropped_and_makes_no_crater() -> None:
    net = SimNet()
    tm, gun = setup(net)
    p = player(net, 10)
    net.run(1.0)
    pristine = tm.ground_digest()
    shell(gun, net, [(8000.0, 3000.0), (3000.0, -0.5), (-1e5, -1e5), (6000.001, 10.0)])
    net.run_for(1.0)
    assert tm.stats.drops["outside_extent"] == 4
    assert tm.craters == 0 and len(tm.matrix) == 0
    assert tm.ground_digest() == pristine and p.ground_digest() == pristine
    shell(gun, net, [(5999.999, 10.0)])  # on the edge: inside
    net.run_for(1.0)
    assert tm.craters == 1 and tm.stats.drops["outside_extent"] == 4
    assert same_ground(tm, p) and tm.ground_digest() != pristine


def test_a_host_reset_takes_its_craters_off_the_ground() -> None:
    net = SimNet()
    tm, gun = setup(net)
    p = player(net, 10)
    net.run(1.0)
    pristine = p.ground_digest()
    shell(gun, net, targets(2, 5))
    net.run_for(1.0)
    assert same_ground(tm, p) and p.ground_digest() != pristine
    assert p.ground is not None and len(p.ground.craters) == 8
    p._reset(SHOOTER, 0)  # the player lost track of the shooter's changes: it starts afresh
    assert p.ground_digest() == pristine and not p.ground.craters
    net.run_for(6.0)  # the next Reply ID shows the holes; Request Object brings them back
    assert same_ground(tm, p)


def test_a_restarted_terrain_manager_makes_players_drop_the_old_craters() -> None:
    """The whole path: the terrain manager restarts without its recorder, far behind the
    player's head for the shooter; its Reply ID makes the player reset that host."""
    net = SimNet()
    tm, gun = setup(net)
    p = player(net, 10)
    net.run(1.0)
    shell(gun, net, targets(3, 4))
    owner = SHOOTER
    for i in range(1100):  # buildings of the shooter's: its head far beyond STALE_BEHIND
        tm.create_modify(owner, object_type=3, location=(10.0 + i, 20.0, 0.0))
    net.run_for(3.0)
    assert same_ground(tm, p) and p.ground is not None and len(p.ground.craters) == 7
    net.remove(TM_ADDR)
    tm2, gun = setup(net)  # a new terrain manager, same address, nothing recorded
    shell(gun, net, [(3000.0, 3000.0)])  # its first change regarding the shooter: number 1
    assert tm2.craters == 1
    net.run_for(12.0)
    assert Reset(SHOOTER) in p.events
    assert p.matrix.digest() == tm2.matrix.digest()
    assert same_ground(tm2, p) and len(p.ground.craters) == 1


def test_drop_host_tells_the_ground_of_every_record() -> None:
    hf = dem()
    pristine = hf.digest()
    m = HostMatrix()
    m.set_watch(hf.follow)
    recs = [
        Record((1, 10), 1, 1, 1, location=(1000.0, 1000.0, 0.0), height=(-2.0, 0.0),
               length=(-8.0, 8.0), width=(-8.0, 8.0)),
        Record((1, 10), 2, 2, 1, location=(1010.0, 1000.0, 0.0), height=(-1.0, 0.0),
               length=(-5.0, 5.0), width=(-5.0, 5.0)),
        Record((1, 11), 1, 1, 1, location=(3000.0, 1000.0, 0.0), height=(-1.0, 0.0),
               length=(-5.0, 5.0), width=(-5.0, 5.0)),
    ]  # fmt: skip
    for r in recs:
        m.apply(r)
    only_11 = dem()
    only_11.set_crater((1, 11, 1), crater_shape(recs[2]))
    m.drop_host((1, 10))
    assert hf.digest() == only_11.digest()
    m.drop_host((1, 11))
    assert hf.digest() == pristine


def _changes(seed: int, n: int) -> list[Record]:
    """Create, modify and delete craters of two owners, with their sequence numbers."""
    rng = random.Random(seed)
    heads = {(1, 10): 0, (1, 11): 0}
    live: dict[tuple[int, int], set[int]] = {k: set() for k in heads}
    out = []
    for _ in range(n):
        owner = rng.choice(list(heads))
        heads[owner] += 1
        seq = heads[owner]
        if live[owner] and rng.random() < 0.25:
            oid = rng.choice(sorted(live[owner]))
            live[owner].discard(oid)
            out.append(tombstone(owner, seq, oid, (0.0, 0.0, 0.0)))
            continue
        oid = rng.choice(sorted(live[owner])) if live[owner] and rng.random() < 0.3 else seq
        live[owner].add(oid)
        r = rng.uniform(1.0, 15.0)
        out.append(Record(owner, seq, oid, 1, location=(rng.uniform(0, 400), rng.uniform(0, 400), 0.0),
                          height=(-rng.uniform(0.2, 3.0), 0.0), length=(-r, r), width=(-r, r)))  # fmt: skip
    return out


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 40), data=st.data())
def test_any_arrival_order_of_the_same_changes_gives_the_same_ground(
    seed: int, n: int, data: st.DataObject
) -> None:
    changes = _changes(seed, n)
    order = data.draw(st.permutations(changes))
    dups = data.draw(st.lists(st.sampled_from(changes), max_size=n))
    ref_m, got_m = HostMatrix(), HostMatrix()
    ref, got = dem(), dem()
    ref_m.set_watch(ref.follow)
    got_m.set_watch(got.follow)
    for r in changes:
        ref_m.apply(r)
    for r in list(order) + dups:
        got_m.apply(r)
    assert got_m.digest() == ref_m.digest()
    assert got.digest() == ref.digest()
    rebuilt = dem()
    rebuilt.rebuild(ref_m.records())
    assert rebuilt.digest() == ref.digest()


def test_players_ground_converges_under_loss_duplication_and_reordering() -> None:
    net = SimNet()
    tm, gun = setup(net)
    ps = [player(net, h) for h in (10, 11)]
    for n, p in enumerate(ps):  # faults between the terrain manager and the players, both ways
        addr = (f"127.0.0.{p.host}", 3000)
        for link in ((TM_ADDR, addr), (addr, TM_ADDR)):
            spec = FaultSpec(loss=0.3, duplicate=0.1, reorder=0.3, jitter=0.01, seed=5 + n)
            net.set_link(*link, spec)
    net.run(1.0)
    rng = random.Random(9)
    for x, y in targets(4, 20):
        gun.fire_at(x, y)
        net.run_for(rng.uniform(0.0, 0.5))
        if rng.random() < 0.25:
            victim = rng.choice(list(tm.matrix.visible()))
            tm.delete(victim.owner, victim.object_id)
    net.run_for(60.0)
    assert tm.craters == 23
    assert tm.ground is not None and 10 <= len(tm.ground.craters) < 23
    assert all(p.stats.pdus_out["request_object"] >= 1 for p in ps)  # losses were repaired
    assert all(p.matrix.digest() == tm.matrix.digest() for p in ps)
    assert same_ground(tm, *ps)


def test_a_second_detonation_on_a_crater_makes_a_second_crater() -> None:
    net = SimNet()
    tm, gun = setup(net)
    p = player(net, 10)
    net.run(1.0)
    shell(gun, net, [(3000.0, 3000.0), (3000.5, 3000.0)])
    net.run_for(1.0)
    assert tm.craters == 2 and same_ground(tm, p)

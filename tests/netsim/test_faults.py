"""FaultSpec validation and the seeded FaultInjector's schedules."""

from __future__ import annotations

from typing import Any

import pytest

from dynfx.netsim.faults import FaultInjector, FaultSpec

PROBABILITIES = ("loss", "duplicate", "reorder")
DELAYS = ("delay", "jitter", "reorder_delay")


def spec(field: str, value: float) -> FaultSpec:
    kw: dict[str, Any] = {field: value}
    return FaultSpec(**kw)


@pytest.mark.parametrize("field", PROBABILITIES)
@pytest.mark.parametrize("value", [-0.01, 1.01, -1.0, 2.0])
def test_a_probability_outside_0_to_1_raises_naming_the_field(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=rf"FaultSpec\.{field}\b"):
        spec(field, value)


@pytest.mark.parametrize("field", PROBABILITIES)
@pytest.mark.parametrize("value", [0.0, 0.5, 1.0])
def test_probabilities_0_to_1_inclusive_are_accepted(field: str, value: float) -> None:
    assert getattr(spec(field, value), field) == value


@pytest.mark.parametrize("field", DELAYS)
def test_a_negative_delay_raises_naming_the_field(field: str) -> None:
    with pytest.raises(ValueError, match=rf"FaultSpec\.{field}\b"):
        spec(field, -0.001)


@pytest.mark.parametrize("field", DELAYS)
def test_zero_delays_are_accepted(field: str) -> None:
    assert getattr(spec(field, 0.0), field) == 0.0


def test_clean_means_no_fault_at_all() -> None:
    assert FaultSpec().clean
    # neither the seed nor the hold-back of a reorder that never happens is a fault
    assert FaultSpec(seed=99, reorder_delay=1.0).clean
    for field in ("loss", "duplicate", "reorder", "delay", "jitter"):
        assert not spec(field, 0.1).clean, field


def test_a_clean_injector_passes_everything_at_once() -> None:
    inj = FaultInjector(FaultSpec())
    assert [inj.schedule(t) for t in (0.0, 1.5, 2.25)] == [[0.0], [1.5], [2.25]]
    assert (inj.passed, inj.lost, inj.duplicated, inj.reordered) == (3, 0, 0, 0)


def _schedules(spec: FaultSpec, n: int = 500) -> list[list[float]]:
    inj = FaultInjector(spec)
    return [inj.schedule(i * 0.01) for i in range(n)]


def test_the_same_seed_gives_the_same_schedule() -> None:
    spec = FaultSpec(loss=0.2, duplicate=0.2, reorder=0.3, delay=0.01, jitter=0.005, seed=42)
    assert _schedules(spec) == _schedules(spec)
    other = FaultSpec(loss=0.2, duplicate=0.2, reorder=0.3, delay=0.01, jitter=0.005, seed=43)
    assert _schedules(spec) != _schedules(other)


def test_the_loss_fraction_is_close_to_the_spec() -> None:
    n = 20_000
    for loss in (0.05, 0.3, 0.7):
        inj = FaultInjector(FaultSpec(loss=loss, seed=1234))
        lost = sum(not inj.schedule(0.0) for _ in range(n))
        assert lost == inj.lost
        # the binomial standard deviation is at most 0.0035 here: 0.02 is over 5 of them, and the
        # seed is fixed, so this cannot flake
        assert abs(lost / n - loss) < 0.02, (loss, lost / n)


def test_total_loss_and_no_loss() -> None:
    always = FaultInjector(FaultSpec(loss=1.0, seed=3))
    assert all(always.schedule(0.0) == [] for _ in range(100))
    assert always.lost == 100 and always.passed == 0
    never = FaultInjector(FaultSpec(loss=0.0, seed=3))
    assert all(len(never.schedule(0.0)) == 1 for _ in range(100))


def test_duplication_gives_two_departure_times() -> None:
    inj = FaultInjector(FaultSpec(duplicate=1.0, delay=0.25, seed=5))
    assert inj.schedule(1.0) == [1.25, 1.25]
    assert inj.duplicated == 1 and inj.passed == 1


def test_delay_and_jitter_bound_the_departure() -> None:
    inj = FaultInjector(FaultSpec(delay=0.1, jitter=0.05, seed=6))
    times = [t for _ in range(1000) for t in inj.schedule(2.0)]
    assert len(times) == 1000
    assert all(2.1 <= t <= 2.15 for t in times)
    assert len(set(times)) > 900  # jitter really varies


def test_reorder_holds_a_datagram_back_by_half_to_one_and_a_half_reorder_delays() -> None:
    inj = FaultInjector(FaultSpec(reorder=1.0, delay=0.01, reorder_delay=0.2, seed=7))
    for _ in range(500):
        (t,) = inj.schedule(0.0)
        assert 0.01 + 0.1 <= t <= 0.01 + 0.3
    assert inj.reordered == 500
    # a datagram held back leaves after one that arrived later and was not
    some = FaultInjector(FaultSpec(reorder=0.5, reorder_delay=0.2, seed=8))
    out = [t for i in range(200) for t in some.schedule(i * 0.001)]
    assert out != sorted(out)


def test_the_counters_add_up() -> None:
    n = 5000
    inj = FaultInjector(FaultSpec(loss=0.2, duplicate=0.15, reorder=0.25, seed=2024))
    copies = held = 0
    for _ in range(n):
        times = inj.schedule(0.0)
        copies += len(times)
        held += sum(t > 0.0 for t in times)  # no delay or jitter: only a reorder makes t > now
    assert inj.lost + inj.passed == n
    assert copies == inj.passed + inj.duplicated
    assert held == inj.reordered
    assert 0 < inj.duplicated < inj.passed and 0 < inj.reordered < copies and inj.lost > 0

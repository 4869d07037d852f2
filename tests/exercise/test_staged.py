"""The staged exercise (dynfx.exercise.staged): its cues play once, at their times, through the
same engines a running exercise uses."""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("panda3d")

from dynfx.dis.enums import ObjectType  # noqa: E402
from dynfx.exercise.staged import TARGET_AT, StagedExercise  # noqa: E402
from dynfx.exercise.targets import write_target_model  # noqa: E402
from dynfx.terrain.missile import plan_flight  # noqa: E402
from dynfx.viewer.models import load_explodable  # noqa: E402


@pytest.fixture(scope="module")
def model(tmp_path_factory: pytest.TempPathFactory) -> str:
    return str(write_target_model(tmp_path_factory.mktemp("model") / "target.egg"))


def run(stage: StagedExercise, until: float) -> None:
    while stage.elapsed() < until - 1e-9:
        assert stage.tick()


def test_cues_play_once_at_their_times(model: str, tmp_path: Path) -> None:
    burst = (4985.0, 5040.0, 0.0)
    stage = (
        StagedExercise(model, load_explodable(model), 0.05, tmp_path)
        .hit(0.5, (1, 60, 7), (5000.0, 5000.0, 1.2))
        .burst(1.0, (1, 60, 8), burst, crater_radius=3.0, crater_depth=1.0)
    )
    blasts, matrix = stage.host.blasts, stage.host.engine.matrix
    run(stage, 0.45)
    assert not blasts.explosions and not blasts.bursts and len(matrix) == 0
    run(stage, 0.5)
    (ex,) = blasts.explosions.values()
    assert ex.target.position == TARGET_AT and ex.started == pytest.approx(0.5)
    run(stage, 1.0)
    (b,) = blasts.bursts.values()
    assert np.allclose(b.location, burst, atol=1e-3)  # the ECEF round trip on the wire
    (rec,) = list(matrix.records())
    assert rec.object_type == ObjectType.CRATER and rec.width == (-3.0, 3.0)
    assert rec.height == (-1.0, 0.0)
    started = ex.state.centres.copy()
    run(stage, 3.0)
    assert len(blasts.explosions) == 1 and len(blasts.bursts) == 1 and len(matrix) == 1
    assert not np.array_equal(started, blasts.explosions[(1, 100, 1)].state.centres)


def test_a_missile_flies_then_is_gone(model: str, tmp_path: Path) -> None:
    flight = plan_flight(
        random.Random(3),
        (4700.0, 4900.0, 0.0),
        0.2,
        5,
        9,
        speed=150.0,
        target=(5300.0, 5020.0, 0.0),
    )
    stage = StagedExercise(model, load_explodable(model), 0.1, tmp_path).fly(flight)
    entities = stage.host.engine.entities.entities
    run(stage, 0.1)
    assert not entities
    run(stage, 0.5)
    assert (1, 60, 5) in entities
    run(stage, flight.lands + 0.2)
    assert (1, 60, 5) not in entities

"""The damage table: what a detonation does to the terrain, looked up by munition.

The thesis hard-coded one default crater for every ground impact (V.B.2). dynfx reads the
Detonation PDU's burst descriptor instead: munition entity type and warhead pick a rule from one
JSON table (``damage.json`` beside this module; users add rules with ``--damage FILE``, which are
tried first). A ground impact or ground-proximate detonation makes a crater whose diameter and
depth scale with the cube root of the burst quantity; an entity impact on a destructible static
object changes its appearance (intact -> damaged -> flaming -> destroyed ...).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from dynfx.dis.enums import DetonationResult, Material
from dynfx.errors import UserError

EntityType = tuple[int, int, int, int, int, int, int]

#: detonation results that make a crater at the detonation's location
CRATER_RESULTS = frozenset(
    {DetonationResult.GROUND_IMPACT, DetonationResult.GROUND_PROXIMATE_DETONATION}
)
#: detonation results that damage the standing object at the detonation's location
IMPACT_RESULTS = frozenset(
    {
        DetonationResult.ENTITY_IMPACT,
        DetonationResult.ENTITY_PROXIMATE_DETONATION,
        DetonationResult.DETONATION,
        DetonationResult.ENVIRONMENT_OBJECT_IMPACT,
        DetonationResult.ENVIRONMENT_OBJECT_PROXIMATE_DETONATION,
    }
)


@dataclass(frozen=True, slots=True)
class Crater:
    rule: str
    diameter_m: float
    depth_m: float
    material: int


@dataclass(frozen=True, slots=True)
class _CraterRule:
    name: str
    munition: tuple[int | None, ...]
    warhead: int | None
    diameter_m: float
    depth_m: float
    material: int


@dataclass(frozen=True, slots=True)
class _ImpactRule:
    name: str
    object_type: int | None
    warhead: int | None
    before: frozenset[int]
    after: int


def _pattern(text: Any, where: str) -> tuple[int | None, ...]:
    if text == "*":
        return (None,) * 7
    if not isinstance(text, str):
        raise UserError(
            f"{where}: munition must be a string such as '2.9.225.1.*.*.*', got {text!r}"
        )
    parts = text.split(".")
    if len(parts) != 7:
        raise UserError(f"{where}: munition {text!r} must have 7 dot-separated fields or be '*'")
    try:
        return tuple(None if p == "*" else int(p) for p in parts)
    except ValueError:
        raise UserError(
            f"{where}: munition {text!r} has a field that is neither a number nor '*'"
        ) from None


def _opt_int(v: Any, where: str) -> int | None:
    if v == "*":
        return None
    if isinstance(v, int) and not isinstance(v, bool):
        return v
    raise UserError(f"{where}: expected a whole number or '*', got {v!r}")


def _int(v: Any, where: str) -> int:
    if isinstance(v, int) and not isinstance(v, bool):
        return v
    raise UserError(f"{where}: expected a whole number, got {v!r}")


def _rules(data: dict[str, Any], key: str, source: str) -> list[Any]:
    rules = data.get(key, [])
    if not isinstance(rules, list):
        raise UserError(f"{source}: {key!r} must be a list of rules, got {rules!r}")
    return rules


def _num(v: Any, where: str) -> float:
    if isinstance(v, int | float) and not isinstance(v, bool) and v >= 0:
        return float(v)
    raise UserError(f"{where}: expected a non-negative number, got {v!r}")


class DamageTable:
    """Crater and impact rules, first match wins."""

    def __init__(self, craters: Sequence[_CraterRule], impacts: Sequence[_ImpactRule]) -> None:
        self.craters = list(craters)
        self.impacts = list(impacts)
        self._cache: dict[tuple[Any, ...], Crater | None] = {}

    @classmethod
    def from_json(cls, data: Any, source: str = "damage table") -> DamageTable:
        if not isinstance(data, dict):
            raise UserError(f"{source}: expected a JSON object with 'craters' and 'impacts'")
        craters: list[_CraterRule] = []
        for i, r in enumerate(_rules(data, "craters", source)):
            where = f"{source}: craters[{i}]"
            if not isinstance(r, dict):
                raise UserError(f"{where}: expected an object")
            craters.append(
                _CraterRule(
                    str(r.get("name", f"rule {i}")),
                    _pattern(r.get("munition", "*"), where),
                    _opt_int(r.get("warhead", "*"), where + ".warhead"),
                    _num(r.get("diameter_m"), where + ".diameter_m"),
                    _num(r.get("depth_m"), where + ".depth_m"),
                    int(_opt_int(r.get("material", Material.SOIL), where + ".material") or 0),
                )
            )
        impacts: list[_ImpactRule] = []
        for i, r in enumerate(_rules(data, "impacts", source)):
            where = f"{source}: impacts[{i}]"
            if not isinstance(r, dict):
                raise UserError(f"{where}: expected an object")
            before = r.get("from", [])
            if not isinstance(before, list) or not all(
                isinstance(b, int) and not isinstance(b, bool) for b in before
            ):
                raise UserError(f"{where}.from: expected a list of appearance numbers")
            impacts.append(
                _ImpactRule(
                    str(r.get("name", f"rule {i}")),
                    _opt_int(r.get("object_type", "*"), where + ".object_type"),
                    _opt_int(r.get("warhead", "*"), where + ".warhead"),
                    frozenset(before),
                    _int(r.get("to"), where + ".to"),
                )
            )
        return cls(craters, impacts)

    @classmethod
    def default(cls) -> DamageTable:
        text = resources.files("dynfx.terrain").joinpath("damage.json").read_text()
        return cls.from_json(json.loads(text), "dynfx/terrain/damage.json")

    @classmethod
    def load(cls, path: Path) -> DamageTable:
        """The user's rules from ``path`` first, then the built-in table."""
        try:
            data = json.loads(path.read_text())
        except OSError as exc:
            raise UserError(f"--damage {path}: cannot read ({exc.strerror})") from None
        except UnicodeDecodeError:
            raise UserError(f"--damage {path}: not a text file") from None
        except json.JSONDecodeError as exc:
            raise UserError(f"--damage {path}: not JSON (line {exc.lineno}: {exc.msg})") from None
        user = cls.from_json(data, str(path))
        base = cls.default()
        return cls(user.craters + base.craters, user.impacts + base.impacts)

    def crater(self, munition: Sequence[int], warhead: int, quantity: int) -> Crater | None:
        key = (tuple(munition), warhead, quantity)
        if key in self._cache:
            return self._cache[key]
        c = self._crater(munition, warhead, quantity)
        if len(self._cache) < 4096:
            self._cache[key] = c
        return c

    def _crater(self, munition: Sequence[int], warhead: int, quantity: int) -> Crater | None:
        for r in self.craters:
            if r.warhead is not None and r.warhead != warhead:
                continue
            if all(p is None or p == m for p, m in zip(r.munition, munition, strict=False)):
                scale = max(1, quantity) ** (1.0 / 3.0)
                return Crater(r.name, r.diameter_m * scale, r.depth_m * scale, r.material)
        return None

    def impact(self, object_type: int, appearance: int, warhead: int) -> int | None:
        """The appearance an entity impact leaves, or None when the object is unchanged."""
        for r in self.impacts:
            if r.object_type is not None and r.object_type != object_type:
                continue
            if r.warhead is not None and r.warhead != warhead:
                continue
            if appearance in r.before:
                return r.after
        return None

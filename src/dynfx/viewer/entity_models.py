"""The stealth viewer's model mapping: which model draws an entity, chosen by its DIS entity type.

A mapping file (JSON or TOML) holds ``models``, a table from an entity type pattern to a model
name, and optionally ``default``, the model of a type no pattern matches. A pattern is the seven
fields kind.domain.country.category.subcategory.specific.extra, each a number or ``*``; fields left
off the end are ``*`` (``1.2.*.20`` is every attack helicopter). The most specific matching pattern
wins (most fields given, the earlier field breaking ties); a user's file is searched before the
defaults of ``entity_models.json`` beside this module, so it overrides them. A model is one of
:data:`SHAPES`, dynfx's own simple shapes. No Panda3D here: the mapping is plain data.
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dynfx.errors import UserError

EntityType = tuple[int, int, int, int, int, int, int]
Pattern = tuple[int | None, ...]  # seven fields, None for '*'

DEFAULTS = Path(__file__).with_name("entity_models.json")
#: the models the viewer draws itself (docs/view.md)
SHAPES = frozenset({"box", "land-vehicle", "aircraft", "helicopter", "ship", "person", "munition"})
_FIELDS = 7
_LIMITS = (255, 255, 65535, 255, 255, 255, 255)  # the entity type record's field sizes


def parse_pattern(text: str) -> Pattern:
    """A pattern's seven fields (``None`` for ``*``); ValueError says what is wrong."""
    parts = text.strip().split(".")
    if not text.strip() or len(parts) > _FIELDS:
        raise ValueError(f"pattern {text!r}: expected 1 to 7 dot-separated fields")
    out: list[int | None] = []
    for part, limit in zip(parts, _LIMITS, strict=False):
        if part == "*":
            out.append(None)
        elif part.isdigit() and int(part) <= limit:
            out.append(int(part))
        else:
            raise ValueError(f"pattern {text!r}: field {part!r} is not * or a number 0..{limit}")
    return tuple(out + [None] * (_FIELDS - len(out)))


def _specificity(p: Pattern) -> tuple[int, ...]:
    return (sum(f is not None for f in p), *(f is not None for f in p))


def _matches(p: Pattern, t: EntityType) -> bool:
    return all(f is None or f == v for f, v in zip(p, t, strict=True))


@dataclass(frozen=True, slots=True)
class Rules:
    """One file's patterns, most specific first, and its default model (or None)."""

    rules: tuple[tuple[Pattern, str], ...]
    default: str | None = None

    def find(self, entity_type: EntityType) -> str | None:
        for p, model in self.rules:
            if _matches(p, entity_type):
                return model
        return None


def rules_from_doc(doc: Any, where: str) -> Rules:
    """The rules of a parsed mapping document; a mistake is a UserError naming ``where``."""
    if not isinstance(doc, dict) or not isinstance(doc.get("models", {}), dict):
        raise UserError(f"{where}: expected a table with 'models' (pattern -> model name)")
    unknown = set(doc) - {"models", "default", "_comment"}
    if unknown:
        raise UserError(f"{where}: unknown key {sorted(unknown)[0]!r} (expected models, default)")
    rules: list[tuple[Pattern, str]] = []
    for text, model in doc.get("models", {}).items():
        try:
            pattern = parse_pattern(text)
        except ValueError as exc:
            raise UserError(f"{where}: {exc}") from None
        rules.append((pattern, _model(model, f"{where}: pattern {text!r}")))
    default = doc.get("default")
    if default is not None:
        default = _model(default, f"{where}: default")
    rules.sort(key=lambda r: _specificity(r[0]), reverse=True)
    return Rules(tuple(rules), default)


def _model(name: Any, where: str) -> str:
    if not isinstance(name, str) or name not in SHAPES:
        raise UserError(f"{where}: model {name!r} is not one of {', '.join(sorted(SHAPES))}")
    return name


def load_rules(path: Path) -> Rules:
    """A mapping file's rules: ``.toml`` as TOML, anything else as JSON; one UserError line for a
    file that is missing, does not parse, or holds a bad pattern or model."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"--models {path}: cannot read it ({exc})") from None
    try:
        doc = tomllib.loads(text) if path.suffix.lower() == ".toml" else json.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UserError(
            f"--models {path}: not valid {'TOML' if path.suffix.lower() == '.toml' else 'JSON'}: "
            f"{first}"
        ) from None
    return rules_from_doc(doc, f"--models {path}")


@dataclass
class ModelMapping:
    """The user's rules (if any) over the defaults; each type is looked up once, and the types
    only a default model fits are counted in ``unknown``."""

    user: Rules | None = None
    defaults: Rules = field(default_factory=lambda: load_rules(DEFAULTS))
    unknown: set[EntityType] = field(default_factory=set)
    _chosen: dict[EntityType, str] = field(default_factory=dict, repr=False)

    @classmethod
    def from_file(cls, path: Path | None) -> ModelMapping:
        return cls(load_rules(path) if path is not None else None)

    def model_for(self, entity_type: EntityType) -> str:
        """The model of an entity type; a type no pattern knows gets the default (counted)."""
        model = self._chosen.get(entity_type)
        if model is None:
            model = self._chosen[entity_type] = self._choose(entity_type)
        return model

    def _choose(self, entity_type: EntityType) -> str:
        for rules in (self.user, self.defaults):
            if rules is not None and (model := rules.find(entity_type)) is not None:
                return model
        self.unknown.add(entity_type)
        user_default = self.user.default if self.user is not None else None
        return user_default or self.defaults.default or "box"

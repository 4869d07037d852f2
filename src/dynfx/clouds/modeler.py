"""The Cloud Modeler's logic (thesis IV.B.5 and appendix A), independent of any renderer.

Keys are pressed one after another; :class:`KeySequencer` walks the table :data:`SEQUENCES` and
:class:`Modeler` applies a completed sequence to its :class:`~dynfx.clouds.cloudfile.CloudDesign`,
keeps an undo stack and writes the cloud file. The viewer only forwards keys and draws the design.

Appendix A's sequences (``r a +`` raises the red ambient component by 0.1 ...) are kept exactly; the
stratus-layer controls, which the appendix does not list, live under the ``x`` prefix, and undo is
``backspace`` (or ``control-z``). The natural-cloud presets (:mod:`dynfx.clouds.presets`) are
``p 1`` … ``p 4``; ``p +`` / ``p -`` show the next / previous cloud of the same kind (its seed).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from dynfx.clouds import atmosphere as atm
from dynfx.clouds import presets
from dynfx.clouds.cloudfile import MAX_SEED, CloudDesign, save
from dynfx.clouds.distributions import DepthRefused, Distribution
from dynfx.clouds.puff import QUADRANT_NAMES

FKEYS = [f"f{i}" for i in range(1, 11)]
PUFF_COUNTS = (1, 2, 3, 30, 40, 50, 75, 100, 150, 200)  # c + f1..f10
SCALES = (10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 75.0, 100.0, 150.0, 200.0)  # s + f1..f10
DEPTH_KEYS = {"f1": 1, "f3": 3, "f5": 5, "f10": 10}
ROW_KEYS = {str(d): (d if d else 10) for d in range(10)}  # u + 1..9, 0 = 10 rows
CHANNELS = {"r": 0, "g": 1, "b": 2}
SIGNS = {"+": 0.1, "-": -0.1}
LAYER_STEP_M = 50.0
THICKNESS_STEP_M = 100.0
ZONE_STEP_M = 50.0
UNDO_KEYS = ("backspace", "control-z")
UNDO_DEPTH = 100

PRESET_KEYS = {str(i + 1): name for i, name in enumerate(presets.NAMES)}  # p + 1..4

Action = Callable[[CloudDesign, "Modeler"], "CloudDesign | str | None"]


class NotNatural(ValueError):
    """A natural cloud's control asked of one of the thesis's distributions (shown on screen)."""


def _preset(name: str) -> Action:
    # the preset's cloud, material and light; the stratus layer and visibility stay as they are
    return lambda d, m: replace(presets.preset(name), atmosphere=d.atmosphere)


def _variant(step: int) -> Action:
    def act(d: CloudDesign, m: Modeler) -> CloudDesign:
        if not d.is_natural:
            raise NotNatural(
                "the thesis's distributions have no variants (p 1 ... p 4 loads a natural cloud)"
            )
        return replace(d, seed=(d.seed + step) % (MAX_SEED + 1))

    return act


def _material(what: str, ch: int, delta: float) -> Action:
    return lambda d, m: replace(d, material=d.material.stepped(what, ch, delta))


def _light(what: str, ch: int, delta: float) -> Action:
    return lambda d, m: replace(d, light=d.light.stepped(what, ch, delta))


def _stratus(fn: Callable[[atm.StratusLayer, atm.StratusLimits], atm.StratusLayer]) -> Action:
    def act(d: CloudDesign, m: Modeler) -> CloudDesign:
        layer = fn(d.atmosphere.stratus, m.limits)
        return replace(d, atmosphere=d.atmosphere.with_stratus(layer))

    return act


def _stratus_color(which: str, ch: int, delta: float) -> Action:
    return _stratus(lambda layer, lim: atm.change_color(layer, which, ch, delta))


def _stratus_move(dz: float) -> Action:
    return _stratus(lambda layer, lim: atm.move_layer(layer, dz, lim))


def _stratus_thickness(delta: float) -> Action:
    return _stratus(lambda layer, lim: atm.change_thickness(layer, delta, lim))


def _stratus_zone(which: str, delta: float) -> Action:
    return _stratus(lambda layer, lim: atm.change_zone(layer, which, delta, lim))


def _quadrant(step: int) -> Action:
    return lambda d, m: replace(d, light=d.light.next_quadrant(step))


def _scale(value: float) -> Action:
    return lambda d, m: replace(d, scale=value)


def _count(n: int) -> Action:
    return lambda d, m: d.with_count(n)


def _distribution(kind: Distribution, depth: int, rows: int = 1) -> Action:
    return lambda d, m: d.with_distribution(kind, depth, rows)


def _toggle_layer(d: CloudDesign, m: Modeler) -> CloudDesign:
    layer = replace(d.atmosphere.stratus, shown=not d.atmosphere.stratus.shown)
    if layer.shown and m.battlefield_limits:
        layer = atm.constrain(layer, m.limits)
    return replace(d, atmosphere=d.atmosphere.with_stratus(layer))


def _toggle_limits(d: CloudDesign, m: Modeler) -> CloudDesign:
    m.battlefield_limits = not m.battlefield_limits
    if m.battlefield_limits and d.atmosphere.stratus.shown:
        return replace(
            d, atmosphere=d.atmosphere.with_stratus(atm.constrain(d.atmosphere.stratus, m.limits))
        )
    return d


def _visibility(field: str, delta: float, lowest: float) -> Action:
    def act(d: CloudDesign, m: Modeler) -> CloudDesign:
        value: Any = max(lowest, getattr(d.atmosphere, field) + delta)
        return replace(d, atmosphere=replace(d.atmosphere, **{field: value}))

    return act


def _build_sequences() -> dict[tuple[str, ...], tuple[str, Action]]:
    seq: dict[tuple[str, ...], tuple[str, Action]] = {}
    words = {"a": ("ambient", "material ambient"), "d": ("diffuse", "material diffuse")}
    names = {"r": "red", "g": "green", "b": "blue"}
    for c, ch in CHANNELS.items():
        for s, delta in SIGNS.items():
            for k, (what, label) in words.items():
                seq[(c, k, s)] = (f"{names[c]} {label} {s}0.1", _material(what, ch, delta))
            seq[(c, "y", s)] = (
                f"{names[c]} light-model ambient {s}0.1",
                _light("model_ambient", ch, delta),
            )
            seq[("l", c, "m", s)] = (
                f"{names[c]} sun ambient {s}0.1",
                _light("sun_ambient", ch, delta),
            )
            seq[("l", c, "h", s)] = (
                f"{names[c]} sun colour {s}0.1",
                _light("sun_color", ch, delta),
            )
            for w, which in (("t", "top"), ("b", "bottom")):
                seq[("x", c, w, s)] = (
                    f"stratus {which} {names[c]} {s}0.1",
                    _stratus_color(which, ch, delta),
                )
    for s, delta in SIGNS.items():
        sign = 1 if delta > 0 else -1
        seq[("t", s)] = (f"opacity {s}0.1", _material("alpha", 0, delta))
        seq[("k", s)] = (f"bottom shade {s}0.1", _material("bottom_shade", 0, delta))
        seq[("l", "p", s)] = (
            f"sun quadrant {s}1",
            _quadrant(sign),
        )
        seq[("x", "m", s)] = (
            f"stratus layer {s}{LAYER_STEP_M:g} m",
            _stratus_move(sign * LAYER_STEP_M),
        )
        seq[("x", "k", s)] = (
            f"stratus thickness {s}{THICKNESS_STEP_M:g} m",
            _stratus_thickness(sign * THICKNESS_STEP_M),
        )
        for w, which in (("t", "above"), ("b", "below")):
            seq[("x", "z", w, s)] = (
                f"transition zone {which} {s}{ZONE_STEP_M:g} m",
                _stratus_zone(which, sign * ZONE_STEP_M),
            )
        seq[("x", "f", s)] = (
            f"fog visibility {s}1000 m",
            _visibility("fog_visibility", sign * 1000.0, 500.0),
        )
        seq[("x", "v", s)] = (
            f"general visibility {s}5000 m",
            _visibility("general_visibility", sign * 5000.0, 5000.0),
        )
    seq[("o",)] = (
        "texture alone on/off",
        lambda d, m: replace(
            d, material=replace(d.material, texture_only=not d.material.texture_only)
        ),
    )
    seq[("w",)] = ("write the cloud file", lambda d, m: m.write())
    seq[("x", "o")] = ("stratus layer on/off", _toggle_layer)
    seq[("x", "l")] = ("battlefield limits on/off", _toggle_limits)
    seq[("f",)] = (
        "puff form sprite/classic",
        lambda d, m: replace(d, form="classic" if d.form == "sprite" else "sprite"),
    )
    for i, f in enumerate(FKEYS):
        seq[("s", f)] = (f"scale {SCALES[i]:g}", _scale(SCALES[i]))
        seq[("c", f)] = (f"{PUFF_COUNTS[i]} puffs", _count(PUFF_COUNTS[i]))
    for k, name in PRESET_KEYS.items():
        seq[("p", k)] = (f"preset {name.replace('_', ' ')}", _preset(name))
    seq[("p", "+")] = ("next cloud of its kind (seed +1)", _variant(1))
    seq[("p", "-")] = ("previous cloud of its kind (seed -1)", _variant(-1))
    for f, depth in DEPTH_KEYS.items():
        seq[("n", f)] = (f"normal, depth {depth}", _distribution(Distribution.NORMAL, depth))
        seq[("z", f)] = (
            f"symmetrical normal, depth {depth}",
            _distribution(Distribution.SYMMETRICAL_NORMAL, depth),
        )
        for r, rows in ROW_KEYS.items():
            seq[("u", r, f)] = (
                f"uniform, {rows} rows, depth {depth}",
                _distribution(Distribution.UNIFORM, depth, rows),
            )
    return seq


SEQUENCES = _build_sequences()
PREFIXES = {k[:i] for k in SEQUENCES for i in range(1, len(k))}
# Keys the viewer handles itself (the statistics overlay, exit); they never break a sequence.
PASS_THROUGH = {"q", "escape"}
# Modifier keys arrive as presses of their own ("shift", then "+"), and some windows also report
# "shift-=" beside the typed "+": neither is part of a sequence.
MODIFIERS = {
    "shift",
    "lshift",
    "rshift",
    "control",
    "lcontrol",
    "rcontrol",
    "alt",
    "lalt",
    "ralt",
    "meta",
    "lmeta",
    "rmeta",
    "caps_lock",
    "num_lock",
    "scroll_lock",
}
MODIFIER_PREFIXES = ("shift-", "alt-", "meta-")


@dataclass
class Feedback:
    """What one key did: a message for the screen, whether the design changed, a refusal."""

    message: str | None = None
    changed: bool = False
    refused: bool = False


class Modeler:
    """The modeler's state: the design, the key sequence being typed, undo, the file to write."""

    def __init__(self, path: str | Path | None, design: CloudDesign | None = None) -> None:
        self.path = Path(path) if path is not None else None
        self.design = design or CloudDesign()
        self.pending: tuple[str, ...] = ()
        self.battlefield_limits = True
        self._undo: list[tuple[CloudDesign, bool]] = []
        self.writes = 0

    @property
    def limits(self) -> atm.StratusLimits:
        return atm.BATTLEFIELD_LIMITS if self.battlefield_limits else atm.FREE_LIMITS

    def write(self) -> str:
        if self.path is None:
            return "no file to write (start with -w FILE)"
        save(self.design, self.path)
        self.writes += 1
        return f"wrote {self.path}"

    def undo(self) -> Feedback:
        if not self._undo:
            return Feedback("nothing to undo")
        self.design, self.battlefield_limits = self._undo.pop()
        return Feedback("undone", changed=True)

    def press(self, key: str) -> Feedback:
        """Feed one key press (Panda3D's name)."""
        if key in PASS_THROUGH or key in MODIFIERS or key.startswith(MODIFIER_PREFIXES):
            return Feedback()
        if key in UNDO_KEYS:
            self.pending = ()
            return self.undo()
        seq = self.pending + (key,)
        if seq in PREFIXES:
            self.pending = seq
            return Feedback()
        self.pending = ()
        if seq not in SEQUENCES:
            if len(seq) > 1 and ((key,) in PREFIXES or (key,) in SEQUENCES):
                return self.press(key)  # the key starts a new sequence
            return Feedback(
                f"no key sequence {' '.join(seq)} (see docs/cloudmodeler.md)", refused=True
            )
        label, action = SEQUENCES[seq]
        before = (self.design, self.battlefield_limits)
        try:
            result = action(self.design, self)
        except (DepthRefused, atm.LayerHidden, NotNatural) as exc:
            return Feedback(f"refused: {exc}", refused=True)
        if isinstance(result, str):
            return Feedback(result)
        if result is not None and (result != before[0] or self.battlefield_limits != before[1]):
            self._undo.append(before)
            del self._undo[:-UNDO_DEPTH]
            self.design = result
            return Feedback(label, changed=True)
        return Feedback(f"{label} (no change)")

    def press_all(self, keys: str) -> list[Feedback]:
        return [self.press(k) for k in keys.split()]

    def status_lines(self) -> list[str]:
        """Every parameter's current value, for the screen (shown at all times)."""
        d = self.design
        m, lt, a = d.material, d.light, d.atmosphere
        s = a.stratus

        def rgb(c: tuple[float, float, float]) -> str:
            return " ".join(f"{v:.1f}" for v in c)

        dist = d.distribution.value.replace("_", " ")
        if d.distribution is Distribution.UNIFORM:
            dist += f", {d.rows} rows"
        if d.distribution is Distribution.STRATOCUMULUS:
            dist += f", {d.rows} rolls"
        if d.is_natural:
            shape = f"{dist}{f', depth {d.depth}' if d.depth > 1 else ''}, seed {d.seed}"
        else:
            shape = f"{dist}, depth {d.depth}"
        lines = [
            f"puffs {d.puff_count}   scale {d.scale:g} m   {shape}   form {d.form}",
            f"material  ambient {rgb(m.ambient)}   diffuse {rgb(m.diffuse)}   opacity {m.alpha:.1f}"
            f"   bottom shade {m.bottom_shade:.1f}   texture alone {'on' if m.texture_only else 'off'}",
            f"sun  ambient {rgb(lt.sun_ambient)}   colour {rgb(lt.sun_color)}   quadrant {QUADRANT_NAMES[lt.quadrant]}",
            f"light model  ambient {rgb(lt.model_ambient)}   two-sided {'on' if lt.two_sided else 'off'}",
            f"stratus {'shown' if s.shown else 'hidden'}  bottom {s.bottom:g} m  top {s.top:g} m"
            f"  thickness {s.thickness:g} m  zones {s.zone_below:g}/{s.zone_above:g} m"
            f"  limits {'battlefield' if self.battlefield_limits else 'free'}",
            f"stratus colours  top {rgb(s.top_color)}  bottom {rgb(s.bottom_color)}"
            f"   visibility fog {a.fog_visibility:g} m  general {a.general_visibility:g} m",
            f"keys: {' '.join(self.pending) + ' _' if self.pending else '-'}"
            f"   file: {self.path if self.path else '(none)'}",
        ]
        return lines

"""The cloud file: every parameter a Cloud Modeler user may change, versioned and validated.

A JSON document (human-readable, hand-editable)::

    {"format": "dynfx-cloud", "version": 1,
     "puffs": {"count": 100, "scale": 10.0, "form": "sprite"},
     "distribution": {"kind": "uniform", "rows": 4, "depth": 3},
     "material": {"ambient": [0.7, 0.7, 0.7], "diffuse": [0.8, 0.8, 0.8], "alpha": 0.6,
                  "texture_only": false, "bottom_shade": 0.7},
     "light": {"sun_ambient": [...], "sun_color": [...], "quadrant": 3, "model_ambient": [...],
               "two_sided": true},
     "atmosphere": {"fog_visibility": 4000, ..., "stratus": {"shown": false, "bottom": 700, ...}}}

:func:`load` refuses a file it cannot trust with a :class:`~dynfx.errors.UserError` naming the file,
the field (``material.ambient[1]``) and the allowed range; a missing field takes its default, an
unknown field or a newer version is refused. :func:`save` writes atomically (temporary file in the
same folder, fsync, rename), so FILE is never left half-written.

Version 2 adds the natural clouds (``distribution.kind`` ``cumulus_humilis``, ``cumulus_congestus``,
``stratocumulus``, ``fair_weather``; :mod:`dynfx.clouds.natural`) and ``distribution.seed``. A design
that uses neither is still written as version 1, so the thesis's clouds stay readable by older
dynfx; a version-2 file read by an older dynfx is refused with "upgrade dynfx".
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import asdict, dataclass, field, fields, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from dynfx.clouds import natural
from dynfx.clouds.atmosphere import Atmosphere, StratusLayer
from dynfx.clouds.distributions import (
    DEPTH_MINIMUM_PUFFS,
    ROWS_RANGE,
    THESIS_DISTRIBUTIONS,
    DepthRefused,
    Distribution,
    arrange,
    check_depth,
    puff_spacing,
)
from dynfx.clouds.puff import Light, Material
from dynfx.errors import UserError

FORMAT = "dynfx-cloud"
VERSION = 2
THESIS_VERSION = 1  # what a design of the thesis's distributions alone is written as
MAX_SEED = 2**31 - 1
#: clouds in the wind world of a cloud file of at most 50 puffs (thesis IV.D; winds.population)
FIELD_CLOUDS = 50
#: heights (metres) of the base's middle puff of natural clouds entering the wind world: one
#: condensation level, as fair-weather cumulus have
NATURAL_BASE_M = (1100.0, 1400.0)

# one puff of a cloud in the wind world: centres (p, 3), sizes (p,), shades (p,), outward
# normals (p, 3), the index of its middle puff (None: the thesis's, p // 2)
FieldCloud = tuple[
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    int | None,
]
FORMS = ("sprite", "classic")
MAX_PUFFS = 100_000
MAX_SCALE = 10_000.0


@dataclass(frozen=True)
class CloudDesign:
    """A designed cloud: puff count and size, distribution, material, light and atmosphere."""

    puff_count: int = 1
    scale: float = 10.0  # puff radius, metres (the thesis's scale factor)
    form: str = "sprite"
    distribution: Distribution = Distribution.ROW
    rows: int = 1
    depth: int = 1
    material: Material = field(default_factory=Material)
    light: Light = field(default_factory=Light)
    atmosphere: Atmosphere = field(default_factory=Atmosphere)
    seed: int = 0  # natural clouds: which one of their kind (every seed gives another cloud)

    @property
    def is_natural(self) -> bool:
        """A natural cloud (:mod:`dynfx.clouds.natural`), not one of the thesis's lattices."""
        return self.distribution not in THESIS_DISTRIBUTIONS

    def grid(self) -> npt.NDArray[np.float64]:
        """Puff positions in spacing units, build order (see :mod:`dynfx.clouds.distributions`);
        a natural cloud's centres in units of the thesis's spacing."""
        if self.is_natural:
            return self.natural_cloud().centres / puff_spacing(self.scale)
        return arrange(self.distribution, self.puff_count, self.rows, self.depth)

    def natural_cloud(self) -> natural.NaturalCloud:
        """The natural cloud's puffs (ValueError for the thesis's distributions)."""
        return _natural(
            self.distribution, self.puff_count, self.scale, self.seed, self.rows, self.depth
        )

    def puffs(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Puff centres (n, 3) metres relative to the cloud's centre, and sizes (n,) (radius, metres).

        The centre is the middle of the puffs' extent in X, Y and Z, except for the symmetrical normal
        distribution, whose centre is on its own X axis (rows alternate about it). A natural cloud's
        puffs vary in size; its centre is the middle of the puffs' spheres' extent.
        """
        if self.is_natural:
            cloud = self.natural_cloud()
            return cloud.centres.copy(), cloud.sizes.copy()
        grid = self.grid()
        centres = grid * puff_spacing(self.scale)
        mid = (centres.min(axis=0) + centres.max(axis=0)) / 2.0
        if self.distribution is Distribution.SYMMETRICAL_NORMAL:
            mid[2] = 0.0
        centres = centres - mid
        return centres, np.full(self.puff_count, float(self.scale))

    def puff_shades(self) -> npt.NDArray[np.float64]:
        """Per-puff brightness (n,): ``material.bottom_shade`` for the lowest puffs, 1 for the
        highest, linear between (Wang's top-to-bottom shading); pass it to ``PuffField.update``."""
        if self.is_natural:
            c, s = self.puffs()
            return natural.height_shades(c, s, self.material.bottom_shade)
        z = self.grid()[:, 2]
        span = float(z.max() - z.min())
        if span <= 0:
            return np.ones(self.puff_count)
        b = self.material.bottom_shade
        out: npt.NDArray[np.float64] = b + (1.0 - b) * (z - z.min()) / span
        return out

    def puff_normals(self) -> npt.NDArray[np.float64]:
        """Each puff's outward direction in its cloud (n, 3) for ``PuffField.update(normals=)``:
        the renderer lights the side of a natural cloud that faces the sun. Zero for the thesis's
        distributions (each puff lit alone, as the thesis's were)."""
        if self.is_natural:
            return natural.cloud_normals(*self.puffs())
        return np.zeros((self.puff_count, 3))

    def field_clouds(self, seed: int = 0) -> list[FieldCloud]:
        """The clouds this design puts in the wind world (``dynfx.winds.scenario``), seeded.

        The thesis's distributions: this one cloud (the wind world copies it, its 50-puff rule).
        A fair-weather field: 50 cumulus of varied kinds and sizes. Another natural cloud: 50 of its
        kind, each another seed, its puff count varied by up to 30 %, at most 50 puffs each (the
        thesis's limit; a bigger cloud keeps its volume with fewer, larger puffs).
        """
        if not self.is_natural:
            c, s = self.puffs()
            return [(c, s, self.puff_shades(), self.puff_normals(), None)]
        rng = np.random.default_rng([int(seed) & 0xFFFFFFFF, self.seed, 0xF1E1D])
        if self.distribution is Distribution.FAIR_WEATHER:
            members = natural.fair_weather_members(
                FIELD_CLOUDS, self.scale, int(rng.integers(MAX_SEED))
            )
        else:
            members = []
            limit = natural.MEMBER_PUFF_LIMIT
            for _ in range(FIELD_CLOUDS):
                n = max(1, int(round(self.puff_count * rng.uniform(0.7, 1.3))))
                scale = self.scale * rng.uniform(0.85, 1.15)
                if n > limit:
                    scale *= (n / limit) ** (1.0 / 3.0)
                    n = limit
                variant = replace(self, puff_count=n, scale=scale, seed=int(rng.integers(MAX_SEED)))
                members.append(variant.natural_cloud())
        b = self.material.bottom_shade
        return [
            (
                m.centres,
                m.sizes,
                natural.height_shades(m.centres, m.sizes, b),
                natural.cloud_normals(m.centres, m.sizes),
                m.reference,
            )
            for m in members
        ]

    def spawn_z(self) -> tuple[float, float] | None:
        """Heights of the clouds' middle puffs entering the wind world: one condensation level for
        natural clouds (their middle puff is the middle of the base), None for the thesis's
        (the wind world's own range)."""
        return NATURAL_BASE_M if self.is_natural else None

    def with_count(self, n: int) -> CloudDesign:
        """``n`` puffs in a horizontal row (the modeler's behaviour when the count changes)."""
        return replace(self, puff_count=n, distribution=Distribution.ROW, rows=1, depth=1)

    def with_distribution(self, kind: Distribution, depth: int, rows: int = 1) -> CloudDesign:
        """Raises :class:`~dynfx.clouds.distributions.DepthRefused` when the limits refuse ``depth``."""
        check_depth(depth, self.puff_count)
        return replace(self, distribution=kind, depth=depth, rows=rows)


# ---------------------------------------------------------------------------------- writing
@lru_cache(maxsize=64)
def _natural(
    kind: Distribution, n: int, scale: float, seed: int, rows: int, depth: int
) -> natural.NaturalCloud:
    if kind is Distribution.CUMULUS_HUMILIS:
        return natural.cumulus(n, scale, seed, bands=1.75, squash=0.7)
    if kind is Distribution.CUMULUS_CONGESTUS:
        return natural.cumulus(
            n,
            scale,
            seed,
            bands=2.0,
            squash=0.8,
            irregularity=0.2,
            turrets=3,
            turret_share=0.5,
            growth=0.5,
        )
    if kind is Distribution.STRATOCUMULUS:
        return natural.stratocumulus(n, scale, seed, rolls=rows, depth=depth)
    if kind is Distribution.FAIR_WEATHER:
        return natural.fair_weather(n, scale, seed)
    raise ValueError(f"{kind.value} is one of the thesis's distributions, not a natural cloud")


def to_dict(design: CloudDesign) -> dict[str, Any]:
    atm = asdict(design.atmosphere)
    dist: dict[str, Any] = {
        "kind": design.distribution.value,
        "rows": design.rows,
        "depth": design.depth,
    }
    thesis_only = not design.is_natural and design.seed == 0
    if not thesis_only:
        dist["seed"] = design.seed
    return {
        "format": FORMAT,
        "version": THESIS_VERSION if thesis_only else VERSION,
        "puffs": {"count": design.puff_count, "scale": design.scale, "form": design.form},
        "distribution": dist,
        "material": _lists(asdict(design.material)),
        "light": _lists(asdict(design.light)),
        "atmosphere": {
            **_lists({k: v for k, v in atm.items() if k != "stratus"}),
            "stratus": _lists(atm["stratus"]),
        },
    }


def _lists(d: dict[str, Any]) -> dict[str, Any]:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}


def dumps(design: CloudDesign) -> str:
    return json.dumps(to_dict(design), indent=2) + "\n"


def save(design: CloudDesign, path: str | os.PathLike[str]) -> Path:
    """Write ``design`` to ``path`` atomically; an existing file is replaced only by a whole one."""
    path = Path(path)
    text = dumps(design)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise UserError(f"{path}: folder {folder} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    try:
        mode = path.stat().st_mode & 0o777 if path.exists() else 0o666 & ~_umask()
        os.chmod(tmp, mode)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# ---------------------------------------------------------------------------------- reading
class _Reader:
    """Validates one section of the document; every complaint names file and field."""

    def __init__(self, path: str, section: str, data: Any) -> None:
        self.path, self.section = path, section
        if not isinstance(data, dict):
            got = {list: "a list", str: "a string", bool: "true/false"}.get(
                type(data), type(data).__name__
            )
            self.fail(section or "document", f"expected a JSON object {{...}}, got {got}")
        self.data: dict[str, Any] = data
        self.used: set[str] = set()

    def fail(self, name: str, what: str) -> None:
        raise UserError(f"{self.path}: {name}: {what}")

    def _name(self, key: str) -> str:
        return f"{self.section}.{key}" if self.section else key

    def has(self, key: str) -> bool:
        return key in self.data

    def number(self, key: str, default: float, lo: float, hi: float) -> float:
        self.used.add(key)
        if key not in self.data:
            return default
        return self._num(self._name(key), self.data[key], lo, hi)

    def _num(self, name: str, v: Any, lo: float, hi: float) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            self.fail(name, f"expected a number {lo:g}..{hi:g}, got {json.dumps(v)}")
        if not lo <= v <= hi:
            self.fail(name, f"expected a number {lo:g}..{hi:g}, got {v:g}")
        return float(v)

    def integer(self, key: str, default: int, lo: int, hi: int) -> int:
        self.used.add(key)
        if key not in self.data:
            return default
        v = self.data[key]
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            self.fail(self._name(key), f"expected a whole number {lo}..{hi}, got {json.dumps(v)}")
        return int(v)

    def boolean(self, key: str, default: bool) -> bool:
        self.used.add(key)
        if key not in self.data:
            return default
        v = self.data[key]
        if not isinstance(v, bool):
            self.fail(self._name(key), f"expected true or false, got {json.dumps(v)}")
        return bool(v)

    def choice(self, key: str, default: str, allowed: tuple[str, ...]) -> str:
        self.used.add(key)
        if key not in self.data:
            return default
        v = self.data[key]
        if v not in allowed:
            self.fail(self._name(key), f"expected one of {', '.join(allowed)}, got {json.dumps(v)}")
        return str(v)

    def rgb(self, key: str, default: tuple[float, float, float]) -> tuple[float, float, float]:
        self.used.add(key)
        if key not in self.data:
            return default
        v = self.data[key]
        if not isinstance(v, list) or len(v) != 3:
            self.fail(
                self._name(key), f"expected 3 numbers 0..1 (red, green, blue), got {json.dumps(v)}"
            )
        r, g, b = (self._num(f"{self._name(key)}[{i}]", c, 0.0, 1.0) for i, c in enumerate(v))
        return (r, g, b)

    def section_of(self, key: str) -> _Reader:
        self.used.add(key)
        return _Reader(self.path, self._name(key), self.data.get(key, {}))

    def done(self) -> None:
        extra = sorted(set(self.data) - self.used)
        if extra:
            self.fail(self._name(extra[0]), "unknown field (check its spelling)")


def _defaults(cls: type) -> dict[str, Any]:
    return {f.name: f.default for f in fields(cls)}


def from_dict(doc: Any, path: str = "<cloud>") -> CloudDesign:
    top = _Reader(path, "", doc)
    if not top.has("format"):
        top.fail("format", f'missing: expected "{FORMAT}" (is this a cloud file?)')
    top.choice("format", FORMAT, (FORMAT,))
    if not top.has("version"):
        top.fail("version", f"missing: expected {VERSION}")
    version = top.data["version"]
    if isinstance(version, int) and not isinstance(version, bool) and version > VERSION:
        top.fail(
            "version",
            f"version {version} is newer than this dynfx reads (1..{VERSION}); upgrade dynfx",
        )
    version = top.integer("version", VERSION, 1, VERSION)

    p = top.section_of("puffs")
    count = p.integer("count", 1, 1, MAX_PUFFS)
    scale = p.number("scale", 10.0, 0.01, MAX_SCALE)
    form = p.choice("form", "sprite", FORMS)
    p.done()

    d = top.section_of("distribution")
    kind = Distribution(d.choice("kind", "row", tuple(k.value for k in Distribution)))
    rows = d.integer("rows", 1, *ROWS_RANGE)
    depth = d.integer("depth", 1, 1, 10)
    if depth not in DEPTH_MINIMUM_PUFFS:
        d.fail("distribution.depth", f"expected one of 1, 3, 5, 10, got {depth}")
    try:
        check_depth(depth, count)
    except DepthRefused as exc:
        d.fail("distribution.depth", str(exc))
    if d.has("seed") and version == THESIS_VERSION:
        d.fail("distribution.seed", "needs version 2 (a natural cloud's seed)")
    if kind not in THESIS_DISTRIBUTIONS and version == THESIS_VERSION:
        d.fail("distribution.kind", f"{kind.value} needs version 2 (natural clouds)")
    seed = d.integer("seed", 0, 0, MAX_SEED)
    d.done()

    m = top.section_of("material")
    md = _defaults(Material)
    material = Material(
        ambient=m.rgb("ambient", md["ambient"]),
        diffuse=m.rgb("diffuse", md["diffuse"]),
        alpha=m.number("alpha", md["alpha"], 0.0, 1.0),
        texture_only=m.boolean("texture_only", md["texture_only"]),
        bottom_shade=m.number("bottom_shade", md["bottom_shade"], 0.0, 1.0),
    )
    m.done()

    lr = top.section_of("light")
    ld = _defaults(Light)
    light = Light(
        sun_ambient=lr.rgb("sun_ambient", ld["sun_ambient"]),
        sun_color=lr.rgb("sun_color", ld["sun_color"]),
        quadrant=lr.integer("quadrant", ld["quadrant"], 1, 4),
        model_ambient=lr.rgb("model_ambient", ld["model_ambient"]),
        two_sided=lr.boolean("two_sided", ld["two_sided"]),
    )
    lr.done()

    a = top.section_of("atmosphere")
    ad = _defaults(Atmosphere)
    s = a.section_of("stratus")
    sd = _defaults(StratusLayer)
    bottom = s.number("bottom", sd["bottom"], 0.0, 20000.0)
    top_h = s.number("top", sd["top"], 0.0, 20000.0)
    if top_h <= bottom:
        s.fail("atmosphere.stratus.top", f"expected more than bottom ({bottom:g} m), got {top_h:g}")
    stratus = StratusLayer(
        shown=s.boolean("shown", sd["shown"]),
        bottom=bottom,
        top=top_h,
        top_color=s.rgb("top_color", sd["top_color"]),
        bottom_color=s.rgb("bottom_color", sd["bottom_color"]),
        zone_below=s.number("zone_below", sd["zone_below"], 0.0, min(5000.0, bottom)),
        zone_above=s.number("zone_above", sd["zone_above"], 0.0, 5000.0),
        visibility=s.number("visibility", sd["visibility"], 0.1, 100000.0),
    )
    s.done()
    atmosphere = Atmosphere(
        fog_visibility=a.number("fog_visibility", ad["fog_visibility"], 1.0, 1e6),
        fog_top=a.number("fog_top", ad["fog_top"], 0.0, 20000.0),
        general_visibility=a.number("general_visibility", ad["general_visibility"], 1.0, 1e6),
        clear_visibility=a.number("clear_visibility", ad["clear_visibility"], 1.0, 1e6),
        haze_color=a.rgb("haze_color", ad["haze_color"]),
        sky_color=a.rgb("sky_color", ad["sky_color"]),
        ground_color=a.rgb("ground_color", ad["ground_color"]),
        stratus=stratus,
    )
    a.done()
    top.done()
    return CloudDesign(
        puff_count=count,
        scale=scale,
        form=form,
        distribution=kind,
        rows=rows,
        depth=depth,
        material=material,
        light=light,
        atmosphere=atmosphere,
        seed=seed,
    )


def loads(text: str, path: str = "<cloud>") -> CloudDesign:
    try:
        doc = json.loads(text)
    except RecursionError:
        raise UserError(f"{path}: not a cloud file (nested too deeply)") from None
    except json.JSONDecodeError as exc:
        raise UserError(
            f"{path}: not a cloud file (JSON error at line {exc.lineno} column {exc.colno}: {exc.msg};"
            " truncated or hand-edited?)"
        ) from None
    return from_dict(doc, path)


def load(path: str | os.PathLike[str]) -> CloudDesign:
    """Read and validate a cloud file; a bad file raises :class:`UserError` naming field and range."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise UserError(f"{p}: no such cloud file") from None
    except OSError as exc:
        raise UserError(f"{p}: cannot read cloud file ({exc.strerror})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UserError(f"{p}: not a cloud file (not UTF-8 text at byte {exc.start})") from None
    return loads(text, str(p))

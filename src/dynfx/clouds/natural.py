"""Natural clouds built from the thesis's distributions (numpy only).

The thesis's distributions (IV.B.6) place puffs on a lattice; its normal distribution already has
the two marks of a cumulus: columns built from the bottom up (a flat base) whose heights follow the
normal curve (a rounded top). Its clouds still look like stacked rows ("fir trees"): one lattice,
one puff size, a bell in one direction only. The generators here keep the thesis's construction
and break its regularity, seeded, so that every seed gives another cloud of the same kind:

- :func:`cumulus` — the thesis's normal distribution taken in both horizontal directions (X, and
  Y where the thesis had its depth): each column's share of the puffs is the area of the standard
  normal curve over the column in X times that in Y, between -3 and 3 (:func:`normal_areas`; at
  one column per standard deviation these are exactly the thesis's six fractions of Figure 6).
  The shares are multiplied by seeded log-normal noise (an irregular outline and a lumpy top),
  rounded by the largest remainder as the thesis's columns are, and each column is built from the
  bottom up. How many columns one standard deviation spans (``bands``) sets the aspect: humilis
  wide and flat, congestus as tall as it is wide.
- :func:`stratocumulus` — the thesis's uniform distribution (one row, ``depth`` deep) as a sheet,
  under ``rolls`` rolls, each the thesis's normal distribution at the same depth; the rolls'
  columns add up where they overlap and every column is built from the bottom up, ``depth`` puffs a
  row, as the thesis built them: a wavy sheet of even base height.
- :func:`fair_weather` — a patch of sky: several cumulus of varied size and kind, their bases at
  one condensation level (:func:`fair_weather_members` gives the members alone, for the wind
  world).

Every puff is then moved off its lattice point (up to 0.3 spacing across, -0.2..0.3 up) and sized
0.85-1.2 times the scale; the base row's puffs are lifted by their extra radius so that their
bottoms stay level (the flat base), and the top puff of each column is 15 % larger (rounded
caps). Neighbouring lattice points are :data:`NATURAL_SPACING` of a diameter apart (more overlap
than the thesis's 0.6: fewer holes once the puffs move).

:func:`height_shades` and :func:`cloud_normals` give, for any cloud's puffs, the darker base and
each puff's outward direction in its cloud (the renderer lights the side that faces the sun);
:func:`layout_stats` measures a layout (base flatness, top roundness, aspect) for tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from dynfx.clouds.distributions import NORMAL_FRACTIONS

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]

#: lattice spacing of natural clouds, in puff diameters (the thesis's distributions use 0.6)
NATURAL_SPACING = 0.5
#: the wind simulator's puff limit per cloud (thesis IV.D); fair-weather members keep to it
MEMBER_PUFF_LIMIT = 50


@dataclass(frozen=True)
class NaturalCloud:
    """A cloud's puffs: centres (n, 3) metres, relative to the middle of their extent; sizes (n,)
    (radius, metres); ``reference``, the index of the puff in the middle of the base (the wind
    world's "middle puff")."""

    centres: F64
    sizes: F64
    reference: int

    @property
    def count(self) -> int:
        return int(self.sizes.shape[0])


def _phi(x: F64) -> F64:
    out: F64 = 0.5 * (1.0 + np.vectorize(math.erf)(x / math.sqrt(2.0)))
    return out


def normal_areas(bands: float) -> F64:
    """The area of the standard normal curve over columns ``1/bands`` standard deviations wide,
    between -3 and 3 (``round(6 * bands)`` columns). ``bands = 1`` gives the thesis's six
    fractions (0.0215, 0.1359, 0.3413, 0.3413, 0.1359, 0.0215)."""
    k = max(1, int(math.floor(6.0 * bands + 0.5)))
    if k == len(NORMAL_FRACTIONS):
        return np.array(NORMAL_FRACTIONS, dtype=np.float64)
    edges = np.linspace(-3.0, 3.0, k + 1)
    cdf = _phi(edges)
    out: F64 = np.diff(cdf)
    return out


def largest_remainder(quotas: F64, total: int, priority: F64) -> I64:
    """Whole counts adding up to ``total`` from ``quotas`` (which add up to it): every quota's
    whole part, then one more each to the largest remainders; ties go to the lower ``priority``
    (nearer the middle), then to the earlier index. The thesis's rounding of its columns."""
    q = np.asarray(quotas, dtype=np.float64).ravel()
    counts = np.floor(q).astype(np.int64)
    left = int(total - counts.sum())
    if left > 0:
        rem = q - counts
        order = np.lexsort((np.arange(q.size), np.asarray(priority).ravel(), -rem))
        counts[order[:left]] += 1
    return counts


def _smooth_noise(rng: np.random.Generator, k: int) -> F64:
    """Standard normal noise on a ``k x k`` grid of columns, smoothed over neighbours (so that
    neighbouring columns rise and fall together: lumps, not spires), rescaled to unit spread."""
    a = rng.standard_normal((k + 2, k + 2))
    for axis in (0, 1):
        a = 0.25 * np.roll(a, 1, axis) + 0.5 * a + 0.25 * np.roll(a, -1, axis)
    a = a[1:-1, 1:-1]
    out: F64 = (a - a.mean()) / max(float(a.std()), 1e-9)
    return out


def _rng(seed: int, kind: int) -> np.random.Generator:
    return np.random.default_rng([int(seed) & 0xFFFFFFFF, kind])


def _finish(
    lattice: F64,
    level: I64,
    top: npt.NDArray[np.bool_],
    scale: float,
    rng: np.random.Generator,
    squash: float,
    growth: float = 0.0,
) -> NaturalCloud:
    """Lattice points (n, 3) in spacing units (z = ``level``) to jittered, sized puffs; the puffs
    grow by ``growth`` of their size from the base to the top (a congestus's big upper lobes)."""
    n = lattice.shape[0]
    sp = 2.0 * scale * NATURAL_SPACING
    xy = (lattice[:, :2] + rng.uniform(-0.3, 0.3, (n, 2))) * sp
    size: F64 = scale * np.asarray(rng.uniform(0.85, 1.15, n), dtype=np.float64)
    size *= 1.0 + growth * level / max(int(level.max()), 1)
    base = level == 0
    size[base] = scale * rng.uniform(1.0, 1.2, int(base.sum()))
    size[top & ~base] *= 1.15
    z = level * sp * squash + rng.uniform(-0.2, 0.3, n) * sp * squash
    # the base row's bottoms level at -scale: a flat base, whatever each puff's size
    z[base] = size[base] - scale + rng.normal(0.0, 0.01, int(base.sum())) * sp
    centres = np.column_stack([xy, z])
    lo = (centres - size[:, None]).min(axis=0)
    hi = (centres + size[:, None]).max(axis=0)
    centres -= (lo + hi) / 2.0
    # the base's middle puff: nearest the middle of the cloud's footprint among the base row
    cand = np.flatnonzero(base)
    d = np.hypot(centres[cand, 0], centres[cand, 1])
    return NaturalCloud(centres, size, int(cand[int(np.argmin(d))]))


def _stack(counts: I64, xs: F64, ys: F64, depth: int = 1) -> tuple[F64, I64, npt.NDArray[np.bool_]]:
    """Columns at (xs[i], ys[i]) with ``counts[i]`` puffs each, built from the bottom up,
    ``depth`` puffs a row (the thesis's columns); returns lattice points, levels, column tops."""
    pts: list[tuple[float, float, float]] = []
    lev: list[int] = []
    tops: list[bool] = []
    for c, x, y in zip(counts.tolist(), xs.tolist(), ys.tolist(), strict=True):
        rows = math.ceil(c / depth) if c else 0
        placed = 0
        for r in range(rows):
            k = min(depth, c - placed)
            for dy in np.arange(k) - (k - 1) / 2.0:
                pts.append((x, y + float(dy), float(r)))
                lev.append(r)
                tops.append(r == rows - 1 and rows > 1)
            placed += k
    return np.array(pts, dtype=np.float64), np.array(lev, dtype=np.int64), np.array(tops)


def cumulus(
    n: int,
    scale: float,
    seed: int = 0,
    *,
    bands: float = 1.75,
    squash: float = 0.7,
    irregularity: float = 0.3,
    turrets: int = 0,
    turret_share: float = 0.45,
    growth: float = 0.0,
) -> NaturalCloud:
    """A cumulus of ``n`` puffs of about ``scale`` metres (see the module's doc): ``bands``
    columns per standard deviation of the 2-D normal (more: wider and flatter), ``squash`` the
    vertical spacing of its rows, ``irregularity`` the log-normal noise on the columns' shares.

    ``turrets``: towers growing out of it (a congestus's), each another 2-D normal, narrower
    (0.35..0.55 of the cloud's standard deviation) and off its middle by up to 0.9 of it, that
    together take ``turret_share`` of the puffs: their columns add to the cloud's, so that they
    rise from its dome as rounded towers; ``growth``: the puffs grow by that share of their size
    from the base to the top."""
    if n < 1:
        raise ValueError(f"a cloud needs at least 1 puff, got {n}")
    rng = _rng(seed, 0xC0)
    a = normal_areas(bands)
    k = a.size
    share = np.outer(a, a) * np.exp(irregularity * _smooth_noise(rng, k))
    share /= share.sum()
    if turrets > 0:
        edges = np.linspace(-3.0, 3.0, k + 1)
        towers = np.zeros((k, k))
        for _ in range(turrets):
            mu = rng.uniform(-0.9, 0.9, 2)
            sigma = float(rng.uniform(0.35, 0.55))
            ax = np.diff(_phi((edges - mu[0]) / sigma))
            ay = np.diff(_phi((edges - mu[1]) / sigma))
            towers += float(rng.uniform(0.7, 1.3)) * np.outer(ay, ax)
        share = (1.0 - turret_share) * share + turret_share * towers / towers.sum()
    quotas = share / share.sum() * n
    mid = (k - 1) / 2.0
    jj, ii = np.indices((k, k), dtype=np.float64)
    counts = largest_remainder(quotas.ravel(), n, np.hypot(ii - mid, jj - mid).ravel())
    lattice, level, top = _stack(counts, (ii - mid).ravel(), (jj - mid).ravel())
    return _finish(lattice, level, top, scale, rng, squash, growth)


def stratocumulus(
    n: int, scale: float, seed: int = 0, *, rolls: int = 4, depth: int = 5
) -> NaturalCloud:
    """A stratocumulus sheet of ``n`` puffs: the uniform distribution (one row, ``depth`` deep)
    under ``rolls`` rolls of the normal distribution at that depth (see the module's doc)."""
    if n < 1:
        raise ValueError(f"a cloud needs at least 1 puff, got {n}")
    rng = _rng(seed, 0x5C)
    rolls = max(1, int(rolls))
    depth = max(1, int(depth))
    pitch = 4  # columns between the rolls' middles: neighbouring rolls overlap by two columns
    columns = max(6, min(pitch * rolls + 2, int(0.45 * n / depth)))
    sheet = np.full(columns, min(depth, max(1, n // columns)), dtype=np.int64)
    left = n - int(sheet.sum())
    if left < 0:  # too few puffs for a sheet: a thinner one
        sheet = largest_remainder(np.full(columns, n / columns), n, np.zeros(columns))
        left = 0
    weights = rng.uniform(0.65, 1.35, rolls)
    per_roll = largest_remainder(
        weights / weights.sum() * left, left, np.arange(rolls, dtype=np.float64)
    )
    fr = np.array(NORMAL_FRACTIONS) / sum(NORMAL_FRACTIONS)
    counts = sheet.astype(np.float64)
    span = columns - 6
    for r in range(rolls):
        middle = 3 + (span * (r + 0.5) / rolls if rolls > 1 else span / 2.0)
        start = int(round(middle + rng.uniform(-0.7, 0.7))) - 3
        start = min(max(start, 0), columns - 6)
        roll = largest_remainder(fr * per_roll[r], int(per_roll[r]), np.abs(np.arange(6) - 2.5))
        counts[start : start + 6] += roll
    whole = largest_remainder(counts / counts.sum() * n, n, np.zeros(columns))
    xs = np.arange(columns, dtype=np.float64) - (columns - 1) / 2.0
    lattice, level, top = _stack(whole, xs, np.zeros(columns), depth)
    return _finish(lattice, level, top, scale, rng, 0.75)


# The members of a fair-weather field: (kind, share, bands, squash); mediocris is a humilis that
# has grown (fewer columns per standard deviation: narrower and taller).
_FAIR_KINDS = (
    ("humilis", 0.62, 1.75, 0.7),
    ("mediocris", 0.30, 1.35, 0.85),
    ("congestus", 0.08, 1.25, 0.9),
)


def fair_weather_members(
    count: int,
    scale: float,
    seed: int = 0,
    *,
    limit: int = MEMBER_PUFF_LIMIT,
    total: int | None = None,
) -> list[NaturalCloud]:
    """``count`` cumulus of a fair-weather sky, each of at most ``limit`` puffs, varied (seeded):
    mostly humilis, some mediocris, a few congestus; 12..``limit`` puffs each (log-normal about
    28) of 0.8..1.25 times ``scale``. ``total``: share exactly that many puffs out among them in
    those proportions instead (the limit then does not apply)."""
    rng = _rng(seed, 0xFA)
    shares = np.array([k[1] for k in _FAIR_KINDS])
    kinds = [int(rng.choice(len(shares), p=shares)) for _ in range(count)]
    raw = np.clip(np.round(rng.lognormal(math.log(28.0), 0.35, count)), 12, limit)
    counts = raw.astype(np.int64)
    if total is not None:
        order = np.arange(count, dtype=np.float64)
        counts = np.maximum(largest_remainder(raw / raw.sum() * total, total, order), 1)
    out = []
    for kind, n in zip(kinds, counts.tolist(), strict=True):
        _, _, bands, squash = _FAIR_KINDS[kind]
        s = scale * float(rng.uniform(0.8, 1.25))
        out.append(cumulus(n, s, int(rng.integers(1 << 31)), bands=bands, squash=squash))
    return out


def fair_weather(n: int, scale: float, seed: int = 0) -> NaturalCloud:
    """A patch of fair-weather sky of ``n`` puffs: ``round(n / 30)`` members (2..40) of
    :func:`fair_weather_members` sharing them, scattered about their widths apart, their bases on
    one level."""
    k = int(min(40, max(2, round(n / 30.0))))
    rng = _rng(seed, 0xF1)
    members = fair_weather_members(k, scale, seed, total=max(n, k))
    widths = [float(np.ptp(m.centres[:, 0]) + 2 * m.sizes.max()) for m in members]
    side = math.sqrt(k) * 1.6 * float(np.mean(widths))
    placed: list[tuple[float, float, float]] = []
    for w in widths:
        for tries in range(200):
            x, y = rng.uniform(-side / 2, side / 2), rng.uniform(-side / 3, side / 3)
            slack = 0.9 if tries < 150 else 0.5
            if all(math.hypot(x - px, y - py) > slack * 0.5 * (w + pw) for px, py, pw in placed):
                break
        placed.append((x, y, w))
    parts, sizes = [], []
    for m, (x, y, _) in zip(members, placed, strict=True):
        bottom = float((m.centres[:, 2] - m.sizes).min())
        parts.append(m.centres + np.array([x, y, -bottom + rng.normal(0.0, 0.03 * scale)]))
        sizes.append(m.sizes)
    centres = np.concatenate(parts)
    size = np.concatenate(sizes)
    lo = (centres - size[:, None]).min(axis=0)
    hi = (centres + size[:, None]).max(axis=0)
    centres -= (lo + hi) / 2.0
    ref = int(np.argmin(np.hypot(centres[:, 0], centres[:, 1]) + 10.0 * (centres[:, 2] - lo[2])))
    return NaturalCloud(centres, size, ref)


# ------------------------------------------------------------------------------ light and shape
#: the share of a natural cloud's height over which its base darkens (above: fully lit)
BASE_SHADE_SHARE = 0.4


def height_shades(centres: npt.ArrayLike, sizes: npt.ArrayLike, bottom: float) -> F64:
    """Per-puff brightness (n,): ``bottom`` at the cloud's base rising smoothly to 1 at
    :data:`BASE_SHADE_SHARE` of its height, 1 above (a cumulus's underside is dark, its sides and
    top lit)."""
    c = np.asarray(centres, dtype=np.float64).reshape(-1, 3)
    z = c[:, 2]
    span = float(z.max() - z.min())
    if span <= 0:
        return np.ones(c.shape[0])
    f = np.clip((z - z.min()) / (span * BASE_SHADE_SHARE), 0.0, 1.0)
    out: F64 = bottom + (1.0 - bottom) * f * f * (3.0 - 2.0 * f)
    return out


def cloud_normals(centres: npt.ArrayLike, sizes: npt.ArrayLike) -> F64:
    """Each puff's outward direction in its cloud (n, 3): from a point a third of the way up the
    cloud's middle, in units of the cloud's half extents, so that a flat cloud's top faces up and
    its base down. Unit length at the cloud's surface, shorter inside (``length < 1``: the puff
    is buried and takes less of the sun's direction)."""
    c = np.asarray(centres, dtype=np.float64).reshape(-1, 3)
    s = np.asarray(sizes, dtype=np.float64).reshape(-1)
    if c.shape[0] < 2:
        return np.zeros_like(c)
    lo = (c - s[:, None]).min(axis=0)
    hi = (c + s[:, None]).max(axis=0)
    core = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2] + (hi[2] - lo[2]) / 3])
    half = np.maximum(np.maximum(hi - core, core - lo), 1e-9)
    d = (c - core) / half
    length = np.linalg.norm(d, axis=1, keepdims=True)
    unit = d / np.maximum(length, 1e-9)
    out: F64 = unit * np.clip(length * 1.4, 0.0, 1.0)
    return out


def layout_stats(centres: npt.ArrayLike, sizes: npt.ArrayLike) -> dict[str, float]:
    """Shape statistics of a cloud's puffs (for tests and docs):

    - ``aspect``: horizontal extent (the larger of X and Y) over vertical extent;
    - ``base_flatness``: 1 - the spread (standard deviation) of the bottoms of the puffs that
      form the underside (no puff below them within their radius), in mean radii (1 = flat);
    - ``top_roundness``: how well the tops of the puffs that form the upper surface follow a
      dome (R² of ``top = a - b r²`` over their distance ``r`` from the middle; 0 unless b > 0);
    - ``size_spread``: the puffs' radii's coefficient of variation (0 = one size);
    - ``height_m``, ``width_m``.
    """
    c = np.asarray(centres, dtype=np.float64).reshape(-1, 3)
    s = np.asarray(sizes, dtype=np.float64).reshape(-1)
    lo = (c - s[:, None]).min(axis=0)
    hi = (c + s[:, None]).max(axis=0)
    ext = hi - lo
    width = float(max(ext[0], ext[1]))
    height = float(ext[2])
    dxy = np.hypot(c[:, None, 0] - c[None, :, 0], c[:, None, 1] - c[None, :, 1])
    near = dxy < s[:, None]
    dz = c[None, :, 2] - c[:, None, 2]  # [i, j]: how far j is above i
    np.fill_diagonal(near, False)
    below = (near & (dz < -1e-6)).any(axis=1)
    above = (near & (dz > 1e-6)).any(axis=1)
    bottoms = (c[:, 2] - s)[~below]
    flat = 1.0 - float(np.std(bottoms)) / float(s.mean())
    tops = (c[:, 2] + s)[~above]
    mid = (lo[:2] + hi[:2]) / 2.0
    r2 = np.sum((c[~above, :2] - mid) ** 2, axis=1)
    round_ = 0.0
    if tops.size >= 3 and float(np.ptp(r2)) > 0:
        A = np.column_stack([np.ones_like(r2), r2])
        coef, *_ = np.linalg.lstsq(A, tops, rcond=None)
        fit = A @ coef
        ss = float(np.sum((tops - tops.mean()) ** 2))
        if coef[1] < 0 and ss > 0:
            round_ = max(0.0, 1.0 - float(np.sum((tops - fit) ** 2)) / ss)
    return {
        "aspect": width / max(height, 1e-9),
        "base_flatness": max(0.0, flat),
        "top_roundness": round_,
        "size_spread": float(np.std(s) / s.mean()),
        "height_m": height,
        "width_m": width,
    }

"""The local terrain (east, north, up metres from a geodetic origin) <-> WGS84 geocentric (ECEF)
coordinates of DIS, for positions, vectors and Entity State orientations.

Positions go through pymap3d (imported when first needed; it is the ``net`` extra). Local
orientations are (heading, pitch, roll): heading clockwise from north, pitch up, roll right wing
down, the aircraft convention in the north-east-down frame; DIS orientations are psi, theta, phi
of the body axes against the ECEF axes (same Z-Y-X Euler sequence).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dynfx.dis.deadreckon import euler_to_matrix, matrix_to_euler

F64 = NDArray[np.float64]
NPS_ORIGIN = (36.5967, -121.8750, 0.0)  # Naval Postgraduate School, Monterey


def _pymap3d() -> Any:
    try:
        import pymap3d
    except ImportError as exc:  # pragma: no cover - the net extra is installed in dev and CI
        raise ImportError("dynfx.dis.geodesy needs pymap3d: pip install 'dynfx[net]'") from exc
    return pymap3d


@dataclass(frozen=True)
class LocalFrame:
    """A geodetic origin; the terrain's east/north/up metres are measured from it."""

    lat_deg: float = NPS_ORIGIN[0]
    lon_deg: float = NPS_ORIGIN[1]
    alt_m: float = NPS_ORIGIN[2]
    _ecef_to_enu: F64 = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        from dynfx.dis.errors import FieldError

        if not -90.0 <= self.lat_deg <= 90.0:
            raise FieldError(f"LocalFrame.lat_deg: {self.lat_deg} is not a latitude (-90..90)")
        if not -180.0 <= self.lon_deg <= 360.0:
            raise FieldError(f"LocalFrame.lon_deg: {self.lon_deg} is not a longitude")
        lat, lon = np.radians(self.lat_deg), np.radians(self.lon_deg)
        sl, cl, sp, cp = np.sin(lon), np.cos(lon), np.sin(lat), np.cos(lat)
        m = np.array([[-sl, cl, 0.0], [-sp * cl, -sp * sl, cp], [cp * cl, cp * sl, sp]])
        object.__setattr__(self, "_ecef_to_enu", m)

    # ---- positions -------------------------------------------------------------------------

    def to_ecef(self, enu: Any) -> F64:
        """ECEF metres (..., 3) of local east/north/up metres (..., 3)."""
        e = np.asarray(enu, dtype=np.float64)
        x, y, z = _pymap3d().enu2ecef(
            e[..., 0], e[..., 1], e[..., 2], self.lat_deg, self.lon_deg, self.alt_m
        )
        return np.stack([np.asarray(x), np.asarray(y), np.asarray(z)], axis=-1)

    def from_ecef(self, ecef: Any) -> F64:
        """Local east/north/up metres (..., 3) of ECEF metres (..., 3)."""
        p = np.asarray(ecef, dtype=np.float64)
        e, n, u = _pymap3d().ecef2enu(
            p[..., 0], p[..., 1], p[..., 2], self.lat_deg, self.lon_deg, self.alt_m
        )
        return np.stack([np.asarray(e), np.asarray(n), np.asarray(u)], axis=-1)

    # ---- vectors (velocity, acceleration): a rotation only ----------------------------------

    def vector_to_ecef(self, enu: Any) -> F64:
        return np.asarray(enu, dtype=np.float64) @ self._ecef_to_enu

    def vector_from_ecef(self, ecef: Any) -> F64:
        return np.asarray(ecef, dtype=np.float64) @ self._ecef_to_enu.T

    # ---- orientations ----------------------------------------------------------------------

    @property
    def ecef_to_ned(self) -> F64:
        e, n, u = self._ecef_to_enu
        return np.stack([n, e, -u])

    def orientation_to_dis(self, heading_pitch_roll: Any) -> F64:
        """DIS psi, theta, phi (..., 3) of local heading, pitch, roll (..., 3) in radians."""
        ned_to_body = euler_to_matrix(heading_pitch_roll)
        return matrix_to_euler(ned_to_body @ self.ecef_to_ned)

    def orientation_from_dis(self, psi_theta_phi: Any) -> F64:
        """Local heading, pitch, roll (..., 3) of DIS psi, theta, phi (..., 3) in radians."""
        ecef_to_body = euler_to_matrix(psi_theta_phi)
        return matrix_to_euler(ecef_to_body @ self.ecef_to_ned.T)

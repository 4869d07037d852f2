"""The Cloud Modeler on screen (thesis IV.B.5, appendix A): a :class:`~dynfx.viewer.shell.Tool`.

The logic (key sequences, the design, undo, writing the file) is :class:`dynfx.clouds.modeler.Modeler`;
this module forwards keys to it and to the mouse eye, shows every parameter at all times, and draws
the design: the puffs with :class:`~dynfx.viewer.puffs.PuffField`, the stratus layer and the fog with
:mod:`dynfx.viewer.atmosphere`. ``tab`` shows or hides a mouse panel with the same controls.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from dynfx.clouds.cloudfile import CloudDesign
from dynfx.clouds.distributions import Distribution
from dynfx.clouds.modeler import PUFF_COUNTS, SCALES, Modeler
from dynfx.viewer.atmosphere import StratusNode, apply_atmosphere
from dynfx.viewer.eye import EyeParams, EyeState, MouseEye
from dynfx.viewer.shell import Tool, ViewerApp

CLOUD_BASE_M = 300.0  # the lowest puff's bottom floats this high above the ground
FOV_DEG = 60.0
PANEL_KEY = "tab"
PANEL_LEFT = 0.45  # the panel covers the window right of this x (-1..1); the mouse eye ignores it

# The mouse panel: (label, [(button text, key sequence)]). Every sequence is one of the modeler's.
PANEL: list[tuple[str, list[tuple[str, str]]]] = [
    (
        "ambient R G B",
        [
            ("R-", "r a -"),
            ("R+", "r a +"),
            ("G-", "g a -"),
            ("G+", "g a +"),
            ("B-", "b a -"),
            ("B+", "b a +"),
        ],
    ),
    (
        "diffuse R G B",
        [
            ("R-", "r d -"),
            ("R+", "r d +"),
            ("G-", "g d -"),
            ("G+", "g d +"),
            ("B-", "b d -"),
            ("B+", "b d +"),
        ],
    ),
    ("opacity", [("-", "t -"), ("+", "t +"), ("texture", "o"), ("base-", "k -"), ("base+", "k +")]),
    (
        "sun ambient",
        [
            ("R-", "l r m -"),
            ("R+", "l r m +"),
            ("G-", "l g m -"),
            ("G+", "l g m +"),
            ("B-", "l b m -"),
            ("B+", "l b m +"),
        ],
    ),
    (
        "sun colour",
        [
            ("R-", "l r h -"),
            ("R+", "l r h +"),
            ("G-", "l g h -"),
            ("G+", "l g h +"),
            ("B-", "l b h -"),
            ("B+", "l b h +"),
        ],
    ),
    ("sun quadrant", [("-", "l p -"), ("+", "l p +")]),
    (
        "model ambient",
        [
            ("R-", "r y -"),
            ("R+", "r y +"),
            ("G-", "g y -"),
            ("G+", "g y +"),
            ("B-", "b y -"),
            ("B+", "b y +"),
        ],
    ),
    (
        "puffs",
        [(str(PUFF_COUNTS[i]), f"c f{i + 1}") for i in (0, 3, 5, 7, 9)],
    ),
    ("scale", [(f"{SCALES[i]:g}", f"s f{i + 1}") for i in (0, 3, 5, 7, 9)]),
    (
        "distribution",
        [("uni 4x3", "u 4 f3"), ("norm 3", "n f3"), ("norm 10", "n f10"), ("sym 10", "z f10")],
    ),
    (
        "stratus",
        [
            ("on/off", "x o"),
            ("down", "x m -"),
            ("up", "x m +"),
            ("thin", "x k -"),
            ("thick", "x k +"),
        ],
    ),
    (
        "presets",
        [("humilis", "p 1"), ("congestus", "p 2"), ("strato", "p 3"), ("field", "p 4")]
        + [("<", "p -"), (">", "p +")],
    ),
    ("file", [("undo", "backspace"), ("write", "w"), ("form", "f")]),
]


def frame_eye(design: CloudDesign) -> EyeState:
    """An eye south of the cloud, level with its centre, far enough to see all of it. A
    fair-weather field is seen as from the ground: from below its bases, looking up at them."""
    centres, sizes = design.puffs()
    z0 = cloud_altitude(design)
    half = np.abs(centres).max(axis=0) + float(sizes.max())
    if design.distribution is Distribution.FAIR_WEATHER:
        base = z0 - half[2]
        eye_z = max(40.0, base - 120.0)
        dist = 0.7 * float(half[0]) / math.tan(math.radians(FOV_DEG / 2)) + float(half[1])
        pitch = math.degrees(math.atan2(z0 - eye_z, dist))
        return EyeState(pos=(0.0, -dist, eye_z), heading=0.0, pitch=pitch, speed=0.0)
    radius = float(max(half[0], half[2] * 16 / 9))
    dist = radius / math.tan(math.radians(FOV_DEG / 2)) * 1.15 + float(half[1])
    return EyeState(pos=(0.0, -dist, z0), heading=0.0, pitch=0.0, speed=0.0)


def cloud_altitude(design: CloudDesign) -> float:
    centres, sizes = design.puffs()
    return CLOUD_BASE_M + float(sizes.max()) - float(centres[:, 2].min())


class CloudModelerTool(Tool):
    title = "dynfx Cloud Modeler"
    stats_key = "q"

    def __init__(
        self,
        path: Path | None,
        design: CloudDesign | None = None,
        eye: EyeState | None = None,
        panel: bool | None = None,
        resolution: float = 0.5,
    ) -> None:
        self.modeler = Modeler(path, design)
        self.resolution = resolution  # the puffs' share of the window's resolution
        self.low_pass: Any = None
        self._fixed_eye = eye
        self._panel_wanted = panel
        self.app: ViewerApp | None = None
        self.puffs: Any = None
        self.stratus: StratusNode | None = None
        self.sky: Any = None
        self._centres: npt.NDArray[np.float64] = np.zeros((0, 3))
        self._sizes: npt.NDArray[np.float64] = np.zeros(0)
        self._shades: npt.NDArray[np.float64] = np.zeros(0)
        self._normals: npt.NDArray[np.float64] | None = None
        self._shown: CloudDesign | None = None
        self.visibility = 0.0
        self.panel: Any = None
        self.messages: list[str] = []

    # ----- setup ------------------------------------------------------------------------------
    def setup(self, app: ViewerApp) -> None:
        from dynfx.viewer.puffs import load_puff_texture

        self.app = app
        lens = app.base.camLens
        lens.setFov(FOV_DEG)
        lens.setNearFar(0.5, 250_000.0)
        # near puffs: bilinear filtering looks the same as trilinear and draws ~30 % faster
        self.texture = load_puff_texture(mipmaps=False)
        if self.resolution < 1.0:
            from dynfx.viewer.puffs import LowResolutionPass

            self.low_pass = LowResolutionPass(app.base, self.resolution)
        d = self.modeler.design
        start = self._fixed_eye or frame_eye(d)
        self.eye = MouseEye(start, self._eye_params(d))
        self._auto_framed = self._fixed_eye is None
        self.stratus = StratusNode(app.render, d.atmosphere)
        from dynfx.clouds.puff import sun_direction
        from dynfx.viewer.sky import SkyNode

        # after the low-resolution pass: the sky is drawn by the main camera only
        self.sky = SkyNode(app.base, sun_direction(d.light.quadrant), d.atmosphere)
        self._rebuild()
        want_panel = (
            self._panel_wanted if self._panel_wanted is not None else not app.options.offscreen
        )
        if want_panel:
            self.toggle_panel()

    @staticmethod
    def _eye_params(design: CloudDesign) -> EyeParams:
        # speeds scale with the puffs so that a big cloud is as quick to fly round as a small one
        k = max(design.scale / 10.0, 1.0)
        return EyeParams(accel=20.0 * k, max_speed=400.0 * k, speed_step=10.0 * k, climb_step=50.0)

    def _rebuild(self) -> None:
        from dynfx.viewer.puffs import PuffField

        assert self.app is not None
        d = self.modeler.design
        if self.puffs is None or self.puffs.form != d.form:
            if self.puffs is not None:
                self.puffs.remove()
            self.puffs = PuffField(
                self.app.render, max(d.puff_count, 256), self.texture, form=d.form
            )
            if self.low_pass is not None:
                self.low_pass.attach(self.puffs)
        centres, sizes = d.puffs()
        self._centres = centres + np.array([0.0, 0.0, cloud_altitude(d)])
        self._sizes = sizes
        self._shades = d.puff_shades()
        self._normals = d.puff_normals() if d.is_natural else None
        shape_changed = self._shown is None or (
            (
                self._shown.puff_count,
                self._shown.distribution,
                self._shown.rows,
                self._shown.depth,
                self._shown.scale,
                self._shown.seed,
            )
            != (d.puff_count, d.distribution, d.rows, d.depth, d.scale, d.seed)
        )
        if shape_changed:
            self.eye.params = self._eye_params(d)
            if self._fixed_eye is None:
                self.eye.start = frame_eye(d)  # where `home` goes
            if self._auto_framed:
                self.eye.state = self.eye.start
        assert self.stratus is not None
        self.stratus.update(d.atmosphere)
        from dynfx.clouds.puff import sun_direction

        if self.sky is not None:
            self.sky.set_sun(sun_direction(d.light.quadrant))
        self._shown = d

    # ----- the mouse panel --------------------------------------------------------------------
    def toggle_panel(self) -> None:
        if self.panel is not None:
            if self.panel.isHidden():
                self.panel.show()
            else:
                self.panel.hide()
            return
        self.panel = self._make_panel()

    def _make_panel(self) -> Any:
        from direct.gui.DirectGui import DirectButton, DirectFrame, DirectLabel

        assert self.app is not None
        base = self.app.base
        frame = DirectFrame(
            parent=base.a2dTopRight,
            frameColor=(0, 0, 0, 0.45),
            frameSize=(-1.0, 0.0, -0.09 * len(PANEL) - 0.06, 0.0),
            pos=(-0.02, 0, -0.42),
        )
        self.panel_buttons: dict[str, Any] = {}
        for r, (label, buttons) in enumerate(PANEL):
            z = -0.07 - 0.09 * r
            DirectLabel(
                parent=frame,
                text=label,
                scale=0.035,
                pos=(-0.98, 0, z),
                text_align=0,
                text_fg=(1, 1, 1, 1),
                frameColor=(0, 0, 0, 0),
            )
            x = -0.64
            for text, seq in buttons:
                width = 0.0155 * len(text) + 0.03
                b = DirectButton(
                    parent=frame,
                    text=text,
                    scale=0.032,
                    pos=(x + width / 2, 0, z),
                    command=self.press_sequence,
                    extraArgs=[seq],
                    pad=(0.2, 0.15),
                )
                self.panel_buttons[f"{label}:{text}"] = b
                x += width + 0.012
        return frame

    def press_sequence(self, seq: str) -> None:
        """A panel button: the same keys a person would press, delivered next frame."""
        assert self.app is not None
        for key in seq.split():
            self.app.send_key(key)

    # ----- the frame ----------------------------------------------------------------------------
    def on_key(self, key: str) -> None:
        if key == PANEL_KEY:
            self.toggle_panel()
            return
        if key in ("mouse1", "mouse3") and self._mouse_on_panel():
            return  # a click on the panel is not an accelerator press
        if self.eye.on_key(key):
            self._auto_framed = False
            return
        fb = self.modeler.press(key)
        if fb.message:
            self.messages.append(fb.message)
            assert self.app is not None
            self.app.message(fb.message)

    def _mouse_on_panel(self) -> bool:
        assert self.app is not None
        xy = self.app.mouse_xy()
        return bool(
            self.panel is not None and not self.panel.isHidden() and xy and xy[0] > PANEL_LEFT
        )

    def simulate(self, t: float, dt: float) -> None:
        assert self.app is not None
        mouse = (
            None if self.app.options.offscreen or self._mouse_on_panel() else self.app.mouse_xy()
        )
        before = self.eye.state
        self.eye.step(dt, mouse)
        if self.eye.state.pos != before.pos or self.eye.state.heading != before.heading:
            self._auto_framed = False

    def sync(self) -> None:
        assert self.app is not None
        d = self.modeler.design
        if d is not self._shown:
            self._rebuild()
        self.eye.apply(self.app.camera)
        self.puffs.update(
            self._centres,
            self._sizes,
            d.material,
            d.light,
            eye=self.eye.state.pos,
            shades=self._shades,
            normals=self._normals,
        )
        self.visibility = apply_atmosphere(self.app, d.atmosphere, self.eye.state.pos[2])

    def hud_lines(self) -> list[str]:
        return [
            *self.modeler.status_lines(),
            self.eye.line() + f"   visibility {self.visibility:,.0f} m",
            "mouse: turn, left/right button faster/slower   tab: panel   q: statistics   escape: exit",
        ]

    def counts(self) -> dict[str, int]:
        stratus = self.stratus.triangle_count if self.stratus is not None else 0
        puffs = self.puffs.count if self.puffs is not None else 0
        tris = self.puffs.triangle_count if self.puffs is not None else 0
        return {"puffs": puffs, "triangles": tris + stratus}

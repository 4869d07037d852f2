"""Screenshots: the frame a window holds, written as PNG at once or on a background thread."""

from __future__ import annotations

import os
import sys
import threading
from pathlib import Path
from typing import Any

import pytest

from dynfx.errors import UserError

pytest.importorskip("panda3d")

from dynfx.viewer.screenshots import Screenshots  # noqa: E402


class FakeWindow:
    """A GraphicsOutput whose last frame is a 4x3 red picture (or none at all)."""

    def __init__(self, drawn: bool = True) -> None:
        self.drawn = drawn

    def getScreenshot(self) -> Any:  # noqa: N802 - Panda3D's name
        from panda3d.core import Texture

        if not self.drawn:
            return None
        tex = Texture("frame")
        tex.setup2dTexture(4, 3, Texture.T_unsigned_byte, Texture.F_rgb8)
        tex.setRamImage(bytes([0, 0, 255] * 12))  # Panda3D keeps BGR
        return tex


def red(path: Path) -> bool:
    from PIL import Image

    img = Image.open(path).convert("RGB")
    return img.size == (4, 3) and img.getpixel((1, 1)) == (255, 0, 0)


def test_a_screenshot_is_written_at_once_into_new_folders(tmp_path: Path) -> None:
    shots = Screenshots()
    path = shots.save(FakeWindow(), tmp_path / "a" / "b" / "now.png")
    assert path == tmp_path / "a" / "b" / "now.png" and red(path)


def test_background_writes_are_there_after_join(tmp_path: Path) -> None:
    shots = Screenshots()
    paths = [shots.save(FakeWindow(), tmp_path / f"s{i}.png", wait=False) for i in range(3)]
    shots.join()
    assert all(red(p) for p in paths)


def test_a_frame_that_cannot_be_read_is_a_user_error(tmp_path: Path) -> None:
    with pytest.raises(UserError, match="could not read the frame"):
        Screenshots().save(FakeWindow(drawn=False), tmp_path / "x.png")


def test_a_failed_background_write_is_reported_by_join(tmp_path: Path) -> None:
    (tmp_path / "taken.png").mkdir()  # a folder where the file should go
    shots = Screenshots()
    shots.save(FakeWindow(), tmp_path / "taken.png", wait=False)
    with pytest.raises(UserError, match="could not write screenshot"):
        shots.join()
    with pytest.raises(UserError, match="could not write screenshot"):
        Screenshots().save(FakeWindow(), tmp_path / "taken.png")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="a thread's own nice value")
def test_a_background_encoding_yields_to_the_frames() -> None:
    # on two cores the encoding took a core from the renderer: it runs at the lowest priority
    from dynfx.viewer.screenshots import yield_to_the_frames

    seen: list[int] = []

    def aside() -> None:
        yield_to_the_frames()
        seen.append(os.getpriority(os.PRIO_PROCESS, threading.get_native_id()))

    t = threading.Thread(target=aside)
    t.start()
    t.join()
    assert seen == [19]
    assert os.getpriority(os.PRIO_PROCESS, threading.get_native_id()) < 19  # the caller's kept

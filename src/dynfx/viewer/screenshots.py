"""Screenshots: the last drawn frame of a window or offscreen buffer, saved as PNG.

The frame is copied at once; the PNG is encoded there and then, or on a background thread so that a
tool photographing a live exercise does not stall its frame (:meth:`Screenshots.join` waits for
those files and reports the first that could not be written).
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any

from dynfx.errors import UserError


class Screenshots:
    """Saves frames of a Panda3D ``GraphicsOutput`` (``base.win``) and keeps track of the writes."""

    def __init__(self) -> None:
        self._writers: list[threading.Thread] = []
        self._failed: list[Path] = []

    def save(self, window: Any, path: Path | str, wait: bool = True) -> Path:
        """Save ``window``'s last rendered frame as PNG at ``path`` (parent folders are made).

        ``wait=False`` copies the frame now and encodes the PNG on a background thread.
        """
        from panda3d.core import Filename, PNMImage

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tex = window.getScreenshot()
        image = PNMImage()
        if tex is None or not tex.store(image):
            raise UserError(f"could not read the frame for screenshot {path}")
        name = Filename.fromOsSpecific(str(path.resolve()))

        def write() -> None:
            if not image.write(name):
                self._failed.append(path)

        if wait:
            write()
            if self._failed:
                raise UserError(f"could not write screenshot {path}")
        else:
            thread = threading.Thread(target=write, name=f"screenshot {path.name}")
            thread.start()
            self._writers.append(thread)
        return path

    def join(self) -> None:
        """Wait for every background write; raise :class:`UserError` if one failed."""
        for thread in self._writers:
            thread.join()
        self._writers.clear()
        if self._failed:
            raise UserError(f"could not write screenshot {self._failed[0]}")

"""Screenshots: the last drawn frame of a window or offscreen buffer, saved as PNG.

The frame is copied at once; it is converted and encoded as PNG there and then, or on a
background thread, at the lowest priority, so that a tool photographing a live exercise does not
stall its frames (:meth:`Screenshots.join` waits for those files and reports the first that could
not be written).
"""

from __future__ import annotations

import contextlib
import os
import threading
from pathlib import Path
from typing import Any

from dynfx.errors import UserError


def yield_to_the_frames() -> None:
    """Lower the calling thread's priority as far as it goes (Linux: a thread's own nice value):
    a background PNG encoding then takes only the processor time the frames leave. On two cores
    it otherwise takes one from the renderer's threads, and the next frames draw up to twice as
    slowly. Where threads have no priority of their own this does nothing."""
    # not Linux, or not allowed: it encodes at the usual priority
    with contextlib.suppress(AttributeError, OSError):
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), 19)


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
        tex = window.getScreenshot()  # the frame's pixels, copied: the rest can wait
        if tex is None or not tex.hasRamImage():
            raise UserError(f"could not read the frame for screenshot {path}")
        name = Filename.fromOsSpecific(str(path.resolve()))

        def write() -> None:
            image = PNMImage()
            if not tex.store(image) or not image.write(name):
                self._failed.append(path)

        if wait:
            write()
            if self._failed:
                raise UserError(f"could not write screenshot {path}")
        else:

            def write_aside() -> None:
                yield_to_the_frames()
                write()

            thread = threading.Thread(target=write_aside, name=f"screenshot {path.name}")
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

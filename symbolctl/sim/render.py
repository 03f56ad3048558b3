"""Offscreen PNG snapshots of the cell (MuJoCo's renderer on EGL, OSMesa or GLFW, as MUJOCO_GL says).

Where no GL backend works, `NoGLBackendError` says why, so a caller can report "skipped: no GL
backend" and carry on. That is: `MUJOCO_GL` disables GL, or creating the GL context fails as
MuJoCo's backends fail, with ImportError or OSError (the backend's library or its Python binding
is missing), RuntimeError (EGL/OSMesa cannot make a context), a PyOpenGL error (a GL function
missing), or `mujoco.FatalError` (MuJoCo found no usable GL context). Any other error, such as a
frame larger than the model's offscreen buffer, is a real error and propagates.
"""

from __future__ import annotations

import os
import struct
import zlib
from typing import Any

import mujoco
import numpy as np

from symbolctl.errors import SymbolctlError
from symbolctl.files import write_atomic

# A view of the whole cell from behind the robot on its right, above the table.
CAMERA_LOOKAT = (0.3, 0.1, 0.25)
CAMERA_DISTANCE = 1.8
CAMERA_AZIMUTH = 55.0
CAMERA_ELEVATION = -28.0


class NoGLBackendError(SymbolctlError):
    """No OpenGL backend could be set up for offscreen rendering."""


_GL_DISABLED = ("disable", "disabled", "off", "false", "0")  # MuJoCo's own spellings of "no GL"


def _is_missing_gl_backend(exc: BaseException) -> bool:
    """Whether an error from creating MuJoCo's renderer means that no GL backend works (module docstring)."""
    if isinstance(exc, (ImportError, OSError, RuntimeError, mujoco.FatalError)):
        return True
    return type(exc).__module__.split(".")[0] == "OpenGL"  # PyOpenGL's errors (NullFunctionError, GLError)


class Snapshotter:
    """Renders frames of a model; the GL context is made at the first frame and kept."""

    def __init__(self, model: mujoco.MjModel, width: int = 640, height: int = 480) -> None:
        self.model = model
        self.width = width
        self.height = height
        self._renderer: Any = None
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.lookat[:] = CAMERA_LOOKAT
        self.camera.distance = CAMERA_DISTANCE
        self.camera.azimuth = CAMERA_AZIMUTH
        self.camera.elevation = CAMERA_ELEVATION

    def image(self, data: mujoco.MjData) -> np.ndarray:
        """The current frame as an (height, width, 3) uint8 array.

        Raises:
            NoGLBackendError: no GL backend (names `MUJOCO_GL` and the reason).
        """
        if self._renderer is None:
            backend = os.environ.get("MUJOCO_GL", "default")
            if backend.lower().strip() in _GL_DISABLED:
                raise NoGLBackendError(f"no GL backend for offscreen rendering (MUJOCO_GL={backend}): disabled")
            try:
                self._renderer = mujoco.Renderer(self.model, self.height, self.width)
            except Exception as exc:
                if not _is_missing_gl_backend(exc):
                    raise
                reason = " ".join(str(exc).split()) or type(exc).__name__
                raise NoGLBackendError(f"no GL backend for offscreen rendering (MUJOCO_GL={backend}): "
                                       f"{reason}") from None
        self._renderer.update_scene(data, camera=self.camera)
        return np.asarray(self._renderer.render(), dtype=np.uint8)

    def save(self, data: mujoco.MjData, path: str | os.PathLike[str]) -> None:
        """Render the current frame into a PNG at `path` (atomically)."""
        write_atomic(path, png_bytes(self.image(data)))

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def png_bytes(rgb: np.ndarray) -> bytes:
    """A minimal, deterministic PNG (8-bit RGB, no filtering) of an (H, W, 3) uint8 image."""
    rgb = np.ascontiguousarray(rgb, dtype=np.uint8)
    h, w, _ = rgb.shape
    raw = np.concatenate([np.zeros((h, 1), dtype=np.uint8), rgb.reshape(h, w * 3)], axis=1).tobytes()

    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b"")

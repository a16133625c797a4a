"""The render engines the cameras draw with, and the display GL needs.

Two engines, named as Drake's ``CameraConfig.renderer_class`` names them:

- ``RenderEngineGl`` (the default): Drake's OpenGL engine. It draws through
  GLX, so it needs an X display; on a headless machine ``ensure_display``
  starts a virtual one (Xvfb) for this process. Measured here (2 cores,
  Mesa llvmpipe, plant and 7 cameras at 320 x 240): 1.7 simulated seconds
  a wall second, against 0.6 with VTK.
- ``RenderEngineVtk``: Drake's VTK engine, headless through EGL, no display
  needed; slower here because every frame pays llvmpipe a fixed ~2.5 ms.

The two light and shade the robots differently, so a model learned with
one does not recall images drawn by the other.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import signal
import subprocess

from pydrake.geometry import (
    MakeRenderEngineGl,
    MakeRenderEngineVtk,
    RenderEngineGlParams,
    RenderEngineVtkParams,
    Rgba,
)

RENDERERS = ("RenderEngineGl", "RenderEngineVtk")
_PR_SET_PDEATHSIG = 1
_xvfb = None


class DisplayError(RuntimeError):
    """No X display for RenderEngineGl, and none could be started."""


def _die_with_parent():
    # Xvfb must outlive every GL call of this process, static destructors
    # at exit included (stopping it from atexit makes Xlib abort the exit
    # with status 1): the kernel stops it once this process is gone.
    ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG,
                                            signal.SIGTERM)


def ensure_display() -> str:
    """The X display RenderEngineGl will use: $DISPLAY if set, else a
    virtual one started now (Xvfb, no TCP listener, stopped at exit)."""
    global _xvfb
    if os.environ.get("DISPLAY"):
        return os.environ["DISPLAY"]
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        raise DisplayError(
            "camera.renderer_class RenderEngineGl needs an X display: "
            "DISPLAY is not set and Xvfb is not installed (apt-get install "
            "xvfb; scripts/setup.sh does), or use renderer_class: "
            "RenderEngineVtk")
    read_end, write_end = os.pipe()
    # -displayfd: Xvfb picks a free display number and writes it back.
    _xvfb = subprocess.Popen(
        [xvfb, "-displayfd", str(write_end), "-nolisten", "tcp",
         "-screen", "0", "64x64x24"], pass_fds=(write_end,),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        preexec_fn=_die_with_parent)
    os.close(write_end)
    with os.fdopen(read_end) as pipe:
        number = pipe.readline().strip()
    if not number:
        raise DisplayError(f"Xvfb ({xvfb}) did not start")
    os.environ["DISPLAY"] = f":{number}"
    return os.environ["DISPLAY"]


def make_render_engine(renderer_class: str, background_rgb):
    """A new render engine of ``renderer_class`` (see ``RENDERERS``)
    clearing to ``background_rgb`` (0-1)."""
    if renderer_class not in RENDERERS:
        raise ValueError(f"camera.renderer_class must be one of "
                         f"{RENDERERS}, not {renderer_class!r}")
    # llvmpipe's worker threads cost more than they save at these image
    # sizes, and they take the core a second worker process would use
    # (docs/performance.md). Mesa reads it when the engine makes its
    # context, so it is set before.
    os.environ.setdefault("LP_NUM_THREADS", "0")
    if renderer_class == "RenderEngineGl":
        ensure_display()
        return MakeRenderEngineGl(RenderEngineGlParams(
            default_clear_color=Rgba(*background_rgb, 1.0)))
    return MakeRenderEngineVtk(RenderEngineVtkParams(
            default_clear_color=list(background_rgb)))

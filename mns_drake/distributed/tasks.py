"""What a task run on a worker hands back: ``{"ok": True, ...}``, or the
failure it caught (``failure``), so that one failed run or shard is
reported beside the others instead of stopping them."""

from __future__ import annotations

import traceback


def failure(error: BaseException, *, where: str = "") -> dict:
    """``{"ok": False, "error", "traceback"}`` of a caught ``error``: its
    type and first line (prefixed by ``where``), and the traceback."""
    line = str(error).splitlines()[0] if str(error) else type(error).__name__
    return {"ok": False, "error": f"{where}{type(error).__name__}: {line}",
            "traceback": traceback.format_exc()}

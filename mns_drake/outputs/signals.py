"""The areas' logged signals: ``signals.npz`` of a run and ``mns-drake
plot``.

Every phase's logged output ports (``Scenario.log_signals`` picks the
areas' ones) are saved as ``PHASE/SYSTEM.PORT/t`` (sample times, s) and
``PHASE/SYSTEM.PORT/x`` (samples x port size) entries, beside
``PHASE/truth`` (the joint-based primitives, frames, n x 2) and ``fps``.
"""

from __future__ import annotations

import io
import pathlib

import numpy as np

from mns_drake.persistence import check_out_file, write_atomically

PHASE_ORDER = ("babbling", "association", "recall")


def save_signals(path, phases: dict, fps: float) -> None:
    """``phases``: phase -> (signals name -> (t, x), truth [(start, end)])."""
    arrays = {"fps": np.array(fps)}
    for phase, (signals, truth) in phases.items():
        for name, (t, x) in signals.items():
            arrays[f"{phase}/{name}/t"] = t
            arrays[f"{phase}/{name}/x"] = x
        arrays[f"{phase}/truth"] = np.array(truth, int).reshape(-1, 2)
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    write_atomically(path, buffer.getvalue())


def load_signals(path) -> tuple[dict, dict, float]:
    """(phase -> name -> (t, x), phase -> truth, fps) of a signals file."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"'{path}' does not exist (not a run "
                                "folder, or a run before signals were "
                                "saved)")
    signals, truth = {}, {}
    with np.load(path, allow_pickle=False) as archive:
        fps = float(archive["fps"])
        for key in archive.files:
            parts = key.split("/")
            if len(parts) == 2 and parts[1] == "truth":
                truth[parts[0]] = archive[key]
            elif len(parts) == 3 and parts[2] == "t":
                signals.setdefault(parts[0], {})[parts[1]] = (
                    archive[key], archive[f"{parts[0]}/{parts[1]}/x"])
    return signals, truth, fps


def plot_signals(run_dir, names, *, phase: str | None = None,
                 out=None) -> pathlib.Path:
    """Draws signals ``names`` (``SYSTEM.PORT``) of a run against time, the
    true primitives shaded, into ``out`` (default RUN_DIR/figures/
    plot_PHASE.png). Without ``phase``, each signal's first phase that has
    it. Raises KeyError naming an unknown signal and those there are."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run_dir = pathlib.Path(run_dir)
    if out is not None:
        out = check_out_file(out)
    signals, truth, fps = load_signals(run_dir / "signals.npz")
    if phase is not None and phase not in signals:
        raise KeyError(f"phase '{phase}' is not in this run (it has "
                       f"{', '.join(signals)})")
    chosen = []
    for name in names:
        phases = [phase] if phase else [p for p in PHASE_ORDER
                                        if p in signals]
        found = [p for p in phases if name in signals[p]]
        if not found:
            there = sorted({n for p in phases for n in signals[p]})
            raise KeyError(f"no signal '{name}' (there are: "
                           f"{', '.join(there)})")
        chosen.append((found[0], name))
    fig, axes = plt.subplots(len(chosen), 1, sharex=False, squeeze=False,
                             figsize=(11, 2.4 * len(chosen)))
    for ax, (p, name) in zip(axes[:, 0], chosen):
        t, x = signals[p][name]
        for start, end in truth.get(p, []):
            ax.axvspan(start / fps, end / fps, color="tab:green", alpha=0.15,
                       lw=0)
        lines = ax.plot(t, x, lw=0.8)
        positive = x[x > 0]
        # A ratio like zeta spans decades: show them.
        if np.all(x >= 0) and len(positive) and \
                positive.max() > 1e3 * positive.min():
            ax.set_yscale("log")
        if 1 < x.shape[1] <= 6:
            ax.legend(lines, [f"[{i}]" for i in range(x.shape[1])],
                      fontsize=7, loc="upper right", ncol=x.shape[1])
        ax.set_ylabel(name, fontsize=8)
        ax.set_title(f"{p}: {name} (shaded: true primitives)", fontsize=9)
    axes[-1, 0].set_xlabel("time (s)")
    fig.tight_layout()
    if out is None:
        out = check_out_file(run_dir / "figures" / f"plot_{chosen[0][0]}.png",
                             option="the plot")
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out

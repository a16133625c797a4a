"""The areas' logged signals: ``signals.npz`` of a run and ``mns-drake
plot``.

Every phase's logged output ports (``Scenario.log_signals`` picks the
areas' ones) are saved as ``PHASE/SYSTEM.PORT/t`` (sample times, s) and
``PHASE/SYSTEM.PORT/x`` (samples x port size) entries, beside
``PHASE/truth`` (the joint-based primitives, frames, n x 2) and ``fps``.
"""

from __future__ import annotations

import fnmatch
import io
import json
import pathlib

import numpy as np

from mns_drake.areas.events import event_view
from mns_drake.persistence import (
    check_out_file,
    load_model,
    write_atomically,
)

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


# The components that hold a motor class (``plot`` labels each with its
# action), by fnmatch pattern of the signal and the component's field.
MOTOR_CLASS_FIELDS = (
    ("f5.motor_class", None), ("f5.executed_class", None),
    ("*.motor_segment", "motor_class"), ("*.learned_pair", "motor_class"),
    ("pf.recall_*", "response"), ("aip.recall_*", "response"))


def component_names(signal: str, width: int) -> list[str]:
    """The names of signal ``signal``'s components: its event vector's
    fields (``areas/events.py``), else [0], [1], ..."""
    view = event_view(signal)
    if view is not None and len(view.get_fields()) == width:
        return list(view.get_fields())
    return [f"[{i}]" for i in range(width)]


def motor_class_component(signal: str, names: list[str]) -> int | None:
    """The index of ``signal``'s component that holds a motor class."""
    for pattern, field in MOTOR_CLASS_FIELDS:
        if fnmatch.fnmatchcase(signal, pattern):
            if field is None:
                return 0 if len(names) == 1 else None
            return names.index(field) if field in names else None
    return None


def class_changes(t, values, class_names: dict) -> list:
    """(time, class, label) wherever ``values`` turns to a motor class
    (>= 0), labelled by its action (``class_names``: class -> label)."""
    changes, last = [], None
    for time, v in zip(t, values):
        c = int(round(v))
        if c != last and c >= 0:
            changes.append((float(time), c, class_names.get(c, str(c))))
        last = c
    return changes


def run_class_names(run_dir) -> dict:
    """Motor class -> its action's label, from the run's report (a full
    run) or model file; {} when neither has them."""
    run_dir = pathlib.Path(run_dir)
    report = run_dir / "report.json"
    if report.is_file():
        names = json.loads(report.read_text()).get("f5", {}).get(
            "class_names")
        if names:
            return {int(c): n for c, n in names.items()}
    if (run_dir / "model.npz").is_file():
        learned, _ = load_model(run_dir / "model.npz")
        return {int(c): n for c, n in
                (learned.get("f5_class_names") or {}).items()}
    return {}


def plot_signals(run_dir, names, *, phase: str | None = None,
                 out=None) -> pathlib.Path:
    """Draws signals ``names`` (``SYSTEM.PORT``) of a run against time, the
    true primitives shaded, into ``out`` (default RUN_DIR/figures/
    plot_PHASE.png). Without ``phase``, each signal's first phase that has
    it. An event vector's components are named by its fields, a motor
    class by its action. Raises KeyError naming an unknown signal and
    those there are."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run_dir = pathlib.Path(run_dir)
    if out is not None:
        out = check_out_file(out)
    signals, truth, fps = load_signals(run_dir / "signals.npz")
    chosen = _chosen(signals, names, phase)
    classes = run_class_names(run_dir)
    fig, axes = plt.subplots(len(chosen), 1, sharex=False, squeeze=False,
                             figsize=(11, 2.4 * len(chosen)))
    for ax, (p, name) in zip(axes[:, 0], chosen):
        t, x = signals[p][name]
        for start, end in truth.get(p, []):
            ax.axvspan(start / fps, end / fps, color="tab:green", alpha=0.15,
                       lw=0)
        _draw(ax, name, t, x, classes)
        ax.set_title(f"{p}: {name} (shaded: true primitives)", fontsize=9)
    axes[-1, 0].set_xlabel("time (s)")
    fig.tight_layout()
    if out is None:
        out = check_out_file(run_dir / "figures" / f"plot_{chosen[0][0]}.png",
                             option="the plot")
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _chosen(signals, names, phase) -> list:
    """(phase, name) of each signal asked for (see ``plot_signals``)."""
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
    return chosen


def _draw(ax, name, t, x, classes) -> None:
    lines = ax.plot(t, x, lw=0.8)
    positive = x[x > 0]
    # A ratio like zeta spans decades: show them.
    if np.all(x >= 0) and len(positive) and \
            positive.max() > 1e3 * positive.min():
        ax.set_yscale("log")
    fields = component_names(name, x.shape[1])
    if 1 < x.shape[1] <= 6:
        ax.legend(lines, fields, fontsize=7, loc="upper right",
                  ncol=x.shape[1])
    k = motor_class_component(name, fields)
    if k is not None:
        for time, c, label in class_changes(t, x[:, k], classes):
            ax.annotate(label, (time, c), fontsize=6, rotation=45,
                        xytext=(2, 2), textcoords="offset points")
    ax.set_ylabel(name, fontsize=8)

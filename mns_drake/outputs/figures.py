"""The run's figures (matplotlib, headless)."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def png(figure, kwargs: dict) -> bytes:
    """The PNG file ``figure`` (one of this module's) draws of
    ``kwargs``: a figure drawn beside a run's phases, on a worker, is
    written by the run (``shards.Beside``)."""
    buffer = io.BytesIO()
    figure(buffer, **kwargs)
    return buffer.getvalue()


def significance_figure(path, *, view, times, zeta, smoothed, tau, tau_end,
                        look_ahead, true_segments, found_segments, fps):
    """The significance ratio of one view, raw and smoothed (as
    segmentation sees it), with the true primitives shaded and the found
    boundaries marked (the paper's Figs 10-11)."""
    fig, ax = plt.subplots(figsize=(12, 3.2))
    for s, e in true_segments:
        ax.axvspan(s / fps, e / fps, color="tab:green", alpha=0.18, lw=0)
    for s, e in found_segments:
        ax.axvline(s / fps, color="tab:blue", lw=0.8)
        ax.axvline(e / fps, color="tab:red", lw=0.8, ls="--")
    ax.semilogy(times, np.maximum(zeta, 1e-6), color="0.6", lw=0.6,
                label="zeta (Eq 13)")
    ax.semilogy(np.asarray(times) - look_ahead / fps,
                np.maximum(smoothed, 1e-6), color="black", lw=0.8,
                label="smoothed")
    ax.axhline(tau, color="tab:orange", lw=1, label=f"tau = {tau}")
    ax.axhline(tau_end, color="tab:purple", lw=1, ls=":",
               label=f"tau_end = {tau_end}")
    ax.set_ylim(1e-5, max(10.0, float(np.nanmax(np.minimum(zeta, 1e6)))))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("significance ratio")
    ax.set_title(f"{view}: significance ratio; shaded: joint-based truth; "
                 "blue/red: found starts/ends")
    ax.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def vigilance_figure(path, sweep):
    """Compression ratio and generalisation error against vigilance, and
    the number of nodes (the paper's Fig 13)."""
    rho = [r["vigilance"] for r in sweep]
    fig, (ax1, ax3) = plt.subplots(1, 2, figsize=(10, 3.5))
    ax1.plot(rho, [r["compression_ratio"] for r in sweep], "o-",
             color="tab:blue")
    ax1.set_xlabel("vigilance")
    ax1.set_ylabel("compression ratio (samples / nodes)", color="tab:blue")
    ax2 = ax1.twinx()
    ax2.plot(rho, [r["generalization_error"] for r in sweep], "s--",
             color="tab:red")
    ax2.set_ylabel("generalisation error (rad)", color="tab:red")
    ax3.plot(rho, [r["nodes"] for r in sweep], "o-", color="black")
    ax3.set_xlabel("vigilance")
    ax3.set_ylabel("nodes")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def trajectory_figure(path, *, demonstrated, generated, joint_names, fps,
                      title):
    """Demonstrated against generated joint trajectories (Fig 14)."""
    fig, ax = plt.subplots(figsize=(8, 3.5))
    t = np.arange(len(demonstrated)) / fps
    for k, name in enumerate(joint_names):
        line, = ax.plot(t, demonstrated[:, k], lw=1.5, label=name)
        ax.plot(t, generated[:, k], "--", lw=1.5, color=line.get_color())
    ax.set_xlabel("time (s)")
    ax.set_ylabel("joint angle (rad)")
    ax.set_title(title)
    ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def noise_figure(path, noise):
    """Recall rate against salt-and-pepper density, with and without
    denoising (the paper's Fig 15): each noisy stream cut by its own STSp,
    and (light) by the clean self view's segments."""
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for denoise, colour in ((False, "C0"), (True, "C1")):
        rows = sorted((r for r in noise if r["denoise"] == denoise),
                      key=lambda r: r["salt_pepper"])
        if not rows:
            continue
        x = [r["salt_pepper"] for r in rows]
        name = "median filter" if denoise else "raw"
        ax.plot(x, [r["recall_rate_pct"] for r in rows], "o-",
                color=colour, label=f"{name}, own segments")
        if all("clean_segments_recall_pct" in r for r in rows):
            ax.plot(x, [r["clean_segments_recall_pct"] for r in rows], "s--",
                    color=colour, alpha=0.45,
                    label=f"{name}, clean view's segments")
    ax.set_xlabel("salt-and-pepper density")
    ax.set_ylabel("recall rate, self view (%)")
    ax.set_ylim(0, 102)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def early_figure(path, fractions):
    """The share of primitives recognised for good against the share of
    each seen (early recognition)."""
    seen = np.linspace(0, 1, 101)
    fractions = np.asarray(fractions, float)
    share = [100.0 * np.mean(fractions <= s) if len(fractions) else 0.0
             for s in seen]
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot(100 * seen, share)
    ax.set_xlabel("share of the primitive seen (%)")
    ax.set_ylabel("recognised and staying right (%)")
    ax.set_ylim(0, 102)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def view_tuning_figure(path, result):
    """Recall against viewpoint (``pipeline.view_tuning``): right and wrong
    shares around the ring of azimuth, and against elevation, distance and
    roll around one trained view; trained cameras marked."""
    fig, axes = plt.subplots(1, 4, figsize=(15, 3.4),
                             gridspec_kw={"width_ratios": [2.2, 1, 1, 1]})
    labels = {"azimuth": "azimuth (deg)", "elevation": "elevation (deg)",
              "distance": "distance (m)", "roll": "roll (deg)"}
    around = next(t for t in result["trained"]
                  if t["view"] == result["around"])
    centre = {"elevation": around["elevation_deg"],
              "distance": around["distance_m"], "roll": around["roll_deg"]}
    for ax, sweep in zip(axes, labels):
        rows = result["sweeps"][sweep]
        x = np.array([r["distance_m"] if sweep == "distance" else r["value"]
                      for r in rows])
        right = np.array([r["recall_pct"] for r in rows])
        wrong = np.array([r["wrong_pct"] for r in rows])
        ax.plot(x, right, "o-", color="tab:green", ms=3, label="right")
        ax.plot(x, wrong, "s--", color="tab:red", ms=3, label="wrong")
        if sweep == "azimuth":
            for t in result["trained"]:
                if abs(t["elevation_deg"] - result["ring_elevation_deg"]) \
                        < 1e-6:
                    ax.axvline(t["azimuth_deg"], color="0.5", lw=0.8)
                    ax.text(t["azimuth_deg"], 103, t["view"], ha="center",
                            fontsize=7)
            ax.set_xlim(0, 360)
            width = result["mean_half_max_width_deg"]
            ax.set_title("around the demonstrator" + (
                f" (half-max width {width:.0f} deg)" if width is not None
                else ""))
        else:
            ax.axvline(centre[sweep], color="0.5", lw=0.8)
            ax.set_title(f"{sweep}, {result['around']}")
        ax.set_ylim(-3, 108)
        ax.set_xlabel(labels[sweep])
    axes[0].set_ylabel("% of primitives")
    axes[0].legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)

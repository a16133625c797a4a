"""Inc-KSFA's per-frame cost stays flat however long the stream runs.

Streams synthetic 40 x 30 "video" (a smooth random walk of blobs, so the
dictionary fills to its budget) through STSp's stream exactly as the area
does, block updates included, and prints the mean wall time per frame in a
window around frame 1,000 and around frame N (default 20,000), their ratio
(target <= 1.3) and the state size at both.

    python bench/bench_inc_ksfa.py [N]
"""

import sys
import time

import numpy as np

from mns_drake.areas.stsp import make_channel
from mns_drake.scenario import STSpConfig

WINDOW = 500


def frames(n, rng, size=(30, 40)):
    yy, xx = np.mgrid[0:size[0], 0:size[1]]
    centres = rng.uniform([0, 0], size, (3, 2))
    velocity = np.zeros((3, 2))
    for _ in range(n):
        velocity = 0.95 * velocity + rng.normal(0, 0.05, (3, 2))
        centres = np.clip(centres + velocity, 0, size)
        image = sum(np.exp(-((yy - cy) ** 2 + (xx - cx) ** 2) / 18.0)
                    for cy, cx in centres)
        yield np.clip(image, 0, 1).ravel()


def main(n_frames=20_000):
    channel = make_channel(STSpConfig())
    rng = np.random.default_rng(0)
    times, sizes = np.zeros(n_frames), {}
    for i, x in enumerate(frames(n_frames, rng)):
        t0 = time.perf_counter()
        channel.step(x)
        times[i] = time.perf_counter() - t0
        if i + 1 in (1_000, n_frames):
            sizes[i + 1] = channel.model.state_nbytes()
    early = times[1_000 - WINDOW // 2:1_000 + WINDOW // 2].mean()
    late = times[n_frames - WINDOW:].mean()
    print(f"frames: {n_frames}; dictionary {len(channel.model.dictionary_)}"
          f" atoms")
    print(f"per-frame cost at frame 1,000: {1e3 * early:.3f} ms")
    print(f"per-frame cost at frame {n_frames:,}: {1e3 * late:.3f} ms")
    print(f"ratio: {late / early:.2f} (target <= 1.3)")
    print(f"state: {sizes[1_000] / 1e6:.2f} MB at frame 1,000, "
          f"{sizes[n_frames] / 1e6:.2f} MB at frame {n_frames:,}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20_000)

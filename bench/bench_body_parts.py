"""What reading body parts from depth costs, against the label image.

    python bench/bench_body_parts.py [--frames N]

Renders the twin (kinematically) at random points of random raises from
cameras about v1's pose (+/-20 deg azimuth, +/-12 elevation, as the moving
camera sees it while babbling), fits a ``BodyPartDetector`` on them as a
channel does, and times, per frame of a camera never used to fit it:

- the label image's parts (``body_part_vector``: the oracle's read);
- the detector's (``predict``, then ``centroids_of`` and
  ``centred_vector``: STSp's read after babbling,
  ``SlowFeatureSegmenter.part_centroids``) on the default grid
  (``viewpoint_variety.detector_pixel_stride``) and on every fourth
  pixel, the grid before. Target <= 2 ms a frame on the default grid
  (the recall phase reads 11 cameras at 30 frames a second);
- the fit itself (once a channel, at the end of babbling), reported.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from mns_drake.areas.stsp import part_targets
from mns_drake.learning.body_part_detector import BodyPartDetector
from mns_drake.perception.body_parts import (
    body_part_vector,
    centred_vector,
    centroids_of,
)
from mns_drake.robot.sector_renders import render_sector
from mns_drake.scenario import load_scenario


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=30,
                        help="poses rendered (each by 12 fitting cameras)")
    args = parser.parse_args(argv)
    renders = render_sector(12, args.frames)
    fit, seen, part_labels = renders.fit, renders.test, renders.part_labels
    targets = part_targets(part_labels, renders.body_labels)
    detector = BodyPartDetector(random_state=0)
    for depth, labels in fit:
        detector.partial_fit(depth, targets[labels.astype(np.int16)
                                            .view(np.uint16)])
    t0 = time.perf_counter()
    detector.fit()
    fit_s = time.perf_counter() - t0

    def per_frame(read):
        times = []
        for depth, labels in seen:
            t0 = time.perf_counter()
            read(depth, labels)
            times.append(time.perf_counter() - t0)
        return 1000 * float(np.median(times))

    oracle = per_frame(lambda d, l: body_part_vector(l, part_labels))
    print("| read | ms a frame (median) |\n|---|---|")
    print(f"| label image (oracle) | {oracle:.2f} |")
    default = load_scenario([]).viewpoint_variety.detector_pixel_stride
    for stride in (default, 4):
        detector.stride = stride
        detected = per_frame(lambda d, l: centred_vector(centroids_of(
            *detector.predict(d), detector.min_part_pixels)))
        target = " (target <= 2)" if stride == default else ""
        print(f"| part detector on depth, grid stride {stride} | "
              f"{detected:.2f}{target} |")
    print(f"\nFit: {fit_s:.1f} s on {detector.n_samples_} pixels "
          f"({len(fit)} frames).")


if __name__ == "__main__":
    main()

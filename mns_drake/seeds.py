"""The random streams of a run, all drawn from the scenario's one seed.

Each use of randomness has its own stream, so adding one never changes
another's draws: ``numpy.random.default_rng(stream(seed, name, ...))``.
"""

from __future__ import annotations

STREAMS = {
    "babbling_schedule": 0,
    "association_schedule": 1,
    "recall_schedule": 2,
    "salt_pepper": 3,           # per noisy stream: the impulses' pixels
    "moving_viewpoints": 4,     # per phase: the moving cameras' poses
    "body_part_detector": 5,    # per view: a channel's part detector
}


def stream(seed: int, name: str, *keys: int) -> list[int]:
    """The seed sequence of stream ``name`` (then ``keys``) of ``seed``."""
    return [int(seed), STREAMS[name], *(int(k) for k in keys)]

"""What the babbling phase leaves behind, simulated whole or in shards.

Babbling before the mirror depends on nothing any area learns: the
observer plays its schedule, each view's STSp learns from its own cameras,
and F5 from the joint angles over the self view's segments. So the phase
can be split by camera (``shards.py``): each shard is the same
deterministic plant with a share of the perspectives and their STSp
channels, the first also the self view's STSp and F5. ``BabblingData`` is
all the rest of a run reads of the phase (the model, Table 1, F5's
figures, the frames, the replay), from one diagram (``babbling_data``) or
put together from the shards' (``shards.merge_babbling``).
"""

from __future__ import annotations

import dataclasses

from mns_drake.areas.f5 import F5State


@dataclasses.dataclass
class BabblingData:
    """What a babbling diagram (or a shard of it) learned and logged."""
    # View -> its learned STSp channel.
    stsp: dict
    # F5's state; None in a shard without the self view.
    f5: F5State | None
    # Logged signal -> (times, values frames x n).
    logs: dict
    # Per snapshot time: (t, view -> H x W x 3 RGB image).
    snapshots: list
    # The columns of the foreground share (cameras, then moving cameras).
    share_columns: list
    # The Meshcat replay (its static HTML), if one was recorded.
    recording: str | None = None


def snapshot_times(schedule) -> list:
    """When the frames are taken: just after the first primitive ends."""
    return [schedule.primitives[0].t1 + 0.1]


def babbling_data(mns, context, snapshots, meshcat=None) -> BabblingData:
    """What ``mns`` (the babbling diagram, or a shard of it) learned and
    logged in ``context``; its replay if ``meshcat`` recorded it."""
    def mine(system):
        return system.GetMyContextFromRoot(context)

    return BabblingData(
        stsp=mns.channels(context),
        f5=mns.f5.state(mine(mns.f5)) if mns.f5 is not None else None,
        logs=mns.logs(context),
        snapshots=snapshots, share_columns=list(mns.share_columns),
        recording=meshcat.StaticHtml() if meshcat is not None else None)

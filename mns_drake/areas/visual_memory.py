"""The LeafSystem that PF and STSa share: a TGAR-AM over visual streams.

Both areas hold a TGAR-AM (``learning/tgar_am.py``) whose memory layer
stores slow-feature sequences of STSp and whose association layer links
each stored visual class to a response: PF's response is F5's motor class,
STSa's a view-invariant unit. The block watches one or more streams, each
a view's STSp output (its ``slow_features`` and ``last_segment``); a
stream carries the features of one trained view (``feature_view``), and
recall searches only that view's visual classes (the others live in other
feature spaces).

Learning (the association phase, after babbling). A visual class is
founded per view and motor class: the observer's own motor command is what
labels what it sees (the point of babbling before a mirror). When a
stream's segment overlaps F5's latest ``motor_segment`` by at least half
the shorter of the two, its frames are memorized under the visual class
``"<view>:<motor class>"`` and the edge visual class -> response is
strengthened. A segment that finds no motor segment within
``pair_timeout_s`` is dropped and counted (``unpaired``). A view may see
one primitive as several episodes (an arm passing behind the torso stops
the image changing half way): the segments of a view that pair with the
same motor segment are one sequence, the view's frames from the first's
start to the last's end, and the visual class is learned again from its
sequences with the joined one in place of its parts
(``TGARAM.rememorize``; ``joined`` counts them).

Recall. When a stream completes a segment, its frames are recalled
(``TGARAM.recall_auto``, Algorithm 2, a sequence against each sub-network's
temporal path) and the visual class's response is the recalled class
(``recall_hetero``); below the recall match the outcome is an explicit
failure (-1). A segment that begins within ``join_gap_s`` of the one
before may be the rest of the same primitive: the two are recalled as one
sequence too, and that reading replaces the previous recall when it
resonates better than either part alone (a part that failed says nothing
for the whole); the recall count then stays as it was.

Ports
-----
per stream ``s``: inputs ``slow_features_<s>``, ``segment_<s>`` ([segments
completed, first frame, last frame]); output ``recall_<s>`` ([recalls so
far, response (-1: failed or none yet), confidence (the resonance), 1 if
the last recall failed else 0]). Input ``motor_segment`` (F5's, learning
only); output ``learned_pair`` ([pairs learned, response, motor class] of
the latest).
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import LeafSystem

from mns_drake.areas.events import (
    LearnedPair,
    MotorSegment,
    Recall,
    Segment,
    pack,
    read,
    size,
)
from mns_drake.intervals import frames, overlap
from mns_drake.learning.tgar_am import FAILED, TGARAM
from mns_drake.plugins.registry import check_memory, make_block
from mns_drake.scenario.areas import Plugin


@dataclasses.dataclass(frozen=True)
class Stream:
    """A stream a visual memory watches: its name (a view, or a noisy copy
    of one) and the trained view whose STSp features it carries.

    ``fallback``: the stream (of the same camera, other features: STSp's
    view-tolerant ones) whose visual classes answer a primitive when this
    stream's fail it. A stream that is only some stream's fallback
    (``fallback_only``) learns in the association phase like any other but
    recalls nothing by itself.

    ``end_vigilance``, ``path_vigilance``: the recall's vigilance tests
    (``TGARHMM.resonance``). The stream's own classes test its end frames
    at ``end_vigilance[0]``, its fallback's at each in turn until a class
    passes (looser tests for a view that is farther from what was
    learned; an entry may be a pair, one end frame's test and the
    other's); () is the memory's own vigilance, None no path test.

    ``retry``: (end vigilance, path vigilance) at which the stream's own
    classes are tried once more when neither they nor the fallback's
    passed (a trained camera's: one end frame loose, the path close).

    ``fallback_check_vigilance``: the end vigilance at which the
    fallback's class of the same motor class must also resonate with the
    primitive for an answer of the stream's own classes to stand (a
    trained camera's: what its frames cannot tell apart, the far arm
    behind the torso, its view-tolerant features on body parts may);
    None: no check.

    ``n_features``: the size of the stream's features (0: the memory's
    ``n_features``; STSp's view-tolerant features may be fewer:
    ``width``).

    ``features_from``, ``segments_from``: the STSp streams whose features
    it reads and whose segments cut it (default: its own name; a view's
    view-tolerant stream reads the view's STSp, a noisy copy cut by the
    clean self view's segments reads its own STSp's features)."""
    name: str
    feature_view: str
    n_features: int = 0
    features_from: str = ""
    segments_from: str = ""
    fallback: str | None = None
    fallback_only: bool = False
    end_vigilance: tuple = ()
    path_vigilance: float | None = None
    retry: tuple | None = None
    fallback_check_vigilance: float | None = None

    def __post_init__(self):
        for field in ("features_from", "segments_from"):
            if not getattr(self, field):
                object.__setattr__(self, field, self.name)

    def width(self, n_features: int) -> int:
        """The size of this stream's features in a memory of
        ``n_features``."""
        return self.n_features or n_features


@dataclasses.dataclass
class RecallRecord:
    """One recalled primitive: its frames, the visual class recalled (None:
    failed), the response, the resonance, the sequence itself and how many
    of the stream's segments it joins."""
    first: int
    last: int
    label: str | None
    response: int
    score: float
    V: np.ndarray
    episodes: int = 1


@dataclasses.dataclass
class VisualMemoryState:
    """The learned memory and what the streams are in the middle of.
    Copies share the TGAR-AM and the learned sequences until one learns
    (copy on write)."""
    memory: TGARAM
    # Motor class -> response (PF: the class itself; STSa: its unit).
    responses: dict
    rings: dict            # stream -> frames x features
    ring_frames: dict      # stream -> frame number of each row (-1 none)
    segments_seen: dict    # stream -> int
    pending: dict          # stream -> [(first, last)] awaiting a pairing
    motor: list = dataclasses.field(default_factory=list)
    motor_seen: int = 0
    # Each pairing learned: (stream, first, last, visual class, motor
    # class, response).
    learned: list = dataclasses.field(default_factory=list)
    unpaired: int = 0
    recalls: dict = dataclasses.field(default_factory=dict)
    # Visual class -> [(stream, motor segment's first and last frame),
    # first frame, last frame, sequence, its row in ``learned``] of each
    # sequence it learned.
    sequences: dict = dataclasses.field(default_factory=dict)
    joined: int = 0

    def __deepcopy__(self, memo):
        return dataclasses.replace(
            self, responses=dict(self.responses),
            rings={k: v.copy() for k, v in self.rings.items()},
            ring_frames={k: v.copy() for k, v in self.ring_frames.items()},
            segments_seen=dict(self.segments_seen),
            pending={k: list(v) for k, v in self.pending.items()},
            motor=list(self.motor), learned=list(self.learned),
            recalls={k: list(v) for k, v in self.recalls.items()})


def make_memory(config, *, n_features: int | None = None) -> TGARAM:
    """A TGAR-AM from a ``PF`` or ``STSa`` scenario record, or the plugin
    memory it names (held to ``blocks.Memory`` on sequences of
    ``n_features`` first, when given)."""
    settings = dict(vigilance=config.vigilance,
                    initial_covariance=config.initial_covariance,
                    covariance_floor=config.covariance_floor,
                    recall_match=config.recall_match)
    m = config.memory
    if isinstance(m, Plugin):
        field = f"{type(config).__name__.lower()}.memory"

        def make():
            return make_block("memory", m.name, m.settings, field=field,
                              **settings)
        if n_features is not None:
            check_memory(m.name, make(), n_features)
        return make()
    return TGARAM(**settings, vigilance_features=config.vigilance_features)


def recall_memory(memory, config):
    """A learned ``memory`` as it recalls under the scenario record
    ``config``: a TGAR-AM takes the record's ``recall_match`` (a recall
    setting, which ``mns-drake recall`` and ``replay`` may change); what
    it learned with stays (``saved_model.check_fits`` refuses a record
    that says otherwise)."""
    if isinstance(memory, TGARAM) and \
            memory.recall_match != config.recall_match:
        memory = copy.copy(memory)
        memory.recall_match = config.recall_match
    return memory


def _overlap(a, b) -> float:
    """Frames shared by [a0, a1] and [b0, b1] over the shorter's length."""
    shared = overlap(frames(a[0], a[1]), frames(b[0], b[1]))
    return shared / max(1, min(a[1] - a[0], b[1] - b[0]) + 1)


class VisualMemory(LeafSystem):
    """See the module docstring. Subclasses name the response
    (``_response``)."""

    def __init__(self, config, *, streams, n_features: int, period: float,
                 learning: bool, memory: TGARAM | None = None,
                 responses: dict | None = None, memory_s: float = 10.0,
                 pair_timeout_s: float = 3.0, join_gap_s: float = 0.5):
        super().__init__()
        self._config = copy.deepcopy(config)
        self.streams = list(streams)
        self.learning = learning
        self._period = period
        self._timeout = int(round(pair_timeout_s / period))
        self._join_gap = int(round(join_gap_s / period))
        rows = int(round(memory_s / period))
        names = [s.name for s in self.streams]
        self._state_index = self.DeclareAbstractState(Value(
            VisualMemoryState(
                memory=memory if memory is not None else make_memory(
                    config, n_features=n_features),
                responses=dict(responses or {}),
                rings={s.name: np.zeros((rows, s.width(n_features)))
                       for s in self.streams},
                ring_frames={s: np.full(rows, -1) for s in names},
                segments_seen={s: 0 for s in names},
                pending={s: [] for s in names},
                recalls={s: [] for s in names})))
        self._inputs = {}
        for s in self.streams:
            self._inputs[s.name] = (
                self.DeclareVectorInputPort(f"slow_features_{s.name}",
                                            s.width(n_features)),
                self.DeclareVectorInputPort(f"segment_{s.name}",
                                            size(Segment)))
        self._motor = self.DeclareVectorInputPort("motor_segment",
                                                  size(MotorSegment))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        ticket = {self.abstract_state_ticket(self._state_index)}
        self._by_name = {s.name: s for s in self.streams}
        for s in [s.name for s in self.streams if not s.fallback_only]:
            self.DeclareVectorOutputPort(
                f"recall_{s}", size(Recall),
                lambda c, o, s=s: o.SetFromVector(
                    self._recall_output(self.state(c), s)),
                prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(
            "learned_pair", size(LearnedPair),
            lambda c, o: o.SetFromVector(
                self._learned_output(self.state(c))),
            prerequisites_of_calc=ticket)

    def state(self, context) -> VisualMemoryState:
        """The learned state in ``context`` (read only)."""
        return context.get_abstract_state(self._state_index).get_value()

    def _response(self, state: VisualMemoryState, motor_class: int) -> int:
        raise NotImplementedError

    def recall_logged(self, features: dict, segments: dict) -> dict:
        """The recall phase's records made again from logged inputs
        (``pipeline/replay.py``): ``features`` stream -> (frame of each
        row, rows x features) of every stream (a fallback's too);
        ``segments`` stream -> (first, last, frame it completed at) of
        each primitive its STSp found, in order. The learned memory is
        only read; each recall sees the frames this system's ring would
        hold when the segment completed. Returns stream -> its records."""
        state = self.state(self.CreateDefaultContext())
        rows = len(next(iter(state.rings.values())))
        st = dataclasses.replace(
            state, rings={s: np.asarray(x) for s, (_, x) in
                          features.items()},
            recalls={s.name: [] for s in self.streams
                     if not s.fallback_only})
        frame_of = {s: np.asarray(f, int) for s, (f, _) in features.items()}
        for stream in self.streams:
            if stream.fallback_only:
                continue
            for first, last, now in segments[stream.name]:
                # What the ring holds at frame ``now``: the last ``rows``.
                st.ring_frames = {s: np.where(
                    (f <= now) & (f > now - rows), f, -1)
                    for s, f in frame_of.items()}
                self._recall(st, stream, (first, last))
        return st.recalls

    @staticmethod
    def _recall_output(state, s):
        records = state.recalls[s]
        if not records:
            return pack(Recall, count=0, response=-1, confidence=0.0,
                        failed=0, first=-1, last=-1)
        r = records[-1]
        return pack(Recall, count=len(records), response=r.response,
                    confidence=r.score, failed=r.label is FAILED,
                    first=r.first, last=r.last)

    @staticmethod
    def _learned_output(state):
        if not state.learned:
            return pack(LearnedPair, count=0, unit=-1, motor_class=-1)
        *_, c, response = state.learned[-1]
        return pack(LearnedPair, count=len(state.learned), unit=response,
                    motor_class=c)

    def _update(self, context, state):
        st = state.get_mutable_abstract_state(self._state_index) \
            .get_mutable_value()
        frame = int(round(context.get_time() / self._period))
        if self.learning:
            m = read(MotorSegment, self._motor, context)
            if int(m.count) > st.motor_seen:
                st.motor_seen = int(m.count)
                st.motor = (st.motor + [(int(m.first), int(m.last),
                                         int(m.motor_class))])[-8:]
        for stream in self.streams:
            s = stream.name
            features_port, segment_port = self._inputs[s]
            ring = st.rings[s]
            row = frame % len(ring)
            ring[row] = features_port.Eval(context)
            st.ring_frames[s][row] = frame
            seg = read(Segment, segment_port, context)
            if int(seg.count) > st.segments_seen[s]:
                st.segments_seen[s] = int(seg.count)
                segment = (int(seg.first), int(seg.last))
                if self.learning:
                    st.pending[s].append(segment)
                elif not stream.fallback_only:
                    self._recall(st, stream, segment)
            if self.learning:
                self._pair(st, stream, frame)

    def _frames(self, st, s, first, last) -> np.ndarray:
        rows = np.flatnonzero((st.ring_frames[s] >= first)
                              & (st.ring_frames[s] <= last))
        return st.rings[s][rows[np.argsort(st.ring_frames[s][rows])]]

    def _pair(self, st, stream, frame):
        s, still_pending = stream.name, []
        for segment in st.pending[s]:
            matches = [m for m in st.motor if m[2] >= 0
                       and _overlap(segment, m) >= 0.5]
            if matches:
                self._learn(st, stream, segment, max(
                    matches, key=lambda m: _overlap(segment, m)))
            elif frame - segment[1] > self._timeout:
                st.unpaired += 1
            else:
                still_pending.append(segment)
        st.pending[s] = still_pending

    def _learn(self, st, stream, segment, motor):
        s, (m_first, m_last, c) = stream.name, motor
        label = f"{stream.feature_view}:{c}"
        entries = list(st.sequences.get(label, ()))
        key = (s, m_first, m_last)
        k = next((i for i, e in enumerate(entries) if e[0] == key), None)
        first, last = segment
        if k is not None:
            # Another episode of a primitive this view has seen already.
            first, last = min(first, entries[k][1]), max(last, entries[k][2])
        V = self._frames(st, s, first, last)
        if len(V) < 2:
            st.unpaired += 1
            return
        # Copy on write; a memory that cannot share its unchanged parts
        # (a plugin's) is copied whole.
        share = getattr(st.memory, "sharing_copy", None)
        st.memory = share(label) if share is not None \
            else copy.deepcopy(st.memory)
        if k is None:
            entries.append((key, first, last, V, len(st.learned)))
            st.memory.memorize(V, label)
            response = self._response(st, c)
            st.memory.associate(label, response)
            st.learned.append((s, first, last, label, c, response))
        else:
            j = entries[k][4]
            entries[k] = (key, first, last, V, j)
            st.memory.rememorize(label, [e[3] for e in entries])
            st.learned[j] = (s, first, last, *st.learned[j][3:])
            st.joined += 1
        st.sequences = {**st.sequences, label: entries}

    def labels_of(self, memory: TGARAM, feature_view: str) -> list:
        """The visual classes of one view."""
        return [k for k in memory.memory_
                if k.split(":", 1)[0] == feature_view]

    def _recall_in(self, st, V, feature_view, end_vigilance,
                   path_vigilance):
        return st.memory.recall_auto(
            V, labels=self.labels_of(st.memory, feature_view),
            end_vigilance=end_vigilance, path_vigilance=path_vigilance)

    def _recall_sequence(self, st, stream, first, last) -> RecallRecord:
        V = self._frames(st, stream.name, first, last)
        ends = stream.end_vigilance or (None,)
        label, score = self._recall_in(st, V, stream.feature_view, ends[0],
                                       stream.path_vigilance)
        label = self._checked(st, stream, label, first, last)
        if label is FAILED and stream.fallback is not None:
            # The view's own classes do not know it: its view-tolerant
            # ones may (a view never trained).
            other = self._by_name[stream.fallback]
            W = self._frames(st, other.name, first, last)
            for rho in ends:
                fallback, fallback_score = self._recall_in(
                    st, W, other.feature_view, rho, stream.path_vigilance)
                if fallback is not FAILED:
                    V, label, score = W, fallback, fallback_score
                    break
        if label is FAILED and stream.retry is not None:
            # V is still the stream's own: a fallback that failed left it.
            label, score = self._recall_in(st, V, stream.feature_view,
                                           *stream.retry)
            label = self._checked(st, stream, label, first, last)
        response = -1
        if label is not FAILED:
            r = st.memory.recall_hetero(label)
            response = -1 if r is FAILED else int(r)
        return RecallRecord(first, last, label, response, float(score), V)

    def _checked(self, st, stream, label, first, last):
        """``label`` (one of the stream's own classes), or FAILED when its
        fallback's class of the same motor class does not resonate with
        the primitive's frames there at ``fallback_check_vigilance``."""
        rho = stream.fallback_check_vigilance
        if label is FAILED or rho is None or stream.fallback is None:
            return label
        other = self._by_name[stream.fallback]
        check = f"{other.feature_view}:{label.split(':', 1)[1]}"
        if check not in st.memory.memory_:
            return label       # nothing learned there to check against
        W = self._frames(st, other.name, first, last)
        checked, _ = st.memory.recall_auto(W, labels=[check],
                                           end_vigilance=rho)
        return FAILED if checked is FAILED else label

    def _recall(self, st, stream, segment):
        records = st.recalls[stream.name]
        record = self._recall_sequence(st, stream, *segment)
        if records and segment[0] - records[-1].last <= self._join_gap:
            before = records[-1]
            joined = self._recall_sequence(st, stream, before.first,
                                           segment[1])
            if joined.label is not FAILED and joined.score > max(
                    before.score, record.score):
                joined.episodes = before.episodes + 1
                records[-1] = joined
                return
        records.append(record)

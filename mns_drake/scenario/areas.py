"""The brain areas' blocks of the scenario: STSp (and the feature blocks
it may swap in), F5 (and its motor models), PF and STSa (and their
memory), each a dataclass in the pattern of ``schema.py``, which holds
them in ``Scenario``. Why each default is what it is: docs/scenario.md.

(No ``from __future__ import annotations``: ``yaml_load_typed`` reads
the field types.)
"""


import dataclasses
import typing

from mns_drake.scenario.errors import finite, require

# The areas a whole block may replace, as the scenario names them.
AREAS = ("stsp", "f5", "pf", "stsa", "aip", "behaviours")

@dataclasses.dataclass
class IncKsfa:
    """STSp's features as the paper's: Incremental Kernel SFA (Eqs 1-12)."""
    # RBF width (1 / squared distance of [0, 1] images), the kernel
    # dictionary's budget and the residual a frame needs to join it.
    gamma: float = 0.2
    max_dictionary: int = 150
    ald_threshold: float = 0.01

    def check(self, field: str) -> None:
        require(finite(self.gamma) and self.gamma > 0, f"{field}.gamma",
                self.gamma, "> 0")
        require(isinstance(self.max_dictionary, int)
                and 2 <= self.max_dictionary <= 2000,
                f"{field}.max_dictionary", self.max_dictionary, "2..2000")
        require(finite(self.ald_threshold) and 0 < self.ald_threshold < 1,
                f"{field}.ald_threshold", self.ald_threshold, "(0, 1)")


@dataclasses.dataclass
class LinearSfa:
    """Ablation: linear incremental SFA on the pixels."""
    # Principal directions tracked by the incremental whitening.
    max_rank: int = 60

    def check(self, field: str) -> None:
        require(isinstance(self.max_rank, int)
                and 1 <= self.max_rank <= 2000, f"{field}.max_rank",
                self.max_rank, "1..2000")


@dataclasses.dataclass
class Pca:
    """Ablation: incremental PCA (whitened, no slowness)."""
    max_rank: int = 60

    check = LinearSfa.check


@dataclasses.dataclass
class Plugin:
    """A block registered from outside the package (``plugins.registry``,
    ``--plugin``): its name, and its own settings as YAML text (read into
    the block's settings dataclass)."""
    name: str = ""
    settings: str = ""

    def check(self, field: str) -> None:
        require(self.name.isidentifier(), f"{field}.name", self.name,
                "the name a plugin registered")


@dataclasses.dataclass
class STSpConfig:
    """STSp, one channel per view: slow features and episodic segmentation.

    The defaults were measured on the default and quick scenarios
    (docs/scenario.md, "STSp").
    """
    # The feature block: !IncKsfa (the paper, the default), !LinearSfa,
    # !Pca, each with its own settings, or a registered !Plugin.
    features: typing.Union[IncKsfa, LinearSfa, Pca, Plugin] = \
        dataclasses.field(default_factory=lambda: IncKsfa())
    # Preprocessing: grey, then (optionally) a switching median filter of
    # this odd size (0 = none: pure black or white pixels take their
    # neighbourhood's median), then area-downsampled to this size, scaled
    # to [0, 1].
    image_width: int = 40
    image_height: int = 30
    median_filter: int = 0
    # The self view's frames pass the switching median filter of this
    # size in every phase (0: none): it changes only pure black or white
    # pixels, and a denoised noisy copy of the view then gives the frames
    # the view's channel learned (docs/scenario.md, "Noise").
    self_view_median_filter: int = 3
    # Framing before downsampling: "none" (the camera's frame as it is) or
    # "body" (each phase's frames zoomed and turned so the demonstrator at
    # rest appears at the size and roll the channel learned it at: a camera
    # farther away or rolled; mns_drake/perception/framing.py).
    framing: str = "body"
    # With "body": the frame STSp reads, zoomed by this about the centre
    # (at 1.3 the demonstrator with both arms overhead still fits, and a
    # camera up to 1.3x nearer than the one learned from shows no part of
    # the frame it did not see).
    framing_zoom: float = 1.0
    # Slow features each frame gives (what PF and STSa memorize) ...
    n_components: int = 16
    # ... and how many of the slowest the change delta is measured on (l
    # of Eq 12; 0: all): the channel segments as one of that many
    # features would (docs/view_invariance_log.md, "What is left").
    segmentation_components: int = 0
    # Whitening floor, relative to the largest singular value.
    whiten_tol: float = 1e-3
    # Learning schedule: frame by frame at first, then in blocks (a novel
    # frame is learned at once): the SVD update dominates STSp's cost.
    warm_up_frames: int = 150
    block_frames: int = 40
    # Segmentation (Eq 13; the rule is in learning/segmentation.py): a
    # primitive starts where zeta, smoothed over 2 look_ahead + 1 frames,
    # rises above tau, and ends where it falls below tau_end (two
    # thresholds: the paper's one, 0.0125, starts primitives late).
    tau: float = 0.002
    tau_end: float = 0.006
    look_ahead: int = 2
    # A primitive is split at a valley of the smoothed zeta below
    # valley_ratio of its peak that rises valley_rise-fold within
    # valley_frames frames: a raise turning into its lower without a pause
    # (0 frames turns it off).
    valley_ratio: float = 0.05
    valley_rise: float = 8.0
    valley_frames: int = 3
    min_frames: int = 6
    # A noisy stream's change (docs/scenario.md, "Noise"): less
    # noise_floor_factor times the stream's noise floor (the least mean
    # change over noise_floor_frames frames; 0 on a clean still frame),
    # and Eq 12 taken from frame t - change_half_width to t +
    # change_half_width, per frame (0: consecutive frames, as printed).
    noise_floor_factor: float = 3.0
    noise_floor_frames: int = 90
    change_half_width: int = 0


@dataclasses.dataclass
class TgarHmm:
    """F5's classes as the paper's: TGAR-HMM (Eqs 14-22)."""
    # New states' prior and new edges' transition probability.
    pi0: float = 0.1
    a0: float = 0.1

    def check(self, field: str) -> None:
        for name in ("pi0", "a0"):
            value = getattr(self, name)
            require(finite(value) and 0 < value < 1, f"{field}.{name}",
                    value, "(0, 1)")


@dataclasses.dataclass
class FixedHmm:
    """Ablation: a left-to-right HMM of ``n_states`` Gaussian states per
    class, re-trained by batch Baum-Welch on every segment of its class
    until the log-likelihood gains less than ``tol`` (at most ``n_iter``
    iterations)."""
    n_states: int = 10
    n_iter: int = 15
    tol: float = 0.01

    def check(self, field: str) -> None:
        require(isinstance(self.n_states, int) and 2 <= self.n_states <= 100,
                f"{field}.n_states", self.n_states, "2..100")
        require(isinstance(self.n_iter, int) and 1 <= self.n_iter <= 1000,
                f"{field}.n_iter", self.n_iter, "1..1000")
        require(finite(self.tol) and self.tol >= 0, f"{field}.tol",
                self.tol, ">= 0")


@dataclasses.dataclass
class F5Config:
    """F5: motor classes by TGAR-HMM on the sensed arm joint angles."""
    # Each class's model: !TgarHmm (the paper, the default) or !FixedHmm
    # (the ablation), each with its own settings, or a registered !Plugin.
    model: typing.Union[TgarHmm, FixedHmm, Plugin] = dataclasses.field(
        default_factory=lambda: TgarHmm())
    # TGARM: vigilance rho (Eq 15), initial covariance Y (rad^2, times the
    # identity; the paper: diag(0.3)) and the covariance floor (rad^2).
    vigilance: float = 0.85
    initial_covariance: float = 0.3
    covariance_floor: float = 0.01
    # The resonance (Eq 15, geometric mean over a segment's frames) a
    # segment needs to join a motor class; below it founds a new class.
    class_match: float = 0.3
    # Vigilance values of the compression/error sweep (Fig 13).
    sweep_vigilance: list[float] = dataclasses.field(
        default_factory=lambda: [0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.95])


@dataclasses.dataclass
class TgarAm:
    """PF's and STSa's memory as the paper's: TGAR-AM (Algorithm 2), with
    the area's vigilance, covariances and recall match."""

    def check(self, field: str) -> None:
        pass


@dataclasses.dataclass
class VisualMemoryConfig:
    """What PF's and STSa's TGAR-AMs share (Algorithm 2)."""
    # The memory: !TgarAm (the paper, the default) or a registered
    # !Plugin (given the settings below).
    memory: typing.Union[TgarAm, Plugin] = dataclasses.field(
        default_factory=lambda: TgarAm())
    # TGARM of each visual sub-network: vigilance, initial covariance Y
    # (times the identity) and floor. Y is wide because where a view cuts
    # a primitive moves its end frames by several units (docs/scenario.md,
    # "PF and STSa").
    vigilance: float = 0.85
    initial_covariance: float = 30.0
    covariance_floor: float = 0.01
    # The resonance (Eq 15, geometric mean over frames) a sequence needs to
    # be recalled; below it, recall fails.
    recall_match: float = 0.01
    # The number of slow features each vigilance and recall_match is
    # stated for: a class of n features is tested at rho^(n/m), the same
    # threshold per feature (learning/tgar_am.py); 0: every vigilance as
    # given, whatever the number of features (Eq 23 as printed). Only
    # the !TgarAm memory reads it.
    vigilance_features: int = 0


@dataclasses.dataclass
class PFConfig(VisualMemoryConfig):
    """PF's TGAR-AM over the self view's slow features (Algorithm 2)."""
    # Recall's path test: the frames of a primitive must resonate with
    # their states under Y on the whole at this vigilance (0: no such
    # test, the ends alone at the memory's vigilance, as the paper). From
    # the front, a raise overhead through the front and one through the
    # side start and end alike and differ only between (RLAF and LAR180:
    # docs/view_invariance.md, "Checked by body parts").
    path_vigilance: float = 0.8


@dataclasses.dataclass
class STSaConfig(VisualMemoryConfig):
    """STSa's TGAR-AM over every trained view (``enabled: false`` is the
    ablation without STSa and the AIP pathway: only the self view is
    recalled)."""
    enabled: bool = True
    # Recall's vigilance tests by whether a camera is read through its
    # own channel or another's (docs/view_invariance.md, "Recall tests").
    # Its own: its end frames tested at own_view_end_vigilance and its
    # frames on the whole at known_view_path_vigilance (0: no such test).
    # Another's (a view never trained, routed to a trained channel): its
    # view-tolerant classes' end frames tested at each of
    # new_direction_end_vigilance in turn until a class passes (past the
    # first, only new_direction_loose_ends of the two end frames may pass
    # the looser test alone, 1 or 2), and its frames on the whole at
    # new_direction_path_vigilance (0: no such test). When neither a
    # camera's own classes nor its view-tolerant ones pass its own tests,
    # its own classes are tried once more with one end frame at
    # own_view_loose_end_vigilance (the other still at
    # own_view_end_vigilance; 0: no second try) and the whole path at
    # own_view_loose_path_vigilance: where a segment was cut moves one
    # end, a primitive never learned leaves the path. What a camera's own
    # classes answer stands only if its view-tolerant class of the same
    # motor class passes an end test at own_view_tolerant_end_vigilance
    # too (0: no such check): from behind, the far arm hidden by the
    # torso, a raise of both arms looks like one arm's in the frames and
    # not in the body parts (docs/view_invariance.md, "Checked by body
    # parts"). The memory's vigilance everywhere (own 0.85, paths 0, new
    # [0.85], no second try, no check) is the rule before these tests
    # (scenarios/ablation_recall_tests.yaml).
    own_view_end_vigilance: float = 0.95
    own_view_loose_end_vigilance: float = 0.85
    own_view_loose_path_vigilance: float = 0.9
    known_view_path_vigilance: float = 0.72
    new_direction_end_vigilance: list[float] = dataclasses.field(
        default_factory=lambda: [0.85, 0.75])
    new_direction_path_vigilance: float = 0.65
    new_direction_loose_ends: int = 1
    own_view_tolerant_end_vigilance: float = 0.8

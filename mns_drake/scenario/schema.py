"""The scenario's schema: every field a run of mns-drake is configured by.

One dataclass schema in Drake's pattern (``examples/hardware_sim``): fields
are plain values or Drake's own config structs (``CameraConfig``,
``MultibodyPlantConfig``, ``VisualizationConfig``). The defaults of
``Scenario`` are the built-in default scenario (``scenarios/default.yaml``
spells them out). Why each default is what it is: docs/scenario.md.

(No ``from __future__ import annotations`` here: ``yaml_load_typed`` reads
the dataclass field types, which must stay types, not strings.)
"""


import dataclasses
import typing

from pydrake.geometry import Rgba
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.sensors import CameraConfig
from pydrake.visualization import VisualizationConfig

from mns_drake.robot.actions import LABELS
from mns_drake.robot.darwin_op import HEAD_TILT_DEFAULT
from mns_drake.scenario.areas import (
    F5Config,
    PFConfig,
    Plugin,
    STSaConfig,
    STSpConfig,
)
from mns_drake.scenario.errors import finite, require
from mns_drake.scenario.repertoire import RepertoireConfig, builtin_repertoire


@dataclasses.dataclass
class Perspective:
    """A camera on the demonstrator besides the observer's own head camera:
    a 3-D RgbdSensor at ``azimuth_deg`` around the demonstrator (0 = the
    observer's side, counterclockwise seen from above), ``elevation_deg``
    above its chest height, ``distance_m`` from it, looking at it, rolled
    by ``roll_deg`` about the view axis. (Untagged in YAML; the paper's
    kind is ``!ImageRotation``.)"""
    kind: typing.ClassVar[str] = "camera"
    name: str = "v1"
    azimuth_deg: float = 0.0
    elevation_deg: float = 10.0
    distance_m: float = 0.8
    roll_deg: float = 0.0
    # Whether the brain learns from this view (views never trained test
    # STSa's view invariance in the recall phase).
    trained: bool = True

    def check(self, field: str) -> None:
        require(finite(self.azimuth_deg) and -360 <= self.azimuth_deg <= 360,
                f"{field}.azimuth_deg", self.azimuth_deg, "[-360, 360] deg")
        require(finite(self.elevation_deg)
                and -60 <= self.elevation_deg <= 80,
                f"{field}.elevation_deg", self.elevation_deg,
                "[-60, 80] deg")
        require(finite(self.distance_m) and 0.4 <= self.distance_m <= 5.0,
                f"{field}.distance_m", self.distance_m, "[0.4, 5.0] m")
        _check_roll(self, field)


def _check_roll(p, field: str) -> None:
    require(finite(p.roll_deg) and -360 <= p.roll_deg <= 360,
            f"{field}.roll_deg", p.roll_deg, "[-360, 360] deg")


@dataclasses.dataclass
class ImageRotation:
    """The paper's perspective: the head camera's image rotated in its
    plane by ``roll_deg`` (``!ImageRotation`` in YAML)."""
    kind: typing.ClassVar[str] = "image_rotation"
    name: str = "v1"
    roll_deg: float = 0.0
    trained: bool = True

    def check(self, field: str) -> None:
        _check_roll(self, field)


def _default_perspectives() -> list[typing.Union[Perspective, ImageRotation]]:
    # The profiles (90, 270) look from above the shoulder, where both arms
    # show (docs/scenario.md, "Perspectives").
    elevation = {90.0: 60.0, 270.0: 60.0}
    trained = [Perspective(name=f"v{i + 1}", azimuth_deg=az,
                           elevation_deg=elevation.get(az, 10.0))
               for i, az in enumerate((45.0, 90.0, 135.0, 180.0, 270.0,
                                       315.0))]
    # Views never trained, seen only in the recall phase: two between
    # trained cameras, one higher, one farther and one rolled.
    return trained + [
        Perspective(name="v7", azimuth_deg=67.5, trained=False),
        Perspective(name="v8", azimuth_deg=292.5, trained=False),
        Perspective(name="v9", azimuth_deg=45.0, elevation_deg=25.0,
                    trained=False),
        Perspective(name="v10", azimuth_deg=180.0, distance_m=1.0,
                    trained=False),
        Perspective(name="v11", azimuth_deg=315.0, roll_deg=10.0,
                    trained=False)]


# What viewpoint_variety.tolerant_input may name.
TOLERANT_INPUTS = ("image", "body_parts")
# What viewpoint_variety.body_parts_from may name.
BODY_PARTS_FROM = ("detector", "label_image")


@dataclasses.dataclass
class ViewpointVariety:
    """Viewpoint variety while babbling: beside each trained perspective
    camera, a camera whose pose is drawn anew every frame, uniformly within
    these ranges about the perspective's own (robot/scene.py,
    MovingViewpoints). That view's STSp learns view-tolerant slow features
    from the moving camera's frames, which are what STSa memorizes and
    recalls, and segments the fixed camera's frames with features learned
    from them as without it (learning/segmentation.py). All ranges 0: no
    moving cameras. With "association" in ``phases`` as well, each view's
    moving camera is also what STSa's view-tolerant classes memorize, over the
    segments of the fixed camera (the view's own classes memorize the
    fixed camera's frames, as without it)."""
    # Phases with moving cameras: "babbling", and optionally "association".
    phases: list[str] = dataclasses.field(
        default_factory=lambda: ["babbling"])
    # Half-widths of the azimuth, elevation and roll ranges (deg).
    azimuth_deg: float = 20.0
    elevation_deg: float = 12.0
    roll_deg: float = 0.0
    # [min, max] factor of the perspective's distance.
    distance_scale: list[float] = dataclasses.field(
        default_factory=lambda: [1.0, 1.0])
    # The frames a part detector learns from (every
    # BodyPartDetector.frame_stride-th) are drawn from these wider
    # half-widths of azimuth and elevation instead (deg; 0: the ranges
    # above), so that each channel's detector covers the views between
    # its camera and the next (docs/view_invariance.md, section 6).
    detector_azimuth_deg: float = 0.0
    detector_elevation_deg: float = 0.0
    # A part detector reads every detector_pixel_stride-th pixel of the
    # depth image each way: the parts' centroids are means over those
    # pixels (docs/view_invariance.md, section 6).
    detector_pixel_stride: int = 2
    # A part detector learns from every detector_frame_stride-th frame of
    # its moving camera (BodyPartDetector.pixels_per_frame pixels each).
    detector_frame_stride: int = 15
    # The kernel dictionary budget of the view-tolerant features: a
    # sector's frames need more atoms than one pose's (docs/
    # view_invariance.md).
    max_dictionary: int = 500
    # The view-tolerant features learn in blocks of this many frames from
    # the first frame on: nothing reads them until the babbling ends,
    # when the last, partial block is learned (each block costs an
    # eigen-update at up to max_dictionary atoms).
    block_frames: int = 300
    # The number of view-tolerant slow features (0: stsp.n_components, as
    # many as each view's own).
    n_components: int = 0
    # What the view-tolerant features learn from and read: "body_parts"
    # (the demonstrator's body parts, body-centred: perception/body_parts.py)
    # or "image" (the view's STSp frame, as before; docs/
    # view_invariance.md, "Body parts").
    tolerant_input: str = "body_parts"
    # Where body parts come from after babbling: "detector" (each channel
    # learns a part detector from its own body while babbling, and later
    # phases read the demonstrator's parts from the depth image alone:
    # learning/body_part_detector.py) or "label_image" (Drake's label
    # image in every phase: an ideal detector, the oracle).
    body_parts_from: str = "detector"
    # The Gaussian kernel's gamma of view-tolerant Inc-KSFA on body parts
    # (their vector is in torso-head lengths, not grey levels).
    body_parts_gamma: float = 1.0

    def learns_detector(self) -> bool:
        """Whether each varied channel learns a part detector."""
        return self.tolerant_input == "body_parts" and \
            self.body_parts_from == "detector"

    def components(self, stsp) -> int:
        """The number of view-tolerant features, given the ``stsp``
        record."""
        return self.n_components or stsp.n_components

    def active(self, phase: str) -> bool:
        return phase in self.phases and (
            self.azimuth_deg > 0 or self.elevation_deg > 0
            or self.roll_deg > 0 or self.distance_scale != [1.0, 1.0])


@dataclasses.dataclass
class Robot:
    """The robots and how they move."""
    # "pd": a discrete plant whose PD-controlled actuators track the
    # commanded trajectory (the sensed angles come from the dynamics);
    # "kinematic": the commanded positions are drawn directly (faster).
    motion: str = "pd"
    # PD gains of every actuator (N m/rad, N m s/rad).
    kp: float = 40.0
    kd: float = 0.5
    # The observer's head tilt while babbling (rad; the camera is level at
    # about 0.7).
    head_tilt_rad: float = HEAD_TILT_DEFAULT
    # Distance from the observer's torso to the mirror plane (m); the twin
    # (and the partner in the recall phase) stands at twice this.
    mirror_distance_m: float = 0.4
    # A URDF to use instead of models/darwin_op.urdf ("" = the built-in).
    # It must have the DARwIn-OP's 20 revolute joints, named as ROBOTIS
    # names them, and a head_camera link.
    urdf: str = ""


@dataclasses.dataclass
class Babbling:
    """The body-babbling schedule (all randomness from the scenario seed)."""
    # Table 1 labels to babble; a lower brings in its raise and vice versa.
    actions: list[str] = dataclasses.field(
        default_factory=lambda: list(LABELS))
    # How often each raise-lower pair occurs.
    repetitions: int = 3
    # Each primitive's duration is drawn uniformly from this range (s).
    duration_range_s: list[float] = dataclasses.field(
        default_factory=lambda: [1.0, 2.0])
    # Pause between primitives, drawn uniformly from this range (s).
    pause_range_s: list[float] = dataclasses.field(
        default_factory=lambda: [0.3, 1.0])
    # Probability that a primitive follows the previous with no pause.
    fluid_probability: float = 0.25


@dataclasses.dataclass
class GroundTruth:
    """The joint-based segmentation that segmentation is scored against."""
    # A frame is moving when some arm joint's sensed speed exceeds this
    # (rad/s); one threshold for every view.
    speed_threshold_rad_s: float = 0.1
    # Moving runs shorter than this many frames are dropped.
    min_frames: int = 3


@dataclasses.dataclass
class Partner:
    """How the recall phase's partner looks: by default as the observer's
    mirror twin did (the same URDF and colours, its sides' colours
    swapped as a mirror image's). The observer learned its body parts from
    its own body; a partner in other colours or of another size tests
    that it reads what it sees (mns_drake/robot/appearance.py)."""
    # Link name or glob pattern -> rgba (each in [0, 1]), laid over its
    # colours in order: {"*_upper_arm": [0.15, 0.15, 0.18, 1.0]} dresses
    # both upper arms in the torso's grey.
    colours: dict[str, list[float]] = dataclasses.field(default_factory=dict)
    # A uniform scale of its body about the torso (0.5-2; 1: the
    # observer's size). Its torso stays where the twin's stood.
    scale: float = 1.0
    # Its own URDF, with the DARwIn-OP's 20 joint names and the links of
    # the body parts ("": robot.urdf).
    urdf: str = ""


@dataclasses.dataclass
class BehaviourRecall:
    """A recall of behaviours (the repertoire's, ``repertoire.behaviours``):
    the partner performs each behaviour's primitives without pauses, the
    observer learns each behaviour from watching it and then names the
    chains it sees (learning/behaviour_map.py)."""
    # The behaviours performed (empty: primitives, as ``schedule`` says).
    names: list[str] = dataclasses.field(default_factory=list)
    # Times each is shown first, named, to be learned (from what the
    # trained views recall of it).
    watched: int = 1
    # Times each is then performed, in a random order among the others.
    repetitions: int = 2
    # Chains of the repertoire's primitives that are no behaviour, mixed in:
    # to be reported unknown.
    unknown_chains: int = 6
    # Pause between two chains, drawn uniformly from this range (s).
    pause_range_s: list[float] = dataclasses.field(
        default_factory=lambda: [1.0, 1.5])
    # The observer's: a pause this long between two recalled primitives
    # ends a chain (s).
    chain_gap_s: float = 0.75


@dataclasses.dataclass
class Recall:
    """The recall phase: a partner performs primitives before the cameras.

    Its schedule draws a new order and new speeds from the seed;
    ``schedule.actions: []`` means the babbling's actions. With
    ``behaviours.names`` it performs behaviours instead (its primitives'
    durations from ``schedule.duration_range_s``).
    """
    schedule: Babbling = dataclasses.field(default_factory=lambda: Babbling(
        actions=[], repetitions=1, duration_range_s=[1.0, 2.0],
        pause_range_s=[0.6, 1.0], fluid_probability=0.0))
    # Salt-and-pepper noise densities added to the self view's images
    # (Fig 15), each recalled with and without denoising (a switching
    # median filter of size ``denoise_median``). Each noisy stream is
    # segmented by its own STSp channel (v0's, frozen); the same stream
    # cut by the clean self view's segments is reported beside it.
    salt_pepper: list[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.1, 0.2, 0.3, 0.4])
    denoise_median: int = 3
    # With the filter, a noisy stream's change is also taken over
    # 2 denoise_change_half_width frames (stsp.change_half_width).
    denoise_change_half_width: int = 4
    # Who performs: the partner's looks.
    partner: Partner = dataclasses.field(default_factory=Partner)
    # Which trained STSp reads a perspective camera: "pixels" (the channel
    # whose body-part detector is surest of the camera's depth image at
    # the recall's first frame; perception/routing.py) or "declared" (the
    # trained camera nearest by the scenario's azimuth and elevation: an
    # oracle, for ablation).
    routing: str = "pixels"
    behaviours: BehaviourRecall = dataclasses.field(
        default_factory=BehaviourRecall)


def _default_association() -> Babbling:
    # After babbling, the observer babbles each pair twice more with its
    # slow features frozen: what PF and STSa memorize must be in the
    # features recall will use (docs/scenario.md, "Association").
    return Babbling(actions=[], repetitions=2, duration_range_s=[1.0, 2.0],
                    pause_range_s=[0.6, 1.0], fluid_probability=0.0)


def _default_camera() -> CameraConfig:
    # 320 x 240, the DARwIn-OP camera's own resolution; RenderEngineGl, the
    # faster engine here (docs/scenario.md, "Camera").
    return CameraConfig(width=320, height=240, renderer_class="RenderEngineGl",
                        focal=CameraConfig.FovDegrees(y=46.0), fps=30.0,
                        background=Rgba(0.55, 0.60, 0.65, 1.0),
                        clipping_near=0.01, z_near=0.05, z_far=5.0)


def _default_plant() -> MultibodyPlantConfig:
    # SAP treats the PD gains implicitly, so 2 ms tracks as 1 ms did at
    # half the cost (docs/scenario.md, "Plant").
    return MultibodyPlantConfig(time_step=0.002,
                                discrete_contact_approximation="sap")


def _default_visualization() -> VisualizationConfig:
    return VisualizationConfig(publish_period=1 / 30, publish_proximity=False,
                               publish_contacts=False, publish_inertia=False)


@dataclasses.dataclass
class Scenario:
    """One run of mns-drake: the robots, the cameras, the schedule."""
    # The one seed every random choice flows from.
    random_seed: int = 0
    plant: MultibodyPlantConfig = dataclasses.field(
        default_factory=_default_plant)
    robot: Robot = dataclasses.field(default_factory=Robot)
    # Intrinsics and rate of every camera: the observer's head camera "v0"
    # and each 3-D perspective. Its pose fields are ignored (poses come from
    # the head mount and from `perspectives`).
    camera: CameraConfig = dataclasses.field(default_factory=_default_camera)
    # Cameras (untagged) and the paper's image rotations
    # (!ImageRotation).
    perspectives: list[typing.Union[Perspective, ImageRotation]] = \
        dataclasses.field(default_factory=_default_perspectives)
    viewpoint_variety: ViewpointVariety = dataclasses.field(
        default_factory=ViewpointVariety)
    babbling: Babbling = dataclasses.field(default_factory=Babbling)
    stsp: STSpConfig = dataclasses.field(default_factory=STSpConfig)
    f5: F5Config = dataclasses.field(default_factory=F5Config)
    association: Babbling = dataclasses.field(
        default_factory=_default_association)
    pf: PFConfig = dataclasses.field(default_factory=PFConfig)
    stsa: STSaConfig = dataclasses.field(default_factory=STSaConfig)
    recall: Recall = dataclasses.field(default_factory=Recall)
    ground_truth: GroundTruth = dataclasses.field(default_factory=GroundTruth)
    # The areas' output ports to log in every phase and save in
    # signals.npz, as SYSTEM.PORT patterns (shell-style wildcards): systems
    # stsp_<view>, f5, pf, stsa, aip, behaviours (`mns-drake plot` draws
    # them).
    log_signals: list[str] = dataclasses.field(default_factory=lambda: [
        "stsp_*.*", "f5.*", "pf.*", "stsa.*", "aip.*", "behaviours.*"])
    # Whole areas replaced by registered blocks (plugins/registry.py): area
    # (stsp, f5, pf, stsa, aip or behaviours) -> {name, settings}; empty:
    # the paper's.
    area_blocks: dict[str, Plugin] = dataclasses.field(default_factory=dict)
    # The poses and primitives babbled and recalled: Table 1's
    # (repertoires/table1.yaml) and any the scenario adds
    # (scenario/repertoire.py).
    repertoire: RepertoireConfig = dataclasses.field(
        default_factory=builtin_repertoire)
    # Meshcat: its publish_period sets the replay's frame rate; the LCM
    # fields are unused (Meshcat is driven directly).
    visualization: VisualizationConfig = dataclasses.field(
        default_factory=_default_visualization)

    def view_names(self, *, trained_only: bool = False) -> list[str]:
        return ["v0"] + [p.name for p in self.perspectives
                         if p.trained or not trained_only]

    def noise_streams(self) -> dict:
        """Name -> (density, median filter size) of each noisy copy of the
        self view recalled in the recall phase (the clean one is v0)."""
        r = self.recall
        streams = {}
        for d in r.salt_pepper:
            for median in (0, r.denoise_median):
                if d > 0 or median:
                    name = f"v0_sp{round(100 * d):02d}"
                    streams[name + (f"_median{median}" if median else "")] = \
                        (d, median)
        return streams

    def actions_of(self, schedule: Babbling) -> list[str]:
        """A later phase's actions (empty: the babbling's)."""
        return list(schedule.actions) or list(self.babbling.actions)

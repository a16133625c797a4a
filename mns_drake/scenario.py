"""The scenario: everything a run of mns-drake is configured by.

One dataclass schema in Drake's pattern (``examples/hardware_sim``): fields
are plain values or Drake's own config structs (``CameraConfig``,
``MultibodyPlantConfig``, ``VisualizationConfig``), loaded from YAML with
``pydrake.common.yaml.yaml_load_typed``. Several files may be given; each
later file is laid over the earlier ones. The defaults of ``Scenario`` are
the built-in default scenario (``diagrams/default.yaml`` spells them out).

Bad input raises ``ScenarioError`` naming the field, what was given and
what is allowed; the command line turns it into one line and exit status 2.

(No ``from __future__ import annotations`` here: ``yaml_load_typed`` reads
the dataclass field types, which must stay types, not strings.)
"""


import dataclasses
import fnmatch
import difflib
import math
import pathlib
import typing
import xml.etree.ElementTree as ET

import yaml
from pydrake.common.yaml import yaml_load_typed
from pydrake.geometry import Rgba
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant, MultibodyPlantConfig
from pydrake.systems.sensors import CameraConfig
from pydrake.visualization import VisualizationConfig

from mns_drake.robot.actions import LABELS
from mns_drake.robot.darwin_op import HEAD_TILT_DEFAULT, JOINT_NAMES
from mns_drake.robot.rendering import RENDERERS


# STSp's feature blocks, by scenario name.
FEATURE_BLOCKS = ("inc_ksfa", "linear_sfa", "pca")


class ScenarioError(ValueError):
    """A scenario file or field that cannot be used."""


@dataclasses.dataclass
class Perspective:
    """A viewpoint on the demonstrator besides the observer's own head camera.

    A ``camera`` perspective is a 3-D RgbdSensor at ``azimuth_deg`` around
    the demonstrator (0 = the observer's side, counterclockwise seen from
    above), ``elevation_deg`` above its chest height, ``distance_m`` from
    it, looking at it, rolled by ``roll_deg`` about the view axis. An
    ``image_rotation`` perspective is the paper's: the head camera's image
    rotated in its plane by ``roll_deg`` (azimuth, elevation and distance
    unused).
    """
    name: str = "v1"
    kind: str = "camera"
    azimuth_deg: float = 0.0
    elevation_deg: float = 10.0
    distance_m: float = 0.8
    roll_deg: float = 0.0
    # Whether the brain learns from this view (views never trained test
    # STSa's view invariance in the recall phase).
    trained: bool = True


def _default_perspectives() -> list[Perspective]:
    # The profiles (90, 270) look from above the shoulder: at elevation 10
    # the far arm is behind the body for every action, so BAR90 and RAR90
    # render the same STSp frame (squared distance < 0.005 against 1.78
    # for the raise itself) and no model can tell one-arm from two-arm
    # primitives there (recall 75 % on both). At 60 degrees both arms show
    # (nearest two actions' end frames 0.14 / 0.05 of the median raise).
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


@dataclasses.dataclass
class ViewpointVariety:
    """Viewpoint variety while babbling: beside each trained perspective
    camera, a camera whose pose is drawn anew every frame, uniformly within
    these ranges about the perspective's own (robot/scene.py,
    MovingViewpoints). That view's STSp learns view-tolerant slow features
    from the moving camera's frames, which are what STSa memorizes and
    recalls, and segments the fixed camera's frames with features learned
    from them as without it (learning/segmentation.py). All ranges 0: no
    moving cameras. With "association" in ``phases`` as well, each view's moving
    camera is also what STSa memorizes from, over the segments of the
    fixed camera."""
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
    # The kernel dictionary budget of the view-tolerant features: a
    # sector's frames need more atoms than one pose's (stsp.max_dictionary,
    # 150). With 150, the default scenario's trained views fell to 20-24
    # of 24 (docs/view_invariance.md).
    max_dictionary: int = 500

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
class STSp:
    """STSp, one channel per view: slow features and episodic segmentation.

    The defaults were tuned on diagrams/quick.yaml (see the issue note).
    """
    # The feature block: "inc_ksfa" (the paper), "linear_sfa" or "pca".
    features: str = "inc_ksfa"
    # Preprocessing: grey, then (optionally) a switching median filter of
    # this odd size (0 = none: pure black or white pixels take their
    # neighbourhood's median), then area-downsampled to this size, scaled
    # to [0, 1].
    image_width: int = 40
    image_height: int = 30
    median_filter: int = 0
    # Framing before downsampling: "none" (the camera's frame as it is) or
    # "body" (each phase's frames zoomed and turned so the demonstrator at
    # rest appears at the size and roll the channel learned it at: a camera
    # farther away or rolled; mns_drake/framing.py).
    framing: str = "body"
    # With "body": the frame STSp reads, zoomed by this about the centre
    # (at 1.3 the demonstrator with both arms overhead still fits, and a
    # camera up to 1.3x nearer than the one learned from shows no part of
    # the frame it did not see).
    framing_zoom: float = 1.0
    # Slow features used for the change delta (l of Eq 12).
    n_components: int = 16
    # Inc-KSFA: RBF width (1 / squared distance of [0, 1] images), the
    # dictionary budget and the residual a frame needs to join it.
    gamma: float = 0.2
    max_dictionary: int = 150
    ald_threshold: float = 0.01
    # linear_sfa / pca: principal directions tracked.
    max_rank: int = 60
    # Whitening floor, relative to the largest singular value.
    whiten_tol: float = 1e-3
    # Learning schedule: frame by frame at first, then in blocks (a novel
    # frame is learned at once). The SVD update dominates STSp's cost:
    # blocks of 20 frames instead of 10 halve it, and the default run's
    # tables stayed within 0.1 % (babbling 159 -> 127 s wall). With the
    # valley split, blocks of 40 kept them within 0.1 % again and every
    # recall rate (the one change: v3 takes the RLAF90 it cannot see for
    # its lower instead of failing); blocks of 30 before it cost v3 and v6
    # 1.3 %.
    warm_up_frames: int = 150
    block_frames: int = 40
    # Segmentation (Eq 13; the rule is in learning/segmentation.py): a
    # primitive starts where zeta, smoothed over 2 look_ahead + 1 frames,
    # rises above tau, and ends where it falls below tau_end. The paper's
    # single tau = 0.0125 starts primitives late (a smooth onset changes
    # the image by a sliver: zeta ~ 1e-4..1e-3 for the first frames) and
    # merges a raise with a lower that follows it without a pause.
    # 0.002 / 0.006 with two frames of look-ahead scored best over the
    # default and quick scenarios' logged zeta (the sweep is in the issue
    # note); anywhere in 1e-3..2e-3 / 5e-3..8e-3 is within 0.5 % of it.
    tau: float = 0.002
    tau_end: float = 0.006
    look_ahead: int = 2
    # A primitive is split at a valley of the smoothed zeta below
    # valley_ratio of its peak that rises valley_rise-fold within
    # valley_frames frames (a raise turning into its lower without a pause:
    # from behind, v4 joined one in three; 0 frames turns it off). Replayed
    # on three default runs' logged zeta: v4 94.0-95.3 -> 98.1 % start
    # accuracy, v1, v3, v6 of one run +1.2-2.8 %, the self view unchanged;
    # a rise of 5 instead of 8 also split one fast raise in the self view
    # (its zeta flickers between 0.002 and 1 of its peak at 2.8 rad/s).
    valley_ratio: float = 0.05
    valley_rise: float = 8.0
    valley_frames: int = 3
    min_frames: int = 6


@dataclasses.dataclass
class F5:
    """F5: motor classes by TGAR-HMM on the sensed arm joint angles."""
    # "tgar_hmm" (the paper) or "fixed_hmm" (the ablation: a left-to-right
    # HMM of ``fixed_states`` Gaussian states per class, re-trained by
    # batch Baum-Welch on every segment of its class).
    model: str = "tgar_hmm"
    fixed_states: int = 10
    # TGARM: vigilance rho (Eq 15), initial covariance Y (rad^2, times the
    # identity; the paper: diag(0.3)) and the covariance floor (rad^2).
    vigilance: float = 0.85
    initial_covariance: float = 0.3
    covariance_floor: float = 0.01
    # New states' prior and new edges' transition probability.
    pi0: float = 0.1
    a0: float = 0.1
    # The resonance (Eq 15, geometric mean over a segment's frames) a
    # segment needs to join a motor class; below it founds a new class.
    class_match: float = 0.3
    # Vigilance values of the compression/error sweep (Fig 13).
    sweep_vigilance: list[float] = dataclasses.field(
        default_factory=lambda: [0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.95])


@dataclasses.dataclass
class PF:
    """PF's TGAR-AM over the self view's slow features (Algorithm 2)."""
    # TGARM of each visual sub-network: vigilance, initial covariance Y
    # (times the identity) and floor. Slow features have unit variance over
    # babbling, but a few frames' difference in where a view cuts a
    # primitive moves its first and last frames by several units: at Y = 1
    # or 3 those fail the end tests of the resonance (quick scenario: 4-5
    # of 6 recalled per view), at 30 all pass; at 100 nodes grow too coarse
    # to tell primitives apart (2 of 6).
    vigilance: float = 0.85
    initial_covariance: float = 30.0
    covariance_floor: float = 0.01
    # The resonance (Eq 15, geometric mean over frames) a sequence needs to
    # be recalled; below it, recall fails.
    recall_match: float = 0.01


@dataclasses.dataclass
class STSa(PF):
    """STSa's TGAR-AM over every trained view (``enabled: false`` is the
    ablation without STSa and the AIP pathway: only the self view is
    recalled)."""
    enabled: bool = True


@dataclasses.dataclass
class Recall:
    """The recall phase: a partner performs primitives before the cameras.

    Its schedule draws a new order and new speeds from the seed;
    ``schedule.actions: []`` means the babbling's actions.
    """
    schedule: Babbling = dataclasses.field(default_factory=lambda: Babbling(
        actions=[], repetitions=1, duration_range_s=[1.0, 2.0],
        pause_range_s=[0.6, 1.0], fluid_probability=0.0))
    # Salt-and-pepper noise densities added to the self view's images
    # (Fig 15), each recalled with and without a median filter of size
    # ``denoise_median``. Noisy primitives are delimited by the clean self
    # view's segmentation (raw noisy frames never stop changing).
    salt_pepper: list[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.1, 0.2, 0.3, 0.4])
    denoise_median: int = 3


def _default_association() -> Babbling:
    # After babbling, the observer babbles each pair twice more with its
    # slow features frozen: what PF and STSa memorize must be in the
    # features recall will use (they drift while Inc-KSFA learns). Seen
    # once, a visual class is one sequence at one speed, and from a profile
    # a far arm's lower against the same lower with both arms came within
    # 1 % in resonance (default scenario, v5); twice, 40 %.
    return Babbling(actions=[], repetitions=2, duration_range_s=[1.0, 2.0],
                    pause_range_s=[0.6, 1.0], fluid_probability=0.0)


def _default_camera() -> CameraConfig:
    # 320 x 240 is the DARwIn-OP camera's own resolution. At the Webots
    # default 160 x 120 a limb's first movement stays sub-pixel for longer:
    # from a side view boundary F1 fell from 0.96 to 0.79 (quick scenario).
    # RenderEngineGl: 2.5-3x faster here than VTK (robot/rendering.py).
    return CameraConfig(width=320, height=240, renderer_class="RenderEngineGl",
                        focal=CameraConfig.FovDegrees(y=46.0), fps=30.0,
                        background=Rgba(0.55, 0.60, 0.65, 1.0),
                        clipping_near=0.01, z_near=0.05, z_far=5.0)


def _default_plant() -> MultibodyPlantConfig:
    # SAP treats the PD gains implicitly: 2 ms tracks as 1 ms did (quick
    # scenario: the same classes, imitation RMS 0.0113 -> 0.0114 rad) at
    # half the cost. At 4 ms (another 10 % of a run) the arms settle more
    # slowly and the self view's boundaries came a frame later (default
    # run: 98.8 / 98.2 -> 97.7 / 97.0 % start / end accuracy).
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
    perspectives: list[Perspective] = dataclasses.field(
        default_factory=_default_perspectives)
    viewpoint_variety: ViewpointVariety = dataclasses.field(
        default_factory=ViewpointVariety)
    babbling: Babbling = dataclasses.field(default_factory=Babbling)
    stsp: STSp = dataclasses.field(default_factory=STSp)
    f5: F5 = dataclasses.field(default_factory=F5)
    association: Babbling = dataclasses.field(
        default_factory=_default_association)
    pf: PF = dataclasses.field(default_factory=PF)
    stsa: STSa = dataclasses.field(default_factory=STSa)
    recall: Recall = dataclasses.field(default_factory=Recall)
    ground_truth: GroundTruth = dataclasses.field(default_factory=GroundTruth)
    # The areas' output ports to log in every phase and save in
    # signals.npz, as SYSTEM.PORT patterns (shell-style wildcards): systems
    # stsp_<view>, f5, pf, stsa, aip (`mns-drake plot` draws them).
    log_signals: list[str] = dataclasses.field(default_factory=lambda: [
        "stsp_*.*", "f5.*", "pf.*", "stsa.*", "aip.*"])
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


# ---------------------------------------------------------------------------
# Loading.


def _schema_fields(schema) -> dict[str, typing.Any] | None:
    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        return {f.name: hints[f.name] for f in dataclasses.fields(schema)}
    fields = getattr(schema, "__fields__", None)
    if fields is not None:
        return {f.name: f.type for f in fields}
    return None


def _check_keys(data, schema, path: str) -> None:
    """Names the first unknown key in ``data``, with the nearest valid one."""
    fields = _schema_fields(schema)
    if fields is None or not isinstance(data, dict):
        origin = typing.get_origin(schema)
        if origin is list and isinstance(data, list):
            (item,) = typing.get_args(schema)
            for i, value in enumerate(data):
                _check_keys(value, item, f"{path}[{i}]")
        return
    for key, value in data.items():
        if key not in fields:
            near = difflib.get_close_matches(str(key), fields, n=1)
            hint = f"; did you mean '{near[0]}'?" if near else ""
            where = f"{path}.{key}" if path else str(key)
            raise ScenarioError(
                f"unknown scenario field '{where}'{hint} (allowed: "
                f"{', '.join(fields)})")
        _check_keys(value, fields[key], f"{path}.{key}" if path else key)


class _TaggedLoader(yaml.SafeLoader):
    """PyYAML's safe loader, reading Drake's type tags (``!FovDegrees``) as
    plain values; only used to check field names before Drake loads."""


def _untagged(loader, suffix, node):
    if isinstance(node, yaml.MappingNode):
        return loader.construct_mapping(node, deep=True)
    if isinstance(node, yaml.SequenceNode):
        return loader.construct_sequence(node, deep=True)
    return loader.construct_scalar(node)


_TaggedLoader.add_multi_constructor("!", _untagged)


def load_scenario(paths=(), *, overrides: str | None = None,
                  base: tuple[str, str] | None = None) -> Scenario:
    """Loads scenario files in order, each laid over the ones before.

    No path gives the built-in default scenario. ``overrides`` is YAML text
    laid over everything (the command line's ``--set``); ``base`` (name,
    YAML text) is laid first (a model file's scenario).
    """
    scenario = Scenario()
    sources = ([base] if base else []) + [(str(p), None) for p in paths]
    if overrides:
        sources.append(("overrides", overrides))
    for name, text in sources:
        if text is None:
            path = pathlib.Path(name)
            if not path.is_file():
                raise ScenarioError(f"scenario file '{name}' does not exist")
            text = path.read_text()
        try:
            data = yaml.load(text, Loader=_TaggedLoader) or {}
        except yaml.YAMLError as e:
            raise ScenarioError(f"scenario file '{name}' is not valid YAML: "
                                f"{str(e).splitlines()[0]}") from None
        if not isinstance(data, dict):
            raise ScenarioError(f"scenario file '{name}' must hold a mapping "
                                "of field names to values")
        _check_keys(data, Scenario, "")
        try:
            scenario = yaml_load_typed(schema=Scenario, data=text,
                                       defaults=scenario)
        except (RuntimeError, ValueError, TypeError) as e:
            raise ScenarioError(f"scenario file '{name}': "
                                f"{str(e).splitlines()[0]}") from None
    validate(scenario)
    return scenario


# ---------------------------------------------------------------------------
# Validation.


def _require(ok: bool, field: str, value, allowed: str) -> None:
    if not ok:
        raise ScenarioError(
            f"scenario field '{field}' = {value!r} is out of range "
            f"(allowed: {allowed})")


def _finite(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)


def _check_range_pair(value, field: str, lo: float, hi: float) -> None:
    _require(isinstance(value, list) and len(value) == 2
             and all(_finite(v) for v in value)
             and lo <= value[0] <= value[1] <= hi,
             field, value, f"[min, max] with {lo} <= min <= max <= {hi}")


def _check_urdf(path: str) -> None:
    """Names the problem of a replacement URDF: missing, malformed (with
    the line), or not a DARwIn-OP that the mirror and cameras can use."""
    where = f"scenario field 'robot.urdf': file '{path}'"
    file = pathlib.Path(path)
    if not file.is_file():
        raise ScenarioError(f"{where} does not exist")
    try:
        root = ET.parse(file).getroot()
    except ET.ParseError as e:
        line, column = e.position
        raise ScenarioError(f"{where} is not well-formed XML: line {line}, "
                            f"column {column}") from None
    joints = {j.get("name") for j in root.iter("joint")
              if j.get("type") == "revolute"}
    missing = [n for n in JOINT_NAMES if n not in joints]
    if root.tag != "robot" or missing:
        raise ScenarioError(f"{where} is not a DARwIn-OP model: missing the "
                            f"revolute joints {', '.join(missing)}")
    if "head_camera" not in {link.get("name") for link in root.iter("link")}:
        raise ScenarioError(f"{where} has no 'head_camera' link")
    for link in root.iter("link"):
        for mass in link.iter("mass"):
            if not float(mass.get("value", "nan")) > 0:
                raise ScenarioError(f"{where}: link '{link.get('name')}' "
                                    "has a mass that is not > 0")
    plant = MultibodyPlant(0.0)
    # Drake's parser needs a model instance besides the world's to report a
    # failure as an error rather than abort.
    plant.AddModelInstance("urdf_check")
    try:
        Parser(plant).AddModels(str(file))
    except RuntimeError as e:
        raise ScenarioError(f"{where}: {str(e).splitlines()[0]}") from None


def _check_schedule(s: Scenario, name: str) -> None:
    b = s
    for part in name.split("."):
        b = getattr(b, part)
    _require(len(b.actions) > 0 or name != "babbling", f"{name}.actions",
             b.actions, "a non-empty list of Table 1 labels")
    for i, label in enumerate(b.actions):
        _require(label in LABELS, f"{name}.actions[{i}]", label,
                 ", ".join(LABELS))
    _require(isinstance(b.repetitions, int) and 1 <= b.repetitions <= 100,
             f"{name}.repetitions", b.repetitions, "1..100")
    _check_range_pair(b.duration_range_s, f"{name}.duration_range_s",
                      0.3, 10.0)
    _check_range_pair(b.pause_range_s, f"{name}.pause_range_s", 0.0, 10.0)
    _require(_finite(b.fluid_probability) and 0 <= b.fluid_probability <= 1,
             f"{name}.fluid_probability", b.fluid_probability, "[0, 1]")


def _check_tgarm(m, name: str, unit: str = "") -> None:
    """A TGARM's vigilance, initial covariance Y and covariance floor."""
    _require(_finite(m.vigilance) and 0 < m.vigilance < 1,
             f"{name}.vigilance", m.vigilance, "(0, 1)")
    _require(_finite(m.initial_covariance) and m.initial_covariance > 0,
             f"{name}.initial_covariance", m.initial_covariance,
             f"> 0{unit}")
    _require(_finite(m.covariance_floor)
             and 0 < m.covariance_floor <= m.initial_covariance,
             f"{name}.covariance_floor", m.covariance_floor,
             f"(0, {name}.initial_covariance]")


def _check_memory(m, name: str) -> None:
    _check_tgarm(m, name)
    _require(_finite(m.recall_match) and 0 <= m.recall_match < 1,
             f"{name}.recall_match", m.recall_match, "[0, 1)")


def validate(s: Scenario) -> None:
    """Checks every field against its allowed range."""
    _require(isinstance(s.random_seed, int) and 0 <= s.random_seed < 2**32,
             "random_seed", s.random_seed, "an integer in [0, 2^32)")
    _require(_finite(s.plant.time_step) and 0 < s.plant.time_step <= 0.01,
             "plant.time_step", s.plant.time_step, "(0, 0.01] s")
    r = s.robot
    _require(r.motion in ("pd", "kinematic"), "robot.motion", r.motion,
             "'pd' or 'kinematic'")
    _require(_finite(r.kp) and 0 < r.kp <= 1e4, "robot.kp", r.kp,
             "(0, 1e4] N m/rad")
    _require(_finite(r.kd) and 0 <= r.kd <= 1e3, "robot.kd", r.kd,
             "[0, 1e3] N m s/rad")
    _require(_finite(r.head_tilt_rad) and -0.36 <= r.head_tilt_rad <= 0.94,
             "robot.head_tilt_rad", r.head_tilt_rad,
             "[-0.36, 0.94] rad (the joint limits)")
    _require(_finite(r.mirror_distance_m)
             and 0.2 <= r.mirror_distance_m <= 3.0,
             "robot.mirror_distance_m", r.mirror_distance_m, "[0.2, 3.0] m "
             "(closer and the robots' arms collide)")
    if r.urdf:
        _check_urdf(r.urdf)
    c = s.camera
    _require(isinstance(c.width, int) and 16 <= c.width <= 1280,
             "camera.width", c.width, "16..1280 pixels")
    _require(isinstance(c.height, int) and 12 <= c.height <= 960,
             "camera.height", c.height, "12..960 pixels")
    _require(_finite(c.fps) and 1 <= c.fps <= 120, "camera.fps", c.fps,
             "[1, 120] Hz")
    _require(c.renderer_class in RENDERERS, "camera.renderer_class",
             c.renderer_class, " | ".join(RENDERERS))
    names = set()
    for i, p in enumerate(s.perspectives):
        f = f"perspectives[{i}]"
        _require(isinstance(p.name, str) and p.name.isidentifier()
                 and p.name != "v0" and p.name not in names,
                 f"{f}.name", p.name,
                 "a unique identifier other than 'v0' (the head camera)")
        names.add(p.name)
        _require(p.kind in ("camera", "image_rotation"), f"{f}.kind", p.kind,
                 "'camera' or 'image_rotation'")
        _require(_finite(p.azimuth_deg) and -360 <= p.azimuth_deg <= 360,
                 f"{f}.azimuth_deg", p.azimuth_deg, "[-360, 360] deg")
        _require(_finite(p.elevation_deg) and -60 <= p.elevation_deg <= 80,
                 f"{f}.elevation_deg", p.elevation_deg, "[-60, 80] deg")
        _require(_finite(p.distance_m) and 0.4 <= p.distance_m <= 5.0,
                 f"{f}.distance_m", p.distance_m, "[0.4, 5.0] m")
        _require(_finite(p.roll_deg) and -360 <= p.roll_deg <= 360,
                 f"{f}.roll_deg", p.roll_deg, "[-360, 360] deg")
    v = s.viewpoint_variety
    for i, phase in enumerate(v.phases):
        _require(phase in ("babbling", "association"),
                 f"viewpoint_variety.phases[{i}]", phase,
                 "'babbling' or 'association'")
    for name, hi in (("azimuth_deg", 90), ("elevation_deg", 45),
                     ("roll_deg", 45)):
        value = getattr(v, name)
        _require(_finite(value) and 0 <= value <= hi,
                 f"viewpoint_variety.{name}", value, f"[0, {hi}] deg")
    _check_range_pair(v.distance_scale, "viewpoint_variety.distance_scale",
                      0.5, 2.0)
    _require(isinstance(v.max_dictionary, int)
             and 2 <= v.max_dictionary <= 2000,
             "viewpoint_variety.max_dictionary", v.max_dictionary, "2..2000")
    for name in ("babbling", "association", "recall.schedule"):
        _check_schedule(s, name)
    g = s.ground_truth
    _require(_finite(g.speed_threshold_rad_s)
             and 0 < g.speed_threshold_rad_s <= 0.1,
             "ground_truth.speed_threshold_rad_s", g.speed_threshold_rad_s,
             "(0, 0.1] rad/s")
    _require(isinstance(g.min_frames, int) and 1 <= g.min_frames <= 30,
             "ground_truth.min_frames", g.min_frames, "1..30")
    a = s.stsp
    _require(a.features in FEATURE_BLOCKS, "stsp.features", a.features,
             " | ".join(FEATURE_BLOCKS))
    _require(isinstance(a.image_width, int) and 4 <= a.image_width
             <= c.width, "stsp.image_width", a.image_width,
             f"4..camera.width ({c.width})")
    _require(isinstance(a.image_height, int) and 3 <= a.image_height
             <= c.height, "stsp.image_height", a.image_height,
             f"3..camera.height ({c.height})")
    _require(a.framing in ("none", "body"), "stsp.framing", a.framing,
             "'none' or 'body'")
    _require(_finite(a.framing_zoom) and 0.5 <= a.framing_zoom <= 2.0,
             "stsp.framing_zoom", a.framing_zoom, "[0.5, 2.0]")
    _require(a.median_filter in (0, 3, 5, 7), "stsp.median_filter",
             a.median_filter, "0 (none), 3, 5 or 7")
    _require(isinstance(a.n_components, int) and 1 <= a.n_components <= 200,
             "stsp.n_components", a.n_components, "1..200")
    _require(_finite(a.gamma) and a.gamma > 0, "stsp.gamma", a.gamma, "> 0")
    _require(isinstance(a.max_dictionary, int)
             and 2 <= a.max_dictionary <= 2000, "stsp.max_dictionary",
             a.max_dictionary, "2..2000")
    _require(_finite(a.ald_threshold) and 0 < a.ald_threshold < 1,
             "stsp.ald_threshold", a.ald_threshold, "(0, 1)")
    _require(isinstance(a.max_rank, int) and 1 <= a.max_rank <= 2000,
             "stsp.max_rank", a.max_rank, "1..2000")
    _require(_finite(a.whiten_tol) and 0 < a.whiten_tol < 1,
             "stsp.whiten_tol", a.whiten_tol, "(0, 1)")
    _require(isinstance(a.warm_up_frames, int) and a.warm_up_frames >= 0,
             "stsp.warm_up_frames", a.warm_up_frames, ">= 0")
    _require(isinstance(a.block_frames, int) and 1 <= a.block_frames <= 100,
             "stsp.block_frames", a.block_frames, "1..100")
    _require(_finite(a.tau) and a.tau > 0, "stsp.tau", a.tau, "> 0")
    _require(_finite(a.tau_end) and a.tau_end >= a.tau, "stsp.tau_end",
             a.tau_end, ">= stsp.tau")
    _require(isinstance(a.look_ahead, int) and 0 <= a.look_ahead <= 10,
             "stsp.look_ahead", a.look_ahead, "0..10")
    _require(_finite(a.valley_ratio) and 0 < a.valley_ratio < 1,
             "stsp.valley_ratio", a.valley_ratio, "(0, 1)")
    _require(_finite(a.valley_rise) and a.valley_rise > 1,
             "stsp.valley_rise", a.valley_rise, "> 1")
    _require(isinstance(a.valley_frames, int) and 0 <= a.valley_frames <= 10,
             "stsp.valley_frames", a.valley_frames, "0..10")
    _require(isinstance(a.min_frames, int) and 1 <= a.min_frames <= 60,
             "stsp.min_frames", a.min_frames, "1..60")
    f = s.f5
    _require(f.model in ("tgar_hmm", "fixed_hmm"), "f5.model", f.model,
             "tgar_hmm | fixed_hmm")
    _require(isinstance(f.fixed_states, int) and 2 <= f.fixed_states <= 100,
             "f5.fixed_states", f.fixed_states, "2..100")
    _check_tgarm(f, "f5", " rad^2")
    for name in ("pi0", "a0", "class_match"):
        value = getattr(f, name)
        _require(_finite(value) and 0 < value < 1, f"f5.{name}", value,
                 "(0, 1)")
    _require(len(f.sweep_vigilance) >= 2 and all(
        _finite(v) and 0 < v < 1 for v in f.sweep_vigilance),
        "f5.sweep_vigilance", f.sweep_vigilance,
        "two or more values in (0, 1)")
    _check_memory(s.pf, "pf")
    _check_memory(s.stsa, "stsa")
    _require(isinstance(s.stsa.enabled, bool), "stsa.enabled",
             s.stsa.enabled, "true or false")
    r = s.recall
    _require(len(r.salt_pepper) > 0 and all(
        _finite(d) and 0 <= d < 1 for d in r.salt_pepper),
        "recall.salt_pepper", r.salt_pepper, "densities in [0, 1)")
    _require(r.denoise_median in (3, 5, 7), "recall.denoise_median",
             r.denoise_median, "3, 5 or 7")
    areas = ["f5", "pf", "stsa", "aip"] + [
        f"stsp_{v}" for v in s.view_names() + list(s.noise_streams())]
    for i, pattern in enumerate(s.log_signals):
        _require(isinstance(pattern, str) and pattern.count(".") == 1
                 and any(fnmatch.fnmatchcase(area, pattern.split(".")[0])
                         for area in areas), f"log_signals[{i}]", pattern,
                 "SYSTEM.PORT, SYSTEM matching one of " + ", ".join(areas))
    _require(_finite(s.visualization.publish_period)
             and 1e-3 <= s.visualization.publish_period <= 1.0,
             "visualization.publish_period", s.visualization.publish_period,
             "[0.001, 1] s")

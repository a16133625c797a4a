"""Every scenario value against its allowed range (after loading; the
types were checked by ``loading``)."""


import fnmatch
import xml.etree.ElementTree as ET

from mns_drake.robot.darwin_op import JOINT_NAMES, URDF_PATH
from mns_drake.robot.rendering import RENDERERS
from mns_drake.robot.repertoire import RepertoireError
from mns_drake.robot.urdf import check_urdf, joint_limits
from mns_drake.scenario.areas import AREAS, Plugin
from mns_drake.scenario.errors import ScenarioError, finite, require
from mns_drake.scenario.schema import (
    BODY_PARTS_FROM,
    TOLERANT_INPUTS,
    Scenario,
)


def _check_range_pair(value, field: str, lo: float, hi: float) -> None:
    require(isinstance(value, list) and len(value) == 2
             and all(finite(v) for v in value)
             and lo <= value[0] <= value[1] <= hi,
             field, value, f"[min, max] with {lo} <= min <= max <= {hi}")


def _check_schedule(s: Scenario, name: str) -> None:
    b = s
    for part in name.split("."):
        b = getattr(b, part)
    labels = list(s.repertoire.primitives)
    require(len(b.actions) > 0 or name != "babbling", f"{name}.actions",
             b.actions, "a non-empty list of the repertoire's labels")
    for i, label in enumerate(b.actions):
        require(label in labels, f"{name}.actions[{i}]", label,
                 ", ".join(labels))
    require(isinstance(b.repetitions, int) and 1 <= b.repetitions <= 100,
             f"{name}.repetitions", b.repetitions, "1..100")
    _check_range_pair(b.duration_range_s, f"{name}.duration_range_s",
                      0.3, 10.0)
    _check_range_pair(b.pause_range_s, f"{name}.pause_range_s", 0.0, 10.0)
    require(finite(b.fluid_probability) and 0 <= b.fluid_probability <= 1,
             f"{name}.fluid_probability", b.fluid_probability, "[0, 1]")


def _check_tgarm(m, name: str, unit: str = "") -> None:
    """A TGARM's vigilance, initial covariance Y and covariance floor."""
    require(finite(m.vigilance) and 0 < m.vigilance < 1,
             f"{name}.vigilance", m.vigilance, "(0, 1)")
    require(finite(m.initial_covariance) and m.initial_covariance > 0,
             f"{name}.initial_covariance", m.initial_covariance,
             f"> 0{unit}")
    require(finite(m.covariance_floor)
             and 0 < m.covariance_floor <= m.initial_covariance,
             f"{name}.covariance_floor", m.covariance_floor,
             f"(0, {name}.initial_covariance]")


def _check_memory(m, name: str) -> None:
    m.memory.check(f"{name}.memory")
    _check_tgarm(m, name)
    require(finite(m.recall_match) and 0 <= m.recall_match < 1,
             f"{name}.recall_match", m.recall_match, "[0, 1)")
    require(isinstance(m.vigilance_features, int)
             and 0 <= m.vigilance_features <= 200,
             f"{name}.vigilance_features", m.vigilance_features,
             "0..200 (0: each vigilance as given)")
    require(m.vigilance_features == 0 or not isinstance(m.memory, Plugin),
             f"{name}.vigilance_features", m.vigilance_features,
             "0 with a !Plugin memory (its settings are its own)")


def validate(s: Scenario) -> None:
    """Checks every field against its allowed range."""
    _check_robot(s)
    _check_repertoire(s)
    _check_cameras(s)
    _check_variety(s)
    for name in ("babbling", "association", "recall.schedule"):
        _check_schedule(s, name)
    _check_ground_truth(s)
    _check_stsp(s)
    _check_f5(s)
    _check_stsa(s)
    _check_recall(s)
    _check_blocks_and_outputs(s)


def _check_repertoire(s: Scenario) -> None:
    """Every joint and pose the repertoire names exists, every pose is
    within the robot's joint limits (and its twin's), and every primitive
    lies on a walk from rest and back."""
    try:
        repertoire = s.repertoire.model()
        lower, upper = joint_limits(s.robot.urdf or URDF_PATH, JOINT_NAMES)
        repertoire.check_limits(lower, upper, s.robot.head_tilt_rad)
    except RepertoireError as e:
        raise ScenarioError(
            f"scenario field '{e.field}': {e.message}") from None
    for label, p in s.repertoire.primitives.items():
        if p.duration_range_s:
            _check_range_pair(p.duration_range_s,
                              f"repertoire.primitives.{label}."
                              "duration_range_s", 0.3, 10.0)


def _check_robot(s: Scenario) -> None:
    """The seed, the plant, the robots and the partner's looks."""
    require(isinstance(s.random_seed, int) and 0 <= s.random_seed < 2**32,
             "random_seed", s.random_seed, "an integer in [0, 2^32)")
    require(finite(s.plant.time_step) and 0 < s.plant.time_step <= 0.01,
             "plant.time_step", s.plant.time_step, "(0, 0.01] s")
    r = s.robot
    require(r.motion in ("pd", "kinematic"), "robot.motion", r.motion,
             "'pd' or 'kinematic'")
    require(finite(r.kp) and 0 < r.kp <= 1e4, "robot.kp", r.kp,
             "(0, 1e4] N m/rad")
    require(finite(r.kd) and 0 <= r.kd <= 1e3, "robot.kd", r.kd,
             "[0, 1e3] N m s/rad")
    require(finite(r.head_tilt_rad) and -0.36 <= r.head_tilt_rad <= 0.94,
             "robot.head_tilt_rad", r.head_tilt_rad,
             "[-0.36, 0.94] rad (the joint limits)")
    require(finite(r.mirror_distance_m)
             and 0.2 <= r.mirror_distance_m <= 3.0,
             "robot.mirror_distance_m", r.mirror_distance_m, "[0.2, 3.0] m "
             "(closer and the robots' arms collide)")
    if r.urdf:
        try:
            check_urdf(r.urdf)
        except ValueError as e:
            raise ScenarioError(f"scenario field 'robot.urdf': {e}") from None
    _check_partner(s.recall.partner, r.urdf)


def _check_cameras(s: Scenario) -> None:
    """The camera and the perspectives."""
    c = s.camera
    require(isinstance(c.width, int) and 16 <= c.width <= 1280,
             "camera.width", c.width, "16..1280 pixels")
    require(isinstance(c.height, int) and 12 <= c.height <= 960,
             "camera.height", c.height, "12..960 pixels")
    require(finite(c.fps) and 1 <= c.fps <= 120, "camera.fps", c.fps,
             "[1, 120] Hz")
    require(c.renderer_class in RENDERERS, "camera.renderer_class",
             c.renderer_class, " | ".join(RENDERERS))
    names = set()
    for i, p in enumerate(s.perspectives):
        f = f"perspectives[{i}]"
        require(isinstance(p.name, str) and p.name.isidentifier()
                 and p.name != "v0" and p.name not in names,
                 f"{f}.name", p.name,
                 "a unique identifier other than 'v0' (the head camera)")
        names.add(p.name)
        p.check(f)


def _check_variety(s: Scenario) -> None:
    """Viewpoint variety."""
    v = s.viewpoint_variety
    for i, phase in enumerate(v.phases):
        require(phase in ("babbling", "association"),
                 f"viewpoint_variety.phases[{i}]", phase,
                 "'babbling' or 'association'")
    for name, hi in (("azimuth_deg", 90), ("elevation_deg", 45),
                     ("roll_deg", 45), ("detector_azimuth_deg", 90),
                     ("detector_elevation_deg", 45)):
        value = getattr(v, name)
        require(finite(value) and 0 <= value <= hi,
                 f"viewpoint_variety.{name}", value, f"[0, {hi}] deg")
    require(isinstance(v.detector_pixel_stride, int)
             and 1 <= v.detector_pixel_stride <= 8,
             "viewpoint_variety.detector_pixel_stride",
             v.detector_pixel_stride, "1..8")
    require(isinstance(v.detector_frame_stride, int)
             and 1 <= v.detector_frame_stride <= 60,
             "viewpoint_variety.detector_frame_stride",
             v.detector_frame_stride, "1..60")
    _check_range_pair(v.distance_scale, "viewpoint_variety.distance_scale",
                      0.5, 2.0)
    require(isinstance(v.max_dictionary, int)
             and 2 <= v.max_dictionary <= 2000,
             "viewpoint_variety.max_dictionary", v.max_dictionary, "2..2000")
    require(isinstance(v.block_frames, int)
             and 1 <= v.block_frames <= 10000,
             "viewpoint_variety.block_frames", v.block_frames, "1..10000")
    require(isinstance(v.n_components, int) and 0 <= v.n_components <= 200,
             "viewpoint_variety.n_components", v.n_components,
             "0..200 (0: stsp.n_components)")
    require(v.tolerant_input in TOLERANT_INPUTS,
             "viewpoint_variety.tolerant_input", v.tolerant_input,
             " | ".join(TOLERANT_INPUTS))
    require(v.body_parts_from in BODY_PARTS_FROM,
             "viewpoint_variety.body_parts_from", v.body_parts_from,
             " | ".join(BODY_PARTS_FROM))
    require(finite(v.body_parts_gamma) and v.body_parts_gamma > 0,
             "viewpoint_variety.body_parts_gamma", v.body_parts_gamma, "> 0")


def _check_ground_truth(s: Scenario) -> None:
    """The joint-based ground truth."""
    g = s.ground_truth
    require(finite(g.speed_threshold_rad_s)
             and 0 < g.speed_threshold_rad_s <= 0.1,
             "ground_truth.speed_threshold_rad_s", g.speed_threshold_rad_s,
             "(0, 0.1] rad/s")
    require(isinstance(g.min_frames, int) and 1 <= g.min_frames <= 30,
             "ground_truth.min_frames", g.min_frames, "1..30")


def _check_stsp(s: Scenario) -> None:
    """STSp's settings (its frames at most the camera's)."""
    c = s.camera
    a = s.stsp
    a.features.check("stsp.features")
    require(isinstance(a.image_width, int) and 4 <= a.image_width
             <= c.width, "stsp.image_width", a.image_width,
             f"4..camera.width ({c.width})")
    require(isinstance(a.image_height, int) and 3 <= a.image_height
             <= c.height, "stsp.image_height", a.image_height,
             f"3..camera.height ({c.height})")
    require(a.framing in ("none", "body"), "stsp.framing", a.framing,
             "'none' or 'body'")
    require(finite(a.framing_zoom) and 0.5 <= a.framing_zoom <= 2.0,
             "stsp.framing_zoom", a.framing_zoom, "[0.5, 2.0]")
    require(a.median_filter in (0, 3, 5, 7), "stsp.median_filter",
             a.median_filter, "0 (none), 3, 5 or 7")
    require(isinstance(a.n_components, int) and 1 <= a.n_components <= 200,
             "stsp.n_components", a.n_components, "1..200")
    require(isinstance(a.segmentation_components, int)
            and 0 <= a.segmentation_components <= a.n_components,
            "stsp.segmentation_components", a.segmentation_components,
            f"0..stsp.n_components ({a.n_components}; 0: all)")
    require(finite(a.whiten_tol) and 0 < a.whiten_tol < 1,
             "stsp.whiten_tol", a.whiten_tol, "(0, 1)")
    require(isinstance(a.warm_up_frames, int) and a.warm_up_frames >= 0,
             "stsp.warm_up_frames", a.warm_up_frames, ">= 0")
    require(isinstance(a.block_frames, int) and 1 <= a.block_frames <= 100,
             "stsp.block_frames", a.block_frames, "1..100")
    require(finite(a.tau) and a.tau > 0, "stsp.tau", a.tau, "> 0")
    require(finite(a.tau_end) and a.tau_end >= a.tau, "stsp.tau_end",
             a.tau_end, ">= stsp.tau")
    require(isinstance(a.look_ahead, int) and 0 <= a.look_ahead <= 10,
             "stsp.look_ahead", a.look_ahead, "0..10")
    require(finite(a.valley_ratio) and 0 < a.valley_ratio < 1,
             "stsp.valley_ratio", a.valley_ratio, "(0, 1)")
    require(finite(a.valley_rise) and a.valley_rise > 1,
             "stsp.valley_rise", a.valley_rise, "> 1")
    require(isinstance(a.valley_frames, int) and 0 <= a.valley_frames <= 10,
             "stsp.valley_frames", a.valley_frames, "0..10")
    require(isinstance(a.min_frames, int) and 1 <= a.min_frames <= 60,
             "stsp.min_frames", a.min_frames, "1..60")
    require(a.self_view_median_filter in (0, 3, 5, 7),
            "stsp.self_view_median_filter", a.self_view_median_filter,
            "0 (none), 3, 5 or 7")
    require(finite(a.noise_floor_factor) and 0 <= a.noise_floor_factor <= 100,
            "stsp.noise_floor_factor", a.noise_floor_factor, "[0, 100]")
    require(isinstance(a.noise_floor_frames, int)
            and 1 <= a.noise_floor_frames <= 3000, "stsp.noise_floor_frames",
            a.noise_floor_frames, "1..3000")
    require(isinstance(a.change_half_width, int)
            and 0 <= a.change_half_width <= 10, "stsp.change_half_width",
            a.change_half_width, "0..10")


def _check_f5(s: Scenario) -> None:
    """F5's settings."""
    f = s.f5
    f.model.check("f5.model")
    _check_tgarm(f, "f5", " rad^2")
    require(finite(f.class_match) and 0 < f.class_match < 1,
            "f5.class_match", f.class_match, "(0, 1)")
    require(len(f.sweep_vigilance) >= 2 and all(
        finite(v) and 0 < v < 1 for v in f.sweep_vigilance),
        "f5.sweep_vigilance", f.sweep_vigilance,
        "two or more values in (0, 1)")


def _check_stsa(s: Scenario) -> None:
    """PF's and STSa's memories and STSa's recall tests."""
    _check_memory(s.pf, "pf")
    _check_memory(s.stsa, "stsa")
    require(isinstance(s.stsa.enabled, bool), "stsa.enabled",
             s.stsa.enabled, "true or false")
    a = s.stsa
    require(finite(a.own_view_end_vigilance)
             and 0 < a.own_view_end_vigilance < 1,
             "stsa.own_view_end_vigilance", a.own_view_end_vigilance,
             "(0, 1)")
    require(finite(a.own_view_loose_end_vigilance)
             and 0 <= a.own_view_loose_end_vigilance
             < a.own_view_end_vigilance,
             "stsa.own_view_loose_end_vigilance",
             a.own_view_loose_end_vigilance,
             "[0, own_view_end_vigilance) (0: no second try)")
    # Recall tests that 0 switches off.
    for block, name, off in (
            ("pf", "path_vigilance", "no path test"),
            ("stsa", "own_view_loose_path_vigilance", "no path test"),
            ("stsa", "known_view_path_vigilance", "no path test"),
            ("stsa", "new_direction_path_vigilance", "no path test"),
            ("stsa", "own_view_tolerant_end_vigilance", "no check")):
        value = getattr(getattr(s, block), name)
        require(finite(value) and 0 <= value < 1, f"{block}.{name}", value,
                f"[0, 1) (0: {off})")
    require(all(finite(v) and 0 < v < 1
                for v in a.new_direction_end_vigilance),
             "stsa.new_direction_end_vigilance",
             a.new_direction_end_vigilance,
             "vigilances in (0, 1), tried in turn ([]: the memory's)")
    require(a.new_direction_loose_ends in (1, 2)
             and not isinstance(a.new_direction_loose_ends, bool),
             "stsa.new_direction_loose_ends", a.new_direction_loose_ends,
             "1 or 2 (end frames that may pass a looser test alone)")


def _check_recall(s: Scenario) -> None:
    """The recall phase's settings."""
    r = s.recall
    require(len(r.salt_pepper) > 0 and all(
        finite(d) and 0 <= d < 1 for d in r.salt_pepper),
        "recall.salt_pepper", r.salt_pepper, "densities in [0, 1)")
    # Each density names its stream by its percent: two in one percent
    # would be one stream.
    percents = [round(100 * d) for d in r.salt_pepper]
    require(len(set(percents)) == len(percents), "recall.salt_pepper",
            r.salt_pepper, "densities at least a percent apart, each once")
    require(r.routing in ("pixels", "declared"), "recall.routing",
            r.routing, "pixels | declared")
    require(r.denoise_median in (3, 5, 7), "recall.denoise_median",
             r.denoise_median, "3, 5 or 7")
    require(isinstance(r.denoise_change_half_width, int)
            and 0 <= r.denoise_change_half_width <= 10,
            "recall.denoise_change_half_width", r.denoise_change_half_width,
            "0..10")
    _check_behaviour_recall(s)


def _check_behaviour_recall(s: Scenario) -> None:
    """The behaviours the partner performs, and how often."""
    b, name = s.recall.behaviours, "recall.behaviours"
    known = list(s.repertoire.behaviours)
    for i, behaviour in enumerate(b.names):
        require(behaviour in known, f"{name}.names[{i}]", behaviour,
                ", ".join(known) or "the repertoire's behaviours (it has "
                "none: add them under repertoire.behaviours)")
    require(len(set(b.names)) == len(b.names), f"{name}.names", b.names,
            "each behaviour once")
    for field, lo in (("watched", 1), ("repetitions", 0),
                      ("unknown_chains", 0)):
        value = getattr(b, field)
        require(isinstance(value, int) and lo <= value <= 100,
                f"{name}.{field}", value, f"{lo}..100")
    _check_range_pair(b.pause_range_s, f"{name}.pause_range_s", 0.0, 10.0)
    require(finite(b.chain_gap_s) and 0 < b.chain_gap_s
            < b.pause_range_s[0], f"{name}.chain_gap_s", b.chain_gap_s,
            "(0, pause_range_s's min) s: a pause between chains must end "
            "one")


def _check_blocks_and_outputs(s: Scenario) -> None:
    """The area blocks, the logged signals and the visualization."""
    for area, block in s.area_blocks.items():
        require(area in AREAS, "area_blocks", area,
                "keys among " + ", ".join(AREAS))
        block.check(f"area_blocks.{area}")
    areas = ["f5", "pf", "stsa", "aip", "behaviours"] + [
        f"stsp_{v}" for v in s.view_names() + list(s.noise_streams())]
    for i, pattern in enumerate(s.log_signals):
        require(isinstance(pattern, str) and pattern.count(".") == 1
                 and any(fnmatch.fnmatchcase(area, pattern.split(".")[0])
                         for area in areas), f"log_signals[{i}]", pattern,
                 "SYSTEM.PORT, SYSTEM matching one of " + ", ".join(areas))
    require(finite(s.visualization.publish_period)
             and 1e-3 <= s.visualization.publish_period <= 1.0,
             "visualization.publish_period", s.visualization.publish_period,
             "[0.001, 1] s")

def _check_partner(p, robot_urdf: str) -> None:
    """recall.partner: its URDF a DARwIn-OP, its colours rgba values of
    links it has, its scale in [0.5, 2]."""
    if p.urdf:
        try:
            check_urdf(p.urdf)
        except ValueError as e:
            raise ScenarioError(
                f"scenario field 'recall.partner.urdf': {e}") from None
    require(finite(p.scale) and 0.5 <= p.scale <= 2.0,
             "recall.partner.scale", p.scale, "[0.5, 2]")
    urdf = p.urdf or robot_urdf or URDF_PATH
    links = [link.get("name") for link in ET.parse(urdf).getroot()
             .iter("link")]
    for pattern, rgba in p.colours.items():
        field = f"recall.partner.colours.{pattern}"
        require(len(rgba) == 4 and all(finite(c) and 0 <= c <= 1
                                       for c in rgba),
                 field, rgba, "[r, g, b, a], each in [0, 1]")
        require(bool(fnmatch.filter(links, pattern)), field, pattern,
                 "a link name or glob pattern of the partner's URDF")

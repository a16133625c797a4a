"""The cameras of the mirror scene and the image systems on their frames.

The observer's head camera "v0" and every perspective camera are Drake
RgbdSensors (render engines: ``rendering.py``): a perspective looks at the
demonstrator from its azimuth, elevation, distance and roll
(``perspective_pose``); with viewpoint variety a second camera beside it
moves every frame (``MovingViewpoints``). The paper's perspectives are the
head camera's image rotated in its plane (``ImageRotation``); the recall
phase's noisy copies add salt-and-pepper impulses (``SaltPepperNoise``);
``ForegroundShare`` measures how much of each frame the demonstrator
fills.
"""

from __future__ import annotations

import copy

import cv2
import numpy as np
from pydrake.common.value import Value
from pydrake.geometry import FramePoseVector, GeometryFrame, SceneGraph
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import CameraConfig, ImageRgba8U, RgbdSensor

# Renderers: the head camera sees everything; perspective cameras see only
# the demonstrator (they stand for "the action seen from elsewhere", and
# would otherwise see the observer behind it).
SELF_RENDERER = "self_view"
PERSPECTIVE_RENDERER = "perspective_view"


class ImageRotation(LeafSystem):
    """The paper's 2-D perspective: an image rotated in its plane.

    Input ``rgba_image``, output ``rotated_rgba_image`` (same size; corners
    filled with the background colour).
    """

    def __init__(self, *, width: int, height: int, roll_deg: float,
                 background_rgba):
        super().__init__()
        self._M = cv2.getRotationMatrix2D(((width - 1) / 2, (height - 1) / 2),
                                          roll_deg, 1.0)
        self._size = (width, height)
        self._fill = tuple(int(round(255 * c)) for c in background_rgba)
        model = Value(ImageRgba8U(width, height))
        self.DeclareAbstractInputPort("rgba_image", model)
        self.DeclareAbstractOutputPort(
            "rotated_rgba_image", lambda: Value(ImageRgba8U(width, height)),
            self._calc)

    def _calc(self, context, output):
        image = self.get_input_port().Eval(context)
        rotated = cv2.warpAffine(image.data, self._M, self._size,
                                 flags=cv2.INTER_LINEAR,
                                 borderMode=cv2.BORDER_CONSTANT,
                                 borderValue=self._fill)
        output.get_mutable_value().mutable_data[:] = rotated


class SaltPepperNoise(LeafSystem):
    """Salt-and-pepper noise on a camera's images (the paper's Fig 15).

    Each pixel is, with probability ``density``, set to black or white
    (half each, all channels; alpha kept). The noise of a frame is drawn
    from ``seed`` and the frame number, so a run is reproducible and two
    evaluations of one frame agree.

    Input ``rgba_image``, output ``noisy_rgba_image``.
    """

    def __init__(self, *, width: int, height: int, density: float,
                 period: float, seed):
        super().__init__()
        if not 0 <= density < 1:
            raise ValueError(f"density must be in [0, 1), not {density}")
        self._density, self._period, self._seed = density, period, seed
        self.DeclareAbstractInputPort("rgba_image",
                                      Value(ImageRgba8U(width, height)))
        self.DeclareAbstractOutputPort(
            "noisy_rgba_image", lambda: Value(ImageRgba8U(width, height)),
            self._calc)

    def _calc(self, context, output):
        image = self.get_input_port().Eval(context).data
        frame = int(round(context.get_time() / self._period))
        rng = np.random.default_rng([*np.atleast_1d(self._seed), frame])
        u = rng.random(image.shape[:2])
        noisy = image.copy()
        noisy[u < self._density / 2, :3] = 0
        noisy[(u >= self._density / 2) & (u < self._density), :3] = 255
        output.get_mutable_value().mutable_data[:] = noisy


def view_direction(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """The unit vector of a perspective's azimuth and elevation (from the
    demonstrator towards azimuth 0 it points +X), to compare two views'
    directions by their dot product."""
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    return np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az),
                     np.sin(el)])


def perspective_pose(*, target, azimuth_deg: float, elevation_deg: float,
                     distance_m: float, roll_deg: float = 0.0
                     ) -> RigidTransform:
    """X_WC of a camera (Drake convention: +Z view, +X right, +Y down)
    looking at ``target`` from the given azimuth, elevation and distance.

    Azimuth 0 is on the observer's side of the demonstrator (-X of it);
    positive azimuth turns counterclockwise seen from above.
    """
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    offset = distance_m * np.array([-np.cos(el) * np.cos(az),
                                    -np.cos(el) * np.sin(az), np.sin(el)])
    p = np.asarray(target, float) + offset
    z = -offset / np.linalg.norm(offset)
    # The cross products z x (0, 0, 1) and z x x written out, as np.cross
    # computes them (the same bits): np.cross costs ~60 us on 3-vectors,
    # and a moving camera takes a pose every frame.
    x = np.array([z[1], -z[0], 0.0])
    if np.linalg.norm(x) < 1e-9:           # looking straight up or down
        x = np.array([0.0, -1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.array([z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2],
                  z[0] * x[1] - z[1] * x[0]])
    R = RotationMatrix(np.column_stack([x, y, z])) @ \
        RotationMatrix.MakeZRotation(np.radians(roll_deg))
    return RigidTransform(R, p)


class MovingViewpoints(LeafSystem):
    """Perspective cameras whose pose is drawn anew every camera frame.

    Viewpoint variety while learning: each camera's azimuth, elevation,
    distance and roll are drawn uniformly, every ``period``, within
    ``variety``'s ranges about its own perspective (a
    ``scenario.ViewpointVariety``); frame 0 is the perspective itself. The
    pose changes faster than any action, so the slow features STSp learns
    from these frames become invariant to it (slow feature analysis keeps
    what changes slowly); poses that changed only between primitives would
    be the slowest thing in the input, and what the features encode. Draws
    come from ``seed``, the frame number and the perspective's ``draws``
    index (default: its place in ``perspectives``), so a run is
    repeatable and a shard with some of the cameras moves them alike.
    Every ``detector_stride``-th frame, the one a part detector learns
    from (``SlowFeatureSegmenter.parts_due``), azimuth and elevation are
    drawn from ``variety``'s wider ``detector_*`` half-widths when set.

    A geometry source of ``scene_graph``: a frame per camera, which the
    camera's ``RgbdSensor`` is mounted on; output ``geometry_pose``.
    """

    def __init__(self, scene_graph: SceneGraph, perspectives, *, target,
                 variety, period: float, seed, draws=None,
                 detector_stride: int = 0):
        super().__init__()
        self._source = scene_graph.RegisterSource("moving_viewpoints")
        self.frames = {p.name: scene_graph.RegisterFrame(
            self._source, GeometryFrame(f"viewpoint_{p.name}"))
            for p in perspectives}
        self._perspectives = list(perspectives)
        self._draws = list(range(len(self._perspectives))) if draws is None \
            else list(draws)
        self._target = np.asarray(target, float)
        self._variety = variety
        self._period = period
        self._seed = list(np.atleast_1d(seed))
        self._detector_stride = detector_stride
        self.DeclareAbstractOutputPort(
            "geometry_pose", lambda: Value(FramePoseVector()), self._calc)

    def source_id(self):
        return self._source

    def pose(self, k: int, frame: int) -> RigidTransform:
        """X_WC of perspective ``k`` at camera frame ``frame``."""
        p, v = self._perspectives[k], self._variety
        u = np.zeros(4) if frame == 0 else np.random.default_rng(
            [*self._seed, self._draws[k], frame]).uniform(-1.0, 1.0, 4)
        lo, hi = v.distance_scale
        scale = lo + (hi - lo) * (u[2] + 1) / 2
        azimuth, elevation = self.half_widths(frame)
        return perspective_pose(
            target=self._target,
            azimuth_deg=p.azimuth_deg + azimuth * u[0],
            elevation_deg=p.elevation_deg + elevation * u[1],
            distance_m=p.distance_m * scale,
            roll_deg=p.roll_deg + v.roll_deg * u[3])

    def half_widths(self, frame: int) -> tuple[float, float]:
        """The azimuth and elevation half-widths (deg) frame ``frame`` is
        drawn within."""
        v = self._variety
        if self._detector_stride and frame % self._detector_stride == 0:
            return (v.detector_azimuth_deg or v.azimuth_deg,
                    v.detector_elevation_deg or v.elevation_deg)
        return v.azimuth_deg, v.elevation_deg

    def _calc(self, context, output):
        # The frame a render at this time belongs to (cameras render on
        # the frame times; a hair's rounding must not skip one).
        frame = int(np.floor(context.get_time() / self._period + 1e-6))
        poses = output.get_mutable_value()
        poses.clear()
        for k, p in enumerate(self._perspectives):
            poses.set_value(self.frames[p.name], self.pose(k, frame))


def _make_sensor(config: CameraConfig, *, name: str, renderer: str,
                 parent_id, X_PB: RigidTransform) -> RgbdSensor:
    config = copy.copy(config)
    config.name, config.renderer_name = name, renderer
    color, depth = config.MakeCameras()
    sensor = RgbdSensor(parent_id=parent_id, X_PB=X_PB, color_camera=color,
                        depth_camera=depth)
    sensor.set_name(f"camera_{name}")
    return sensor


class ForegroundShare(LeafSystem):
    """Per view, the share of pixels that differ from the background colour.

    Inputs ``{view}.rgba_image``; output ``foreground_share`` (one per
    view), a cheap check that each camera sees the demonstrator, measured
    every ``stride`` camera frames (``period`` apart).

    It is measured in an unrestricted update, the pass in which STSp reads
    its frames, so each camera renders once a frame: read at publish time
    or in a discrete update (after that pass is applied) every image would
    be rendered again. The update fires every frame, at STSp's times (a
    period of stride frames would fall a rounding error apart from them),
    and measures every stride-th.

    Every frame it also reads every camera, so that added to a diagram
    before the areas (a diagram runs its systems' updates in the order
    they were added) it has the cameras render back to back, the
    renderer's threads and caches warm, and the areas find their frames
    rendered (docs/performance.md).
    """

    def __init__(self, views, *, width: int, height: int, background_rgba,
                 period: float, stride: int = 6, tolerance: int = 8):
        super().__init__()
        self._background = np.round(255 * np.asarray(background_rgba[:3]))
        self._tolerance = tolerance
        self._stride = stride
        model = Value(ImageRgba8U(width, height))
        self._inputs = [self.DeclareAbstractInputPort(f"{v}.rgba_image",
                                                      model) for v in views]
        self._share = self.DeclareDiscreteState(len(views))
        self._frame = self.DeclareDiscreteState(1)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0,
                                                    self._update)
        # Also at initialisation: a logger's sample at t = 0 comes before
        # the first periodic update.
        self.DeclareInitializationUnrestrictedUpdateEvent(self._measure)
        self.DeclareStateOutputPort("foreground_share", self._share)

    def _update(self, context, state):
        for port in self._inputs:
            port.Eval(context)         # renders it (see the class)
        frame = context.get_discrete_state(self._frame).GetAtIndex(0)
        state.get_mutable_discrete_state(self._frame).SetAtIndex(
            0, frame + 1)
        if frame % self._stride == 0:
            self._measure(context, state)

    def _measure(self, context, state):
        # Every 8th pixel each way: a share, not a mask, is wanted.
        state.get_mutable_discrete_state(self._share).SetFromVector([
            foreground_share(port.Eval(context).data[::8, ::8],
                             self._background, self._tolerance)
            for port in self._inputs])


def foreground_share(rgba: np.ndarray, background_rgb, tolerance=8) -> float:
    """Share of pixels whose colour differs from ``background_rgb`` (0-255)
    by more than ``tolerance`` in some channel."""
    diff = np.abs(rgba[..., :3].astype(np.int16) - np.asarray(
        background_rgb, np.int16))
    return float((diff > tolerance).any(axis=-1).mean())


def add_cameras(builder, plant, scene_graph, camera, perspectives, *,
                 observer, target, moving=(), variety=None, seed=0
                 ) -> tuple[dict, dict, dict, dict, dict, dict]:
    """The head camera "v0" on the observer's head, then each perspective:
    {view: colour image port}, {view: label image port}, {view: colour
    image port of its moving camera}, {view: label image port of its
    moving camera}, {view: depth image port}, {view: depth image port of
    its moving camera}."""
    cameras, labels, depths = {}, {}, {}
    head = plant.GetBodyByName("head", observer)
    mount = plant.GetJointByName("head_camera_mount", observer)
    X_HC = mount.frame_on_parent().GetFixedPoseInBodyFrame()
    sensors = [("v0", SELF_RENDERER,
                plant.GetBodyFrameIdOrThrow(head.index()), X_HC)]
    world_id = scene_graph.world_frame_id()
    movers = [p for p in perspectives
              if p.kind == "camera" and p.name in moving]
    if movers:
        viewpoints = builder.AddNamedSystem("moving_viewpoints",
                                            MovingViewpoints(
            scene_graph, movers, target=target, variety=variety,
            period=1.0 / camera.fps, seed=seed,
            draws=[list(moving).index(p.name) for p in movers],
            detector_stride=variety.detector_frame_stride
            if variety.learns_detector()
            else 0))
        builder.Connect(viewpoints.get_output_port(),
                        scene_graph.get_source_pose_port(
                            viewpoints.source_id()))
    for p in perspectives:
        if p.kind == "camera":
            X_WC = perspective_pose(target=target, azimuth_deg=p.azimuth_deg,
                                    elevation_deg=p.elevation_deg,
                                    distance_m=p.distance_m,
                                    roll_deg=p.roll_deg)
            sensors.append((p.name, PERSPECTIVE_RENDERER, world_id, X_WC))
    for name, renderer, parent_id, X_PB in sensors:
        sensor = builder.AddSystem(_make_sensor(
            camera, name=name, renderer=renderer, parent_id=parent_id,
            X_PB=X_PB))
        builder.Connect(scene_graph.get_query_output_port(),
                        sensor.query_object_input_port())
        cameras[name] = sensor.color_image_output_port()
        labels[name] = sensor.label_image_output_port()
        depths[name] = sensor.depth_image_32F_output_port()
    moving_cameras, moving_labels, moving_depths = {}, {}, {}
    for p in movers:
        sensor = builder.AddSystem(_make_sensor(
            camera, name=f"{p.name}_moving", renderer=PERSPECTIVE_RENDERER,
            parent_id=viewpoints.frames[p.name], X_PB=RigidTransform()))
        builder.Connect(scene_graph.get_query_output_port(),
                        sensor.query_object_input_port())
        moving_cameras[p.name] = sensor.color_image_output_port()
        moving_labels[p.name] = sensor.label_image_output_port()
        moving_depths[p.name] = sensor.depth_image_32F_output_port()
    for p in perspectives:
        if p.kind == "image_rotation":
            rotation = builder.AddNamedSystem(
                f"camera_{p.name}", ImageRotation(
                    width=camera.width, height=camera.height,
                    roll_deg=p.roll_deg,
                    background_rgba=camera.background.rgba))
            builder.Connect(cameras["v0"], rotation.get_input_port())
            cameras[p.name] = rotation.get_output_port()
    return {name: cameras[name]
            for name in ["v0"] + [p.name for p in perspectives]}, labels, \
        moving_cameras, moving_labels, depths, moving_depths

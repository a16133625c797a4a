"""Meshcat markers of what the brain areas do, live and in the replay.

Over the demonstrator's head: a sphere that is grey while the self view's
STSp is idle and green while it reports a primitive under way
(``segment_state``), and, in the recall phase, a cube in the colour of the
motor class PF last recalled (black: recall failed), with a legend plate
beside them that says so and, in a recall of behaviours, under the legend
a plate naming the behaviour of the self view's last chain ("shown: ..."
for one the teacher named, "no behaviour known" for none). Each change is
sent live and written into Meshcat's recording, so ``recording*.html``
replays it.

The perspective cameras are drawn small and thin, each named by a plate
above its frustum, under ``/perspectives/<name>`` (Meshcat's controls
toggle them), so that none covers a robot in the replay's picture.
"""

from __future__ import annotations

import colorsys
import pathlib
import tempfile

import numpy as np
from pydrake.geometry import (
    Box,
    Mesh,
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    Sphere,
)
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem

from mns_drake.areas.events import NamedChain, Recall, read, size
from mns_drake.robot.cameras import perspective_pose
from mns_drake.robot.scene import CHEST_HEIGHT_M, TORSO_HEIGHT_M

PREFIX = "/mns_markers"


def class_colour(c: int) -> Rgba:
    """A distinct colour per motor class (golden-angle hues)."""
    r, g, b = colorsys.hsv_to_rgb((0.618034 * c) % 1.0, 0.85, 0.95)
    return Rgba(r, g, b, 1.0)


class AreaMarkers(LeafSystem):
    """See the module docstring. Inputs ``segment_state`` (STSp's) and,
    optionally, ``recall`` (a pathway's ``Recall``) and ``behaviour`` (the
    behaviour level's, ``behaviours`` its names)."""

    def __init__(self, meshcat: Meshcat, *, position, n_classes: int,
                 period: float, behaviours=()):
        super().__init__()
        self._meshcat = meshcat
        self._position = np.asarray(position, float)
        self._n_classes = n_classes
        self._behaviours = list(behaviours)
        self._shown = {}
        self.DeclareVectorInputPort("segment_state", 1)
        self.DeclareVectorInputPort("recall", size(Recall))
        self.DeclareVectorInputPort("behaviour", size(NamedChain))
        self.DeclareInitializationPublishEvent(self._create)
        self.DeclarePeriodicPublishEvent(period, 0.0, self._publish)

    def _paths(self):
        return ([f"{PREFIX}/segment/idle", f"{PREFIX}/segment/active",
                 f"{PREFIX}/recalled/failed"]
                + [f"{PREFIX}/recalled/class_{c}"
                   for c in range(self._n_classes)]
                + [self._behaviour_path(i, taught) for i, taught
                   in self._plates()])

    def _plates(self):
        # (behaviour index, taught) of each plate: -1 no behaviour known.
        return [(-1, False)] + [(i, taught) for taught in (False, True)
                                for i in range(len(self._behaviours))]

    @staticmethod
    def _behaviour_path(i: int, taught: bool) -> str:
        name = "none" if i < 0 else f"{'taught' if taught else 'named'}_{i}"
        return f"{PREFIX}/behaviour/{name}"

    def _create_behaviour_plates(self, folder):
        m = self._meshcat
        for i, taught in self._plates():
            text = "no behaviour known" if i < 0 else (
                f"shown: {self._behaviours[i]}" if taught
                else self._behaviours[i])
            path = self._behaviour_path(i, taught)
            m.SetObject(path, Mesh(_plate_mesh(
                folder, path.rsplit("/", 1)[1], [text],
                BEHAVIOUR_WIDTH_M)))
            m.SetTransform(path, RigidTransform(
                self._position + BEHAVIOUR_OFFSET_M))

    def _create(self, context):
        m, p = self._meshcat, self._position
        legend = ["sphere: self view's STSp",
                  "  grey idle, green a primitive"]
        if self._n_classes:
            legend += ["cube: PF's recalled class",
                       "  its colour; black failed"]
        if self._behaviours:
            legend += ["plate: the behaviour of", "  the last chain",
                       "  (shown: the teacher's)"]
        with tempfile.TemporaryDirectory(prefix="mns_legend_") as folder:
            m.SetObject(f"{PREFIX}/legend", Mesh(_plate_mesh(
                pathlib.Path(folder), "legend", legend, LEGEND_WIDTH_M)))
            self._create_behaviour_plates(pathlib.Path(folder))
        m.SetTransform(f"{PREFIX}/legend",
                       RigidTransform(p + LEGEND_OFFSET_M))
        for name, rgba in (("idle", Rgba(0.6, 0.6, 0.6, 1)),
                           ("active", Rgba(0.1, 0.8, 0.2, 1))):
            m.SetObject(f"{PREFIX}/segment/{name}", Sphere(0.03), rgba)
            m.SetTransform(f"{PREFIX}/segment/{name}", RigidTransform(p))
        cube = RigidTransform(p + [0, 0, 0.08])
        m.SetObject(f"{PREFIX}/recalled/failed", Box(0.05, 0.05, 0.05),
                    Rgba(0, 0, 0, 1))
        m.SetTransform(f"{PREFIX}/recalled/failed", cube)
        for c in range(self._n_classes):
            path = f"{PREFIX}/recalled/class_{c}"
            m.SetObject(path, Box(0.05, 0.05, 0.05), class_colour(c))
            m.SetTransform(path, cube)
        self._shown = {}
        self._show(context.get_time(), {f"{PREFIX}/segment/idle"})

    def _show(self, t, visible: set):
        recording = self._meshcat.get_mutable_recording()
        for path in self._paths():
            value = path in visible
            if self._shown.get(path) != value:
                self._meshcat.SetProperty(path, "visible", value)
                recording.SetProperty(recording.frame(t), path, "visible",
                                      value)
                self._shown[path] = value

    def _publish(self, context):
        active = self.get_input_port(0).Eval(context)[0] > 0
        visible = {f"{PREFIX}/segment/{'active' if active else 'idle'}"}
        if self.get_input_port(1).HasValue(context):
            r = read(Recall, self.get_input_port(1), context)
            if r.count > 0:
                visible.add(f"{PREFIX}/recalled/failed"
                            if r.failed or r.response < 0
                            else f"{PREFIX}/recalled/class_{int(r.response)}")
        b = read(NamedChain, self.get_input_port(2), context)
        if b is not None and b.count > 0:
            visible.add(self._behaviour_path(int(b.behaviour),
                                             bool(b.taught)))
        self._show(context.get_time(), visible)


# Where the replay's camera looks from and at, relative to the midpoint of
# the observer's and the demonstrator's torsos: from the observer's right,
# a little above, near enough that the two robots fill the picture.
_VIEW_FROM = np.array([0.1, -0.75, 0.2])
_VIEW_AT = np.array([0.0, 0.0, -0.12])
# A perspective camera's frustum: drawn this deep (m), this thick (px).
FRUSTUM_DEPTH_M = 0.05
FRUSTUM_LINE_PX = 1.0
# Its name plate: this wide (m), this far above its apex.
LABEL_WIDTH_M, LABEL_RAISE_M = 0.035, 0.03
# The markers' legend: this wide, beside the markers (towards the
# observer, over the gap between the robots).
LEGEND_WIDTH_M = 0.26
LEGEND_OFFSET_M = np.array([-0.3, 0.0, 0.0])
# The behaviour's plate: this wide, under the legend.
BEHAVIOUR_WIDTH_M = 0.2
BEHAVIOUR_OFFSET_M = np.array([-0.3, 0.0, -0.11])


def _plate_mesh(folder, name: str, lines, width_m: float) -> str:
    """An OBJ quad (standing upright, facing -Y and +Y) textured with
    ``lines`` of dark text on white; returns its path."""
    import cv2

    columns = max(len(line) for line in lines)
    image = np.full((12 + 34 * len(lines), 12 + 19 * columns, 3), 255,
                    np.uint8)
    for i, line in enumerate(lines):
        cv2.putText(image, line, (6, 34 * (i + 1)), cv2.FONT_HERSHEY_SIMPLEX,
                    0.9, (30, 30, 30), 2, cv2.LINE_AA)
    cv2.imwrite(str(folder / f"{name}.png"), image)
    w = width_m / 2
    h = w * image.shape[0] / image.shape[1]
    (folder / f"{name}.mtl").write_text(
        f"newmtl label\nKa 1 1 1\nKd 1 1 1\nmap_Kd {name}.png\n")
    (folder / f"{name}.obj").write_text(
        f"mtllib {name}.mtl\n"
        f"v {-w} 0 {-h}\nv {w} 0 {-h}\nv {w} 0 {h}\nv {-w} 0 {h}\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 -1 0\nvn 0 1 0\n"
        "usemtl label\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n"
        "f 3/2/2 2/1/2 1/4/2\nf 4/2/2 3/3/2 1/4/2\n")
    return str(folder / f"{name}.obj")


def stage_scene(meshcat: Meshcat, *, observer_xyz, demonstrator_xyz,
                perspectives: dict, fov_y_rad: float, aspect: float) -> None:
    """Frames Meshcat's camera on the observer and the demonstrator (the
    replay opens on them, not on an empty floor) and draws each
    perspective camera as a frustum with its name over it, under
    ``/perspectives/<name>``. ``perspectives``: name -> X_WC (Drake's
    camera convention: +Z the view, +Y down)."""
    middle = (np.asarray(observer_xyz, float)
              + np.asarray(demonstrator_xyz, float)) / 2
    meshcat.SetCameraPose(middle + _VIEW_FROM, middle + _VIEW_AT)
    meshcat.SetProperty("/Grid", "visible", False)
    d = FRUSTUM_DEPTH_M
    y, x = d * np.tan(fov_y_rad / 2), d * np.tan(fov_y_rad / 2) * aspect
    corners = np.array([[-x, -y, d], [x, -y, d], [x, y, d], [-x, y, d]])
    # Meshcat reads a mesh's files when it is set: the folder can go.
    with tempfile.TemporaryDirectory(prefix="mns_labels_") as folder:
        _stage_perspectives(meshcat, pathlib.Path(folder), perspectives,
                            corners)


def _stage_perspectives(meshcat, folder, perspectives, corners):
    """Each perspective's frustum (``corners`` in its camera frame) and
    name plate, the plates' meshes written to ``folder``."""
    for name, X_WC in perspectives.items():
        apex = X_WC.translation()
        ends = np.array([X_WC.multiply(c) for c in corners])
        starts = np.vstack([np.repeat(apex[None], 4, axis=0), ends])
        stops = np.vstack([ends, np.roll(ends, -1, axis=0)])
        path = f"/perspectives/{name}"
        meshcat.SetLineSegments(f"{path}/frustum", starts.T, stops.T,
                                FRUSTUM_LINE_PX, Rgba(0.9, 0.5, 0.1, 1.0))
        meshcat.SetObject(f"{path}/label", Mesh(_plate_mesh(
            folder, name, [name], LABEL_WIDTH_M)))
        meshcat.SetTransform(f"{path}/label", RigidTransform(
            apex + [0, 0, LABEL_RAISE_M]))


def add_meshcat_visualizer(builder, scenario, phase, learned, meshcat,
                           geometry_query, segment_state, recall, behaviour,
                           period):
    """Meshcat's visualizer of the scene's ``geometry_query`` port, the
    cameras staged and the areas' markers over the demonstrator: the self
    view's STSp ``segment_state``, PF's ``recall`` of it (None: no PF) and
    the behaviour level's ``behaviour`` of it (None: a recall of
    primitives) ports."""
    robot = scenario.robot
    params = MeshcatVisualizerParams(
        publish_period=scenario.visualization.publish_period,
        delete_on_initialization_event=(
            scenario.visualization.delete_on_initialization_event))
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder, geometry_query, meshcat, params)
    c = scenario.camera
    d = 2 * robot.mirror_distance_m
    stage_scene(
        meshcat, observer_xyz=[0, 0, TORSO_HEIGHT_M],
        demonstrator_xyz=[d, 0, TORSO_HEIGHT_M],
        perspectives={p.name: perspective_pose(
            target=[d, 0, CHEST_HEIGHT_M], azimuth_deg=p.azimuth_deg,
            elevation_deg=p.elevation_deg, distance_m=p.distance_m,
            roll_deg=p.roll_deg)
            for p in scenario.perspectives if p.kind == "camera"
            and (p.trained or phase == "recall")},
        fov_y_rad=2 * np.arctan(c.height / 2 / c.focal_y()),
        aspect=c.width / c.height)
    # Over the demonstrator's head (it stands at twice the mirror
    # distance): STSp's segment state and PF's recalled class.
    markers = builder.AddNamedSystem("area_markers", AreaMarkers(
        meshcat, position=[2 * robot.mirror_distance_m, 0, 0.62],
        n_classes=len(learned.f5.classes_) if learned else 0,
        period=period, behaviours=scenario.recall.behaviours.names
        if behaviour is not None else ()))
    builder.Connect(segment_state, markers.GetInputPort("segment_state"))
    if recall is not None:
        builder.Connect(recall, markers.GetInputPort("recall"))
    if behaviour is not None:
        builder.Connect(behaviour, markers.GetInputPort("behaviour"))
    return visualizer

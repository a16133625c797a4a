"""Which trained STSp channel reads each camera, measured from its images.

A camera the observer never trained is read through one of the trained
channels. ``recall.routing: pixels`` picks it from what the camera sees:
at the recall's first frame (the partner standing where its schedule
starts: a glance before it acts) every channel's body-part detector reads
the camera's depth image, and the view goes to the channel whose forest
is surest of the demonstrator's pixels, the mean share of the trees'
votes its winning class gets (``BodyPartDetector.confidence``). A forest
is surest on views like the ones it learned from, so the share ranks the
channels by how near their training views are, with no pose read
(docs/view_invariance.md, "Routing from pixels"). A trained camera is
routed the same way (it is one more view).

``recall.routing: declared`` is the oracle: the channel nearest by the
scenario's azimuth and elevation (``seen_through.feature_views``). A view
that no detector can read (an image rotation, or a scenario whose
channels learned no detector) is routed as declared, and its ``Route``
says so.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.sensors import ImageDepth32F

from mns_drake.perception.seen_through import feature_views
from mns_drake.robot.darwin_op import NUM_JOINTS, rest_pose
from mns_drake.robot.scene import AddMirrorScene


@dataclasses.dataclass(frozen=True)
class Route:
    """How a camera is read: through ``channel`` (a trained view's STSp),
    chosen ``by`` "pixels" or "declared"; with pixels, each candidate
    channel's vote share on the camera's first frame."""
    channel: str
    by: str
    vote_shares: tuple = ()     # ((channel, share), ...), best first


def detector_channels(learned) -> dict:
    """Trained view -> its STSp channel, of the channels with a fitted part
    detector."""
    return {view: channel for view, channel in learned.stsp.items()
            if getattr(channel, "part_detector", None) is not None
            and channel.part_detector.trees_ is not None}


class ViewRouter(LeafSystem):
    """Each camera's vote shares under every channel's part detector.

    Input ``depth_image_<view>`` (ImageDepth32F, metres) per view; output
    ``vote_shares_<view>``: one share per channel, in ``channels``' order
    (0 where the detector sees no demonstrator).
    """

    def __init__(self, views, detectors: dict, width: int, height: int):
        super().__init__()
        self.views = list(views)
        self.channels = list(detectors)
        self._detectors = [detectors[k] for k in self.channels]
        for view in self.views:
            port = self.DeclareAbstractInputPort(
                f"depth_image_{view}", Value(ImageDepth32F(width, height)))
            self.DeclareVectorOutputPort(
                f"vote_shares_{view}", len(self.channels),
                lambda context, out, port=port: self._shares(
                    context, out, port))

    def _shares(self, context, output: BasicVector, port) -> None:
        depth = np.array(port.Eval(context).data)[..., 0]
        output.SetFromVector([d.confidence(depth) for d in self._detectors])

    def route(self, context, view: str) -> Route:
        """``view``'s route: the channel of the largest vote share."""
        shares = self.GetOutputPort(f"vote_shares_{view}").Eval(context)
        ranked = sorted(zip(self.channels, map(float, shares)),
                        key=lambda kv: -kv[1])
        return Route(ranked[0][0], "pixels", tuple(ranked))


def partner_scene(builder, scenario, views):
    """The recall's scene kinematic, with the perspective cameras ``views``:
    (scene, the observer's and the partner's exported desired-state
    inputs)."""
    scene = AddMirrorScene(
        builder, plant_config=scenario.plant, motion="kinematic", kp=1.0,
        kd=0.0, mirror_distance_m=scenario.robot.mirror_distance_m,
        demonstrator="partner", camera=scenario.camera,
        perspectives=[p for p in scenario.perspectives if p.name in views],
        urdf=scenario.robot.urdf or None, partner=scenario.recall.partner)
    return (scene, builder.ExportInput(scene.desired_state["observer"]),
            builder.ExportInput(scene.desired_state["partner"]))


def glance(scenario, detectors: dict, views, q_partner) -> dict:
    """View -> ``Route`` by pixels of the cameras ``views``, the partner
    posed at ``q_partner`` (its command, ROBOTIS order) and the observer at
    rest."""
    builder = DiagramBuilder()
    scene, observer, partner = partner_scene(builder, scenario, views)
    router = builder.AddNamedSystem("view_router", ViewRouter(
        views, detectors, scenario.camera.width, scenario.camera.height))
    for view in views:
        builder.Connect(scene.depth_images[view],
                        router.GetInputPort(f"depth_image_{view}"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.get_input_port(observer).FixValue(context, np.concatenate(
        [rest_pose(scenario.robot.head_tilt_rad), np.zeros(NUM_JOINTS)]))
    diagram.get_input_port(partner).FixValue(context, np.concatenate(
        [q_partner, np.zeros(NUM_JOINTS)]))
    mine = router.GetMyContextFromRoot(context)
    return {view: router.route(mine, view) for view in views}


def view_routes(scenario, learned, schedule, views) -> dict:
    """View -> ``Route`` of every perspective in ``views`` (the head camera
    and its noisy copies are v0's own): by pixels at the schedule's first
    frame where ``recall.routing`` says so and a detector can read the
    camera, else as declared."""
    declared = feature_views(scenario)
    routes = {view: Route(declared[view], "declared") for view in views}
    detectors = {k: c.part_detector for k, c in
                 detector_channels(learned).items()}
    if scenario.recall.routing != "pixels" or not detectors:
        return routes
    cameras = {p.name for p in scenario.perspectives if p.kind == "camera"}
    seen = [v for v in views if v in cameras]
    if seen:
        q0, _ = schedule.desired_state(0.0)
        routes.update(glance(scenario, detectors, seen, q0))
    return routes

"""The two synthetic cameras (U's looks up at S's tag, S's looks down at U's), one switch:

geometric  the tag's corners projected with the pinhole model and the configured mountings, with
           Gaussian corner noise; seen only if every corner is `border_px` inside the image, the
           tag faces the camera and its mean side is at least `min_side_px`;
render     a mono8 image: background, the tag with its white border warped into place
           (caves_vision.tag_image), turbidity as contrast loss with range, blur, sensor noise,
           and for U's upward camera an overhead-light wash-out; the detector nodelet decides.
Dropouts (scheduled bursts or random per-frame loss) blank the geometric detections and, in
render mode, wash the whole frame out, so that the detector fails for real.
"""
import math
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import cv2
import numpy as np

from caves_common.config import RobotConfig, VetConfig
from caves_common.frames import Pose, project_tag, rotation_from_rpy
from caves_control.tag_geometry import tag_geometry
from caves_sim.scenario import Dropout
from caves_sim.sim_config import CameraParams

NOISE_BANK = 8


def body_pose(eta: Sequence[float]) -> Pose:
    return Pose(rotation_from_rpy(eta[3], eta[4], eta[5]), np.array(eta[:3], dtype=float))


@dataclass(frozen=True)
class View:
    corners: Optional[np.ndarray]   # a, b, c, d in pixels if the tag is in front of the camera
    range_m: float                  # camera to tag centre
    facing: bool                    # the printed face towards the camera


class Camera:
    def __init__(self, vet: VetConfig, params: CameraParams, robot: str,
                 dropouts: Sequence[Dropout]) -> None:
        self.vet = vet
        self.params = params
        self.robot: RobotConfig = vet.robot(robot)
        self.target: RobotConfig = vet.other(robot)
        self.dropouts = [d for d in dropouts if d.camera == robot]

    def view(self, viewer_eta: Sequence[float], target_eta: Sequence[float]) -> View:
        camera = body_pose(viewer_eta).compose(self.robot.camera_mount)
        tag = body_pose(target_eta).compose(self.target.tag_mount)
        offset = tag.translation - camera.translation
        # tag frame z points into the printed face: the camera must look at it from the -z side
        facing = float(np.dot(tag.rotation[:, 2], offset)) > 0.0
        corners = project_tag(self.vet.camera, camera, tag, self.vet.tag_size_m)
        return View(corners, float(np.linalg.norm(offset)), facing)

    def dropped(self, time: float, rng: np.random.Generator) -> bool:
        """Scheduled bursts and random loss; the random draw is made every frame (determinism)."""
        draw = rng.random()
        for d in self.dropouts:
            if d.probability > 0.0 and draw < d.probability:
                return True
            if d.duration > 0.0 and d.start <= time < d.start + d.duration:
                return True
        return False

    def visible(self, view: View) -> bool:
        if view.corners is None or not view.facing:
            return False
        b = self.params.border_px
        w, h = self.vet.camera.width, self.vet.camera.height
        corners = [(float(x), float(y)) for x, y in view.corners]
        inside = all(b <= x <= w - 1 - b and b <= y <= h - 1 - b for x, y in corners)
        return inside and tag_geometry(corners).side_px >= self.params.min_side_px

    def detections(self, view: View, dropped: bool, rng: np.random.Generator
                   ) -> List[Tuple[int, List[Tuple[float, float]]]]:
        """Geometric mode: [(tag id, corners a..d)], empty when not seen or dropped. Noise is
        drawn every frame (determinism)."""
        noise = rng.normal(0.0, self.params.corner_noise_px, (4, 2))
        if dropped or view.corners is None or not self.visible(view):
            return []
        corners = view.corners + noise
        return [(self.target.tag_id, [(float(x), float(y)) for x, y in corners])]


class Renderer:
    """Render mode for one camera: images the detector nodelet reads."""

    def __init__(self, camera: Camera, seed: int) -> None:
        from caves_vision.tag_image import draw_tag  # OpenCV and libapriltag only when rendering
        self._draw_tag = draw_tag
        self.camera = camera
        r = camera.params.render
        w, h = camera.vet.camera.width, camera.vet.camera.height
        rng = np.random.default_rng(seed)
        # background: the pond floor under S, the bright surface over U, with smooth texture
        texture = cv2.GaussianBlur(rng.normal(0.0, 25.0, (h, w)), (0, 0), 6.0)
        base = 170.0 if camera.robot.name == "auv" else 80.0
        self.background = np.clip(base + texture, 0, 255).astype(np.uint8)
        yy, xx = np.mgrid[0:h, 0:w]
        blob = np.exp(-(((xx - 0.7 * w) / (0.35 * w)) ** 2 + ((yy - 0.3 * h) / (0.35 * h)) ** 2))
        self.washout = (255.0 * r.washout * blob).astype(np.uint8) if camera.robot.name == "auv" \
            else np.zeros((h, w), np.uint8)
        self.noise = [np.clip(rng.normal(0.0, r.noise_grey, (h, w)), -127, 127).astype(np.int16)
                      for _ in range(NOISE_BANK)]
        self._frame = 0

    def render(self, view: View, dropped: bool) -> np.ndarray:
        r = self.camera.params.render
        image = self.background.copy()
        if view.corners is not None and view.facing:
            c = view.corners
            size = np.array([image.shape[1], image.shape[0]])
            if np.all((c > -size) & (c < 2 * size)):   # far outside: nothing to draw
                self._draw_tag(image, self.camera.target.tag_id, [tuple(p) for p in c])
        keep = math.exp(-view.range_m / r.visibility_m)
        image = cv2.addWeighted(image, keep, image, 0.0, r.veil_grey * (1.0 - keep))
        if r.blur_px > 0.0:
            image = cv2.GaussianBlur(image, (0, 0), r.blur_px)
        image = cv2.add(image, self.washout)
        if dropped:   # glare over the whole frame: 2 % of the contrast left, near white
            image = cv2.addWeighted(image, 0.02, image, 0.0, 245.0)
        noisy = image.astype(np.int16) + self.noise[self._frame % NOISE_BANK]
        self._frame += 1
        return np.clip(noisy, 0, 255).astype(np.uint8)

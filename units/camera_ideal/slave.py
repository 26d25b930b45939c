"""FMU slave of camera_ideal (model.py): same contract as the camera."""
from __future__ import annotations

import numpy as np

from proxops.units.camera import ports
from proxops.units.camera.geometry import Poses
from proxops.units.common.fmu_slave import Param, UnitError, UnitSlave

from .model import IdealCameraConfig, IdealCameraModel

_D = IdealCameraConfig()

# what the scenario gives every instance (a camera's data, not the unit's): the
# mounting and feature frame, and the error model fitted to that camera; the
# start values are neutral (S at B's origin, F at T's, no noise)
SYSTEM_PARAMETERS = ("r_S_B", "q_B_S", "r_F_T", "q_T_F", "sigma_pos_1m", "pos_exponent", "sigma_att_1m",
                     "att_exponent")


def _l(v) -> list[float]:
    return [float(x) for x in np.asarray(v, dtype=float).ravel()]


class CameraIdealSlave(UnitSlave):
    slot = "camera"
    omit_ports = ("frame_dir",)   # it draws no images
    parameters = [
        Param("r_S_B", _l(_D.r_S_B), unit="m", description="camera origin on the host body B, in B"),
        Param("q_B_S", _l(_D.q_B_S), description="camera mounting: maps S (z boresight, x right, y down) to B"),
        Param("r_F_T", _l(_D.r_F_T), unit="m", description="feature frame F (TG or G) origin on the target, in T"),
        Param("q_T_F", _l(_D.q_T_F), description="feature frame attitude: maps F to T"),
        Param("sigma_pos_1m", _l(_D.sigma_pos_1m), unit="m", min=0.0, description="position noise sigma per S axis at 1 m range"),
        Param("pos_exponent", _l(_D.pos_exponent), description="range exponent of the position noise, per S axis"),
        Param("sigma_att_1m", _l(_D.sigma_att_1m), unit="rad", min=0.0, description="attitude noise sigma per S axis at 1 m range"),
        Param("att_exponent", _l(_D.att_exponent), description="range exponent of the attitude noise, per S axis"),
        Param("width_px", _D.width_px, type="Integer", min=16, description="image width (field of view check)"),
        Param("height_px", _D.height_px, type="Integer", min=16, description="image height (field of view check)"),
        Param("fov_x", float(_D.fov_x_rad), unit="rad", min=0.01, max=3.1, description="full horizontal field of view"),
        Param("min_range", _D.min_range_m, unit="m", min=0.0, description="closest range with a fix"),
        Param("max_range", _D.max_range_m, unit="m", min=0.0, description="farthest range with a fix"),
        Param("max_view_angle", float(_D.max_view_angle_rad), unit="rad", min=0.0,
              description="largest angle between the line of sight and z_F with a fix (pi: no check)"),
        Param("corr_time", _D.corr_time_s, unit="s", min=0.0,
              description="correlation time of the errors (0: white per image; Gauss-Markov otherwise)"),
        Param("seed", 0, type="Integer", description="noise seed: same seed and image time, same numbers"),
        Param("latency", _D.latency_s, unit="s", min=0.0, description="processing latency: image to published pose"),
    ]

    def setup(self, p):
        try:
            cfg = IdealCameraConfig(
                r_S_B=p.r_S_B, q_B_S=p.q_B_S, r_F_T=p.r_F_T, q_T_F=p.q_T_F, sigma_pos_1m=p.sigma_pos_1m,
                pos_exponent=p.pos_exponent, sigma_att_1m=p.sigma_att_1m, att_exponent=p.att_exponent,
                width_px=int(p.width_px), height_px=int(p.height_px), fov_x_rad=float(p.fov_x),
                min_range_m=float(p.min_range), max_range_m=float(p.max_range),
                max_view_angle_rad=float(p.max_view_angle), seed=int(p.seed), latency_s=float(p.latency),
                corr_time_s=float(p.corr_time))
        except ValueError as exc:
            raise UnitError(f"bad camera_ideal parameter: {exc}") from None
        self.model = IdealCameraModel(cfg)
        self._last_capture_t = None

    def initial(self, t, u):
        self.model.reset()
        self._last_capture_t = t
        return self.model.step(t, self._poses(u), t)

    def step(self, t, dt, u):
        if self._last_capture_t is not None and abs(t - self._last_capture_t) < 1e-12:
            out = self.model.queue.publish(t + dt)  # this instant's sample was taken at initialisation
        else:
            out = self.model.step(t, self._poses(u), t + dt)
        self._last_capture_t = None
        return out

    def _poses(self, u) -> Poses:
        return ports.poses(u)

"""FMU slave of the camera unit (thin: the model is model.py).

Parameters mirror CameraConfig. The spacecraft data among them
(SYSTEM_PARAMETERS: mounting, feature frame, grapple, marker layout, target
geometry, orbit, arm) come from the scenario's [system] table; their start
values are neutral (README.md, Scenario parameters).
Frames for the log (save_frames = true) are written to the folder in the
String parameter ``frame_dir`` (the contract's image_folder side channel, which
the master sets per run) as ``<instance name>_<image time in ns, 13 digits>.jpg``
(or .png).
"""
from __future__ import annotations

import types
from dataclasses import replace

import numpy as np

from proxops.units.common import quaternion as quat
from proxops.units.common.arm_model import Q_Z_TO_X
from proxops.units.common.fmu_slave import Param, UnitError, UnitSlave

from . import markers as mk
from . import ports
from . import render as rd
from proxops.units.common.frames import R_EARTH

from .model import CameraConfig, CameraModel, Poses, SunModel
from .occlusion import ArmOcclusion
from .vision import Prior

_C = rd.PinholeCamera()
_O = rd.Optics()
_Z_TO_X = [float(x) for x in Q_Z_TO_X]  # z of the child frame along x of the parent
# the spacecraft data: every scenario sets these from its [system] table
MARKER_PARAMETERS = ("marker_kind", "marker_count", "marker_id", "marker_n_T", "marker_ab_m", "marker_height_m",
                     "marker_size_m", "marker_plate_m")
SYSTEM_PARAMETERS = ("r_S_B", "q_B_S", "r_F_T", "q_T_F", "r_G_T", *MARKER_PARAMETERS, "bus_size", "panel_size",
                     "beam_length", "orbit_alt", "orbit_inc", "orbit_raan", "orbit_u0",
                     "arm_lengths", "arm_r_A0_C", "arm_q_C_A0", "arm_link_radius")
# the camera hardware a scenario may set with them
LENS_PARAMETERS = ("width_px", "height_px", "fov_x", "dist_coeffs")


def _l(v) -> list[float]:
    return [float(x) for x in np.asarray(v, dtype=float).ravel()]


def _arm_occlusion(p):
    if not bool(p.arm_occlusion):
        return None
    return ArmOcclusion(np.asarray(p.arm_lengths, float), np.asarray(p.arm_r_A0_C, float),
                        np.asarray(p.arm_q_C_A0, float), float(p.arm_link_radius), host_is_ee=int(p.host) == 1)


def _sun_model(p):
    if int(p.sun_model) == 0:
        return None
    from proxops.units.common.frames import CircularOrbit
    orbit = CircularOrbit(R_EARTH + float(p.orbit_alt), float(p.orbit_inc), float(p.orbit_raan), float(p.orbit_u0))
    return SunModel(np.asarray(p.sun_dir_I, dtype=float), orbit)


def camera_config(p, frame_dir: str = "frames", frame_tag: str = "camera") -> CameraConfig:
    """The model's configuration from the FMU parameters (``p.name``: slave
    names), as an instance gets them from its scenario."""
    return CameraConfig(
        r_S_B=p.r_S_B, q_B_S=p.q_B_S, r_F_T=p.r_F_T, q_T_F=p.q_T_F, r_G_T=p.r_G_T,
        markers=mk.MarkerLayout(str(p.marker_kind), int(p.marker_count), p.marker_id, p.marker_n_T, p.marker_ab_m,
                                p.marker_height_m, p.marker_size_m, p.marker_plate_m),
        calib_focal_error=float(p.calib_focal_error),
        calib_principal_error_px=p.calib_principal_error,
        camera=rd.PinholeCamera(int(p.width_px), int(p.height_px), float(p.fov_x), p.dist_coeffs),
        geometry=mk.TargetGeometry(p.bus_size, p.panel_size, float(p.beam_length)),
        optics=rd.Optics(sun_dir_O=p.sun_dir_O, ambient=p.ambient, full_sun_dn=p.full_sun_dn,
                         read_noise_dn=p.read_noise_dn, psf_sigma_px=p.psf_sigma_px,
                         retro_dn=p.retro_dn, retro_ref_range_m=p.retro_ref_range,
                         ir_filter_gain=p.ir_filter_gain,
                         exposure_s=p.exposure, ambient_eclipse=p.ambient_eclipse,
                         blur_subframes=int(p.blur_subframes)),
        mount_error_r_m=p.mount_error_r, mount_error_rotvec_rad=p.mount_error_rotvec,
        outage_start_s=float(p.outage_start), outage_end_s=float(p.outage_end),
        sun=_sun_model(p), arm=_arm_occlusion(p),
        earth_orbit_radius_m=(R_EARTH + float(p.orbit_alt)) if bool(p.earth_in_view) else 0.0,
        seed=int(p.seed), latency_s=float(p.latency), max_reproj_px=float(p.max_reproj_px),
        max_sigma_att_rad=float(p.max_sigma_att),
        outlier_px=float(p.outlier_px), track_timeout_s=float(p.track_timeout),
        save_frames=bool(p.save_frames), frame_dir=frame_dir,
        frame_tag=frame_tag, frame_png=bool(p.frame_png),
        debug_overlay=bool(p.debug_overlay), pipelined=bool(p.pipelined))


def spacecraft_config(instance_parameters: dict, **changes) -> CameraConfig:
    """The camera a scenario instance describes -- its spacecraft data and lens
    (slave names, plain values) -- with every other setting at the unit's default
    and ``changes`` to CameraConfig fields: for tests and the benchmark."""
    return instance_config({k: v for k, v in instance_parameters.items() if k in SYSTEM_PARAMETERS + LENS_PARAMETERS},
                           **changes)


def instance_config(instance_parameters: dict, **changes) -> CameraConfig:
    """The camera with every parameter the instance sets (slave names, plain
    values; the rest at the unit's default) and ``changes`` to CameraConfig fields."""
    values = {p.name: p.default for p in CameraSlave.parameters}
    values.update({k: v for k, v in instance_parameters.items() if k in values})
    p = types.SimpleNamespace(**{k: np.array(v, float) if isinstance(v, list) else v for k, v in values.items()})
    return replace(camera_config(p), **changes)


class CameraSlave(UnitSlave):
    slot = "camera"
    # the model (renderer, OpenCV detector) is constant after setup and is not
    # copied by FMU state snapshots; its per-frame state lives in camera_state
    state_shared = ("model",)
    parameters = [
        Param("r_S_B", [0.0, 0.0, 0.0], unit="m", description="camera origin on the host body B, in B"),
        Param("q_B_S", _Z_TO_X, description="camera mounting: maps S (z boresight, x right, y down) to B"),
        Param("r_F_T", [-0.5, 0.0, 0.0], unit="m", description="feature frame F (TG or G) origin on the target, in T"),
        Param("q_T_F", _Z_TO_X, description="feature frame attitude: maps F to T"),
        Param("r_G_T", [-0.5, 0.0, 0.0], unit="m", description="grapple fixture position in T"),
        # the marker layout (markers.MarkerLayout, README "Marker layouts"): rows
        # 1..marker_count of the per-marker arrays; the start values are one
        # 20 cm ArUco marker (id 0) at the -x_T face centre
        Param("marker_kind", "aruco", description="fiducial kind: aruco, reflector or circle"),
        Param("marker_count", 1, type="Integer", min=1, max=mk.MAX_MARKERS, description="markers in the layout"),
        Param("marker_id", [0.0] * mk.MAX_MARKERS, description="each marker's ArUco id (reflectors, circles: unused)"),
        Param("marker_n_T", [-1.0, 0.0, 0.0] * mk.MAX_MARKERS,
              description="each marker's face: its outward normal, an axis of T (3 per marker)"),
        Param("marker_ab_m", [0.0, 0.0] * mk.MAX_MARKERS, unit="m",
              description="each marker's centre in its face's (u, v) axes from the face centre (2 per marker)"),
        Param("marker_height_m", [0.0] * mk.MAX_MARKERS, unit="m", description="each marker's height above its face"),
        Param("marker_size_m", [0.2] * mk.MAX_MARKERS, unit="m",
              description="each marker's size: ArUco black square side, reflector or circle radius"),
        Param("marker_plate_m", [0.0, 0.0, 0.0], unit="m",
              description="black plate on the first marker's face: centre (a, b), half side (0: none)"),
        Param("width_px", _C.width_px, type="Integer", min=16, description="image width"),
        Param("height_px", _C.height_px, type="Integer", min=16, description="image height"),
        Param("fov_x", float(_C.fov_x_rad), unit="rad", min=0.01, max=2.9, description="full horizontal field of view"),
        Param("dist_coeffs", _l(_C.dist_coeffs), description="lens distortion k1 k2 p1 p2 k3 (OpenCV)"),
        Param("calib_focal_error", 0.0, min=-0.2, max=0.2,
              description="true/nominal focal length - 1: the image uses the true lens, the pipeline the nominal"),
        Param("calib_principal_error", [0.0, 0.0], unit="px", description="true - nominal principal point"),
        Param("bus_size", [1.0, 1.0, 1.0], unit="m", min=0.0, description="target bus edges along x_T, y_T, z_T"),
        Param("panel_size", [0.0, 0.0], unit="m", min=0.0, description="each panel's size along x_T, y_T (0 = none)"),
        Param("beam_length", 0.0, unit="m", min=0.0, description="bus-to-panel beam length"),
        Param("sun_dir_O", _l(_O.sun_dir_O), description="direction toward the sun, in O"),
        Param("ambient", float(_O.ambient), min=0.0, max=1.0, description="earthshine / scattered light, fraction of full sun"),
        Param("full_sun_dn", float(_O.full_sun_dn), min=0.0, description="DN of a white surface facing the sun"),
        Param("read_noise_dn", float(_O.read_noise_dn), min=0.0, description="sensor read noise sigma (DN)"),
        Param("retro_dn", float(_O.retro_dn), min=0.0, description="retroreflector spot peak (DN) at retro_ref_range (reflector markers)"),
        Param("retro_ref_range", float(_O.retro_ref_range_m), unit="m", min=0.01, description="range of the retro_dn spot peak; flux ~ 1/d^4"),
        Param("ir_filter_gain", float(_O.ir_filter_gain), min=0.0, max=1.0, description="sunlit scene through the laser's narrowband filter (reflector markers)"),
        Param("psf_sigma_px", float(_O.psf_sigma_px), unit="px", min=0.0, description="optics blur sigma"),
        Param("exposure", float(_O.exposure_s), unit="s", min=0.0, description="exposure time for motion blur (0 = off)"),
        Param("blur_subframes", 1, type="Integer", min=1, max=16,
              description="motion blur: 1 = one render convolved along the mean image motion (cheap); n >= 2 = n sub-frames averaged (n renders)"),
        Param("mount_error_r", [0.0, 0.0, 0.0], unit="m",
              description="true - nominal camera position on B, in B (a mounting calibration error the navigation does not know)"),
        Param("mount_error_rotvec", [0.0, 0.0, 0.0], unit="rad",
              description="true camera attitude = nominal q_B_S turned by this rotation vector (in S)"),
        Param("outage_start", -1.0, unit="s", description="images taken in [outage_start, outage_end) are lost (valid = false)"),
        Param("outage_end", -1.0, unit="s", description="end of the outage window (<= outage_start: none)"),
        Param("frame_period", 0.0, unit="s", min=0.0,
              description="time between images (0: one per communication step); with a finer step the latency is resolved at that step"),
        Param("sun_model", 0, type="Integer", min=0, max=1,
              description="0: fixed sun_dir_O; 1: the plant's Sun (the r_sun_I input, else sun_dir_I) seen from the plant's orbit (the r_C_I input, else the circular orbit_*) at the image time, with its cylindrical Earth shadow"),
        Param("sun_dir_I", [1.0, 0.0, 0.0], description="direction to the Sun in I (sun_model 1 without an r_sun_I input; the plant's parameter of the same name)"),
        Param("orbit_alt", 500000.0, unit="m", min=0.0, description="reference circular orbit altitude above R_E (sun_model 1 and earth_in_view without an r_C_I input; as the plant)"),
        Param("orbit_inc", 0.0, unit="rad", description="reference orbit inclination (sun_model 1; as the plant)"),
        Param("orbit_raan", 0.0, unit="rad", description="reference orbit right ascension of the ascending node (sun_model 1; as the plant)"),
        Param("orbit_u0", 0.0, unit="rad", description="argument of latitude at t = 0 (sun_model 1; as the plant)"),
        Param("ambient_eclipse", 0.0, min=0.0, max=1.0, description="irradiance fraction left in the Earth's shadow (sun_model 1)"),
        Param("arm_occlusion", False, description="draw the chaser's arm links (capsules) over the target from the q_arm input: self-occlusion of the markers"),
        Param("host", 0, type="Integer", min=0, max=1, description="the camera's host body B: 0 the chaser bus C, 1 the end-effector E (places the arm for arm_occlusion)"),
        Param("arm_lengths", [0.0] * 5, unit="m", min=0.0, description="arm link lengths [li, l1, l2, lf, lo] (as the plant's l_arm)"),
        Param("arm_r_A0_C", [0.0, 0.0, 0.0], unit="m", description="arm mount A0 in C (as the plant's r_A0_C)"),
        Param("arm_q_C_A0", _Z_TO_X, description="arm mount attitude: maps A0 to C (the plant's: z_A0 along x_C)"),
        Param("arm_link_radius", 0.0, unit="m", min=0.0, description="link radius (as the plant's r_link)"),
        Param("earth_in_view", False, description="draw the Earth disc (albedo-lit, from orbit_alt) behind the target when it is in the field of view"),
        Param("seed", 0, type="Integer", description="noise seed: same seed and image time, same image bits"),
        Param("latency", 0.0, unit="s", min=0.0, description="processing latency: image to published pose"),
        Param("max_reproj_px", 2.0, unit="px", min=0.0, description="RMS reprojection error above which a fix is refused"),
        Param("max_sigma_att", float(np.deg2rad(5.0)), unit="rad", min=0.0,
              description="refuse fixes whose predicted attitude error (1 sigma, any axis) is larger"),
        Param("outlier_px", 3.0, unit="px", min=0.0, description="marker residual above which it is dropped as an outlier"),
        Param("track_timeout", 2.0, unit="s", min=0.0, description="how long the last fix seeds matching"),
        Param("save_frames", False, description="write every image to frame_dir for the log"),
        Param("frame_png", False, description="save PNG instead of JPEG"),
        Param("debug_overlay", False, description="saved frames carry detections and reprojected axes"),
        Param("pipelined", True,
              description="a frame whose result is due after its step (latency beyond the step) is processed in a worker thread while the other units step; false: in the stepping thread (same numbers)"),
    ]

    def setup(self, p):
        try:
            cfg = camera_config(p, frame_dir=p.frame_dir, frame_tag=self.instance_name or "camera")
        except ValueError as exc:
            raise UnitError(f"bad camera parameter: {exc}") from None
        previous = getattr(self, "model", None)
        if previous is not None:
            # initialisation mode re-runs setup + initial after every set (the
            # master iterates the initial exchange): the frame the last model
            # has in flight is waited for and dropped, not left writing the
            # same file as the new one's
            previous.close()
        self.model = CameraModel(cfg)
        self.camera_state = self.model.state
        self._last_capture_t = None
        self._frame_period = float(p.frame_period)
        self._next_frame_t = -np.inf
        self._n_failures = 0

    def initial(self, t, u):
        self.model.reset()
        self.camera_state = self.model.state
        out = self.model.step(t, self._poses(u), t, self._prior(u))
        self._last_capture_t = t
        self._next_frame_t = t + self._frame_period
        return out

    def step(self, t, dt, u):
        self.model.state = self.camera_state  # a restored FMU state brings its own copy
        if self._last_capture_t is not None and abs(t - self._last_capture_t) < 1e-12:
            # the image of this instant was taken when initialisation ended
            out = self.model.publish(t + dt)
        elif self._frame_period > 0.0 and t < self._next_frame_t - 1e-9:
            out = self.model.publish(t + dt)  # between images: results only
        else:
            out = self.model.step(t, self._poses(u), t + dt, self._prior(u))
            if self._frame_period > 0.0:
                # on the frame clock, not t + period: no drift with round-off
                self._next_frame_t = max(self._next_frame_t + self._frame_period, t + 0.5 * self._frame_period)
        self._last_capture_t = None
        self._report_failures()
        if self._frame_period == 0.0 or t + dt >= self._next_frame_t - 1e-9:
            self.model.prefetch(t + dt)  # the next step starts with an image
        return out

    def _get_fmu_state(self):
        if getattr(self, "model", None) is not None:
            self.model.settle()  # a frame in flight becomes a queued result, which the state holds
        return super()._get_fmu_state()

    def _set_fmu_state(self, state):
        if getattr(self, "model", None) is not None:
            self.model.discard()  # computed from the timeline being left
        super()._set_fmu_state(state)

    def terminate(self):
        model = getattr(self, "model", None)  # None: terminated before initialisation ended
        if model is not None:
            model.close()
        super().terminate()

    def _report_failures(self, limit: int = 5):
        """Frames the image processing failed on become FMI warnings (the
        first few, then a count), never an Error that would stop the run."""
        failures = self.model.failures
        while failures:
            t_img, reason = failures.pop(0)
            self._n_failures += 1
            if self._n_failures <= limit:
                self.warn(f"frame at t = {t_img:.9g} s lost: {reason}")
            elif self._n_failures == limit + 1:
                self.warn("more frames lost; further losses are not reported")

    def _poses(self, u) -> Poses:
        return ports.poses(u)

    def _prior(self, u) -> Prior | None:
        if not u["pred_valid"]:
            return None
        q = ports.unit_quaternion("q_S_F_pred", u["q_S_F_pred"])
        return Prior(quat.dcm(q), ports.finite("r_F_S_pred", u["r_F_S_pred"]))

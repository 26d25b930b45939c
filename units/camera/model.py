"""The camera unit in plain Python: truth poses in, image, measured pose out.

Frames: host body B (chaser bus C for the body camera CS, end-effector E for
the arm camera AS), camera S mounted on B at r_S_B with q_B_S (OpenCV axes:
z_S boresight, x_S image right, y_S image down), target body T, feature frame F
fixed to T at r_F_T, q_T_F (the target face frame TG for the body camera, the
grasping point G for the arm camera). Output: r_F_S, q_S_F.

Timing: an image is taken at the start of every step from the inputs of that
instant (t_image); its result is published at the first communication point
t >= t_image + latency_s. Until then (and whenever the pipeline rejects a
frame) valid = false and the pose outputs are zero / identity: they are never
a stale or guessed pose.
"""
from __future__ import annotations

import json
import os
import threading
import time
from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from proxops.units.common import quaternion as quat

from . import markers as mk
from .geometry import LatencyQueue, Poses, camera_from_target, feature_in_camera, invalid_outputs
from . import render as rd
from . import vision as vs
from .occlusion import ArmOcclusion, hidden_markers
from .worker import Worker

@dataclass(frozen=True)
class CameraConfig:
    """Every setting of one camera instance. The mounting, feature frame, grapple,
    marker layout and target geometry have no default: they are the scenario's."""

    r_S_B: np.ndarray
    q_B_S: np.ndarray
    r_F_T: np.ndarray
    q_T_F: np.ndarray
    r_G_T: np.ndarray  # grapple fixture position
    markers: mk.MarkerLayout
    geometry: mk.TargetGeometry
    camera: rd.PinholeCamera = field(default_factory=rd.PinholeCamera)
    optics: rd.Optics = field(default_factory=rd.Optics)
    seed: int = 0
    latency_s: float = 0.0
    max_reproj_px: float = 2.0
    # calibration errors: the image is formed by the true lens, the pipeline
    # uses the nominal one (an error-budget source; zero by default)
    calib_focal_error: float = 0.0  # relative: f_true = f_nominal (1 + e)
    calib_principal_error_px: np.ndarray = field(default_factory=lambda: np.zeros(2))
    # mounting error: the true camera sits at r_S_B + mount_error_r_m, turned by
    # exp(mount_error_rotvec_rad) (in S) from q_B_S; the navigation keeps the
    # nominal mounting, so this is a calibration error it does not know about
    mount_error_r_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    mount_error_rotvec_rad: np.ndarray = field(default_factory=lambda: np.zeros(3))
    # frames whose image time falls in [outage_start_s, outage_end_s) are lost
    # (valid = false): an outage of the sensor or its processing
    outage_start_s: float = -1.0
    outage_end_s: float = -1.0
    # sun: 0 = fixed sun_dir_O (Optics); 1 = the plant's Sun (or sun_dir_I) seen
    # from the plant's orbit (the r_C_I input; else the circular reference
    # orbit) at the image time, with the plant's cylindrical Earth shadow
    sun: "SunModel | None" = None
    # the chaser's arm drawn over the target (self-occlusion), from the joint
    # angles input: None = not drawn
    arm: "ArmOcclusion | None" = None
    # radius (m) of the reference orbit: > 0 draws the Earth disc when in view
    earth_orbit_radius_m: float = 0.0
    max_sigma_att_rad: float = np.deg2rad(5.0)  # refuse fixes whose predicted attitude error is larger
    outlier_px: float = 3.0
    track_timeout_s: float = 2.0  # how long the last own fix seeds matching
    save_frames: bool = False
    frame_dir: str = "frames"
    frame_tag: str = "camera"
    frame_png: bool = False  # False: JPEG (log_jpeg)
    debug_overlay: bool = False
    # a frame whose result is due after the step that takes it (latency_s
    # beyond the step) is rendered and processed in a worker thread while the
    # other units step (README, "Worker threads and determinism"); False: in
    # the stepping thread, the same numbers
    pipelined: bool = True

    def __post_init__(self):
        if not isinstance(self.markers, mk.MarkerLayout):
            raise ValueError(f"markers must be a MarkerLayout, got {type(self.markers).__name__}")
        if self.latency_s < 0.0:
            raise ValueError(f"latency_s must be >= 0, got {self.latency_s}")
        for name in ("q_B_S", "q_T_F"):
            q = np.asarray(getattr(self, name), dtype=float).reshape(-1)
            if q.shape != (4,) or not np.all(np.isfinite(q)) or np.linalg.norm(q) < 0.5:
                raise ValueError(f"{name} must be a unit quaternion [w, x, y, z], got {getattr(self, name)!r}")
            object.__setattr__(self, name, quat.normalize(q))
        object.__setattr__(self, "calib_principal_error_px",
                           np.asarray(self.calib_principal_error_px, dtype=float).reshape(2))
        for name in ("r_S_B", "r_F_T", "r_G_T", "mount_error_r_m", "mount_error_rotvec_rad"):
            v = np.asarray(getattr(self, name), dtype=float).reshape(-1)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise ValueError(f"{name} must be 3 finite numbers (m), got {getattr(self, name)!r}")
            object.__setattr__(self, name, v)


@dataclass
class CameraState:
    """Everything that changes from frame to frame (the rest of the model is
    constant after construction): what an FMU state snapshot must hold."""

    queue: LatencyQueue
    last_fix: tuple[float, vs.Prior] | None = None  # seeds matching of the next frame
    last_view: tuple[float, rd.View] | None = None  # motion blur needs the previous pose


class CameraModel:
    def __init__(self, cfg: CameraConfig):
        self.cfg = cfg
        self.marker_set = cfg.markers.marker_set(cfg.geometry)
        self.true_camera = replace(cfg.camera, focal_scale=cfg.camera.focal_scale * (1.0 + cfg.calib_focal_error),
                                   principal_offset_px=cfg.camera.principal_offset_px + cfg.calib_principal_error_px)
        self.renderer = rd.Renderer(self.true_camera, cfg.geometry, self.marker_set, cfg.optics)
        self.pipeline = vs.make_pipeline(cfg.camera, self.marker_set, quat.dcm(cfg.q_T_F), cfg.r_F_T,
                                         outlier_px=cfg.outlier_px, max_reproj_px=cfg.max_reproj_px,
                                         max_sigma_att_rad=cfg.max_sigma_att_rad)
        # the true mounting (the image); cfg.r_S_B / q_B_S are the nominal one
        self.R_B_S = quat.dcm(cfg.q_B_S) @ quat.dcm(quat.from_rotvec(cfg.mount_error_rotvec_rad))
        self.r_S_B_true = cfg.r_S_B + cfg.mount_error_r_m
        self.reset()

    def reset(self) -> None:
        self.discard()
        self.state = CameraState(LatencyQueue(self.cfg.latency_s))
        self.last_image: np.ndarray | None = None  # diagnostics, not state
        self.last_measurement: vs.Measurement | None = None
        self.render_time_s = 0.0
        self.failures: list[tuple[float, str]] = []  # (image time, reason) of frames the pipeline failed on
        # the frame in flight in a worker thread: (t_image, its state, Worker of
        # _capture); collected by settle() (not state: settled before a snapshot)
        self._in_flight: tuple[float, CameraState, Worker] | None = None

    # --- geometry -------------------------------------------------------------------
    def sun_O(self, p: Poses, t_s: float) -> tuple[np.ndarray, bool]:
        """Unit vector toward the sun in O and whether the target is sunlit."""
        if self.cfg.sun is None:
            return self.cfg.optics.sun_dir_O, True
        return self.cfg.sun.sun_O(t_s, p.r_T_O, p.r_sun_I, p.r_C_I, p.r_B_O)

    def view(self, p: Poses, t_s: float = 0.0) -> rd.View:
        R_S_T, r_T_S = camera_from_target(p, self.r_S_B_true, self.R_B_S)
        sun_O, lit = self.sun_O(p, t_s)
        capsules = ()
        if self.cfg.arm is not None and p.q_arm is not None:
            capsules = self.cfg.arm.capsules_S(p.q_arm, self.r_S_B_true, self.R_B_S)
        return rd.View(R_S_T, r_T_S, quat.dcm(p.q_O_T).T @ sun_O, sunlit=lit, capsules_S=capsules,
                       earth=self._earth(p, sun_O, lit))

    def _earth(self, p: Poses, sun_O, lit: bool):
        """The Earth seen from the camera: its centre is R below O's origin
        (+z_O is nadir; R the reference orbit's radius), or, given the plant's
        chaser position r_C_I, |r_C_I| below the host (the host taken as the
        chaser, and z_O as its vertical: the plant's O is the LVLH of its
        own J2 reference point, within |r_C_O| / R of it); radiance = Earth
        albedo x the sun's elevation at the point below the chaser (0 when
        the chaser is in the shadow: night side)."""
        if self.cfg.earth_orbit_radius_m <= 0.0:
            return None
        from proxops.units.common.frames import R_EARTH
        R_O_B = quat.dcm(p.q_O_B)
        R_O_S = R_O_B @ self.R_B_S
        r_S_O = np.asarray(p.r_B_O, float) + R_O_B @ self.r_S_B_true
        if p.r_C_I is None:
            c_O = np.array([0.0, 0.0, self.cfg.earth_orbit_radius_m])
        else:
            c_O = np.asarray(p.r_B_O, float) + np.array([0.0, 0.0, float(np.linalg.norm(p.r_C_I))])
        e_O = c_O - r_S_O
        dist = float(np.linalg.norm(e_O))
        e_O = e_O / dist
        radiance = rd.ALBEDO_EARTH * max(0.0, float(-e_O @ sun_O)) if lit else 0.0
        return rd.EarthView(R_O_S.T @ e_O, float(np.arcsin(min(1.0, R_EARTH / dist))), radiance)

    def true_feature_pose(self, p: Poses) -> tuple[np.ndarray, np.ndarray]:
        """Truth r_F_S, q_S_F in the true camera frame (for camera_ideal, tests
        and error statistics)."""
        R_S_T, r_T_S = camera_from_target(p, self.r_S_B_true, self.R_B_S)
        return feature_in_camera(R_S_T, r_T_S, self.cfg.r_F_T, quat.dcm(self.cfg.q_T_F))

    # --- one frame --------------------------------------------------------------------
    def capture(self, t_s: float, p: Poses, prior: vs.Prior | None = None) -> tuple[np.ndarray, vs.Measurement]:
        """Render and process the image of instant t (no timing logic)."""
        image, m, failure = self._capture(t_s, p, prior, self.state)
        if failure is not None:
            self.failures.append(failure)
        return image, m

    def _capture(self, t_s: float, p: Poses, prior: vs.Prior | None, st: CameraState):
        """The frame of instant t from the poses and the state ``st`` (which it
        advances): (image, measurement, (t, reason) of a failed frame or None).
        Touches nothing else a step reads, so it may run in a worker thread."""
        if self.cfg.outage_start_s <= t_s < self.cfg.outage_end_s:
            m = vs.Measurement.invalid("camera outage")
            self.last_image, self.last_measurement = None, m
            return None, m, None
        view = self.view(p, t_s)
        previous = None
        if self.cfg.optics.exposure_s > 0.0 and st.last_view is not None:
            previous = _extrapolate_back(st.last_view, (t_s, view), self.cfg.optics.exposure_s)
        t_ns = int(round(t_s * 1e9))
        t0 = time.perf_counter()
        image = self.renderer.render(view, t_ns, self.cfg.seed, previous)
        self.render_time_s = time.perf_counter() - t0
        st.last_view = (t_s, view)
        if prior is None and st.last_fix is not None and t_s - st.last_fix[0] <= self.cfg.track_timeout_s:
            prior = st.last_fix[1]
        # the plain frame is encoded and written while the pipeline works on it
        # (both in OpenCV, which releases the GIL); the overlay needs the result
        saver = None
        if self.cfg.save_frames and not self.cfg.debug_overlay:
            saver = Worker(self._save, image, None, t_ns)
        # markers the arm cuts are not used (ArUco; the point sets are hidden by the drawing alone)
        hidden = hidden_markers(self.marker_set.aruco, view.to_S, view.capsules_S)
        failure = None
        try:
            m = self.pipeline.measure(image, prior, hidden)
        except (cv2.error, np.linalg.LinAlgError, ValueError, FloatingPointError) as exc:
            # a frame the image processing chokes on is a lost frame, not the end
            # of the run: reported (warnings), counted, and never a pose
            m = vs.Measurement.invalid(f"image processing failed: {type(exc).__name__}: {exc}")
            failure = (t_s, m.reason)
        finally:
            if saver is not None:
                saver.result()  # the frame's file exists when its step ends, as without the thread
        if m.valid:
            st.last_fix = (t_s, vs.Prior(m.R_S_F, m.r_F_S))
        self.last_image, self.last_measurement = image, m
        if self.cfg.save_frames and self.cfg.debug_overlay:
            self._save(image, m, t_ns)
        elif self.cfg.save_frames:
            self._save_annotations(m, t_ns)
        return image, m, failure

    def close(self) -> None:
        """No work left running in a worker thread (the end of a run)."""
        self.discard()
        self.renderer.read_noise.wait()

    def prefetch(self, t_image: float) -> None:
        """The next image is expected at t_image: draw its read noise now, in a
        worker thread (a guess only saves time; another image time draws its
        own noise, the same bits). Not while a frame is in flight: that one
        takes the noise queued for it itself."""
        if self._in_flight is None and not self.cfg.outage_start_s <= t_image < self.cfg.outage_end_s:
            self.renderer.prefetch_noise(int(round(t_image * 1e9)), self.cfg.seed)

    def step(self, t_image: float, p: Poses, t_out: float, prior: vs.Prior | None = None) -> dict:
        """Take the image at t_image; return the outputs valid at t_out. A
        result due later than t_out is computed in a worker thread and
        collected (settle) before anything can read it: the next step, a
        publish at or after its due time, a state snapshot, the end."""
        self.settle()  # this frame starts from the previous one's state (prior, blur)
        if self.cfg.pipelined and t_image + self.cfg.latency_s > t_out + _DUE_EPS_S:
            # deterministic whatever the thread timing: the worker computes the
            # frame from its arguments and the state it was handed (nothing else
            # reads or writes either until settle), and settle runs at fixed
            # points of the schedule, never "when the thread is done"
            self._in_flight = (t_image, self.state, Worker(self._capture, t_image, p, prior, self.state))
            return self.publish(t_out)
        _, m = self.capture(t_image, p, prior)
        self.state.queue.push(t_image, measurement_outputs(m, t_image))
        return self.publish(t_out)

    def settle(self) -> None:
        """Wait for the frame in flight, if any, and queue its result."""
        if self._in_flight is not None:
            t_image, st, worker = self._in_flight
            self._in_flight = None
            _, m, failure = worker.result()
            if failure is not None:
                self.failures.append(failure)
            st.queue.push(t_image, measurement_outputs(m, t_image))

    def discard(self) -> None:
        """Wait for the frame in flight, if any, and drop it (a reset or a
        restored state: its result belongs to a timeline left behind)."""
        in_flight, self._in_flight = getattr(self, "_in_flight", None), None
        if in_flight is not None:
            try:
                in_flight[2].result()
            except Exception:  # noqa: BLE001 -- the dropped frame's failure is nobody's
                pass

    def publish(self, t_out: float) -> dict:
        """Outputs at t_out: the newest result whose latency has elapsed."""
        if self._in_flight is not None and self._in_flight[0] + self.cfg.latency_s <= t_out + _DUE_EPS_S:
            self.settle()
        return self.state.queue.publish(t_out)

    # --- frames for the log ---------------------------------------------------------
    def frame_path(self, t_ns: int) -> str:
        ext = "png" if self.cfg.frame_png else "jpg"
        return os.path.join(self.cfg.frame_dir, f"{self.cfg.frame_tag}_{t_ns:013d}.{ext}")

    def annotations_path(self, t_ns: int) -> str:
        return os.path.join(self.cfg.frame_dir, f"{self.cfg.frame_tag}_{t_ns:013d}.annotations.json")

    def _save_annotations(self, m: vs.Measurement, t_ns: int) -> None:
        """Next to the frame: what the pipeline found in it (vs.annotations), for
        the log's image annotations; written as a dot-file, then renamed."""
        path = self.annotations_path(t_ns)
        tmp = _dot_file(path)
        with open(tmp, "w") as f:
            json.dump(vs.annotations(self.cfg.camera, m), f, separators=(",", ":"))
        os.replace(tmp, path)

    def _save(self, image, m: vs.Measurement, t_ns: int) -> None:
        os.makedirs(self.cfg.frame_dir, exist_ok=True)
        if self.cfg.debug_overlay:  # the colour debug picture: JPEG quality 90
            ok, buf = cv2.imencode(".jpg", vs.draw_overlay(image, self.cfg.camera, m),
                                   [cv2.IMWRITE_JPEG_QUALITY, 90, cv2.IMWRITE_JPEG_OPTIMIZE, 1])
            data = buf.tobytes() if ok else None
        elif self.cfg.frame_png:
            ok, buf = cv2.imencode(".png", image)
            data = buf.tobytes() if ok else None
        else:
            data = log_jpeg(image, self.cfg.optics.read_noise_dn)
        path = self.frame_path(t_ns)
        # write a dot-file first, then rename: the recorder (which ignores
        # dot-files) never picks up a half-written frame
        tmp = _dot_file(path)
        if data is None:
            raise OSError(f"camera {self.cfg.frame_tag}: cannot encode frame {path}")
        with open(tmp, "wb") as f:
            f.write(data)
        os.replace(tmp, path)


# the JPEG quantisation table of the logged frames: one step of 8 for every DCT
# coefficient, so a block's mean (DC = 8 x mean) keeps 1 DN steps and fine detail
# is kept as finely as the broad shading (a visual table quantises it coarsest)
_LOG_QTABLE = [8] * 64


def log_jpeg(gray: np.ndarray, read_noise_dn: float) -> bytes:
    """The camera frame as it goes into the run's log (grayscale JPEG).

    The frames are flat surfaces plus the sensor's read noise, and the noise is
    what a JPEG spends its bytes on (at quality 90, ~80 kB of a 1024 x 1024
    frame). The read noise is smoothed first by an edge-preserving (bilateral)
    filter whose range is 3 sigma of the noise -- steps in the scene larger than
    that are kept -- and the result is encoded with a flat quantisation table.
    Against the noise-free scene the logged frame is closer (PSNR and SSIM) than
    quality 90 of the raw frame, in ~1/5 of the bytes (docs/master.md,
    Recording sizes); the noise itself is not kept (frame_png keeps the exact
    frame). Pillow writes it: OpenCV's encoder takes no quantisation table."""
    import io

    from PIL import Image

    img = np.ascontiguousarray(gray)
    if read_noise_dn > 0.0:
        img = cv2.bilateralFilter(img, 5, 3.0 * float(read_noise_dn), 3.0)
    out = io.BytesIO()
    Image.fromarray(img).save(out, "JPEG", qtables=[_LOG_QTABLE], optimize=True)
    return out.getvalue()


def _dot_file(path: str) -> str:
    """The dot-file a frame's file is written to before its rename (the
    importer ignores dot-files), one per writing thread: two writers of the
    same frame never share it."""
    return os.path.join(os.path.dirname(path), f".{os.path.basename(path)}.{threading.get_ident()}")


_DUE_EPS_S = 1e-9  # as LatencyQueue's: a result due at t_out (within round-off) is published there


def measurement_outputs(m: vs.Measurement, t_image: float) -> dict:
    if not m.valid:
        out = invalid_outputs(t_image)
        out["n_markers"] = 0
        return out
    return {"r_F_S": m.r_F_S.copy(), "q_S_F": quat.from_dcm(m.R_S_F), "valid": True,
            "n_markers": int(m.n_markers), "reproj_err": float(m.reproj_err_px), "t_image": t_image,
            "sigma_r_F_S": m.sigma_pos_S.copy(), "sigma_att_S": m.sigma_att_S.copy()}


def _extrapolate_back(last: tuple[float, rd.View], now: tuple[float, rd.View], exposure_s: float) -> rd.View:
    """View at the start of the exposure, from the last two frames' motion
    (constant relative velocity): the camera has no velocity input."""
    (t0, v0), (t1, v1) = last, now
    dt = t1 - t0
    if dt <= 0.0:
        return v1
    s = exposure_s / dt
    dR = v0.R_S_T @ v1.R_S_T.T  # rotation from now back to the last frame
    rvec = cv2.Rodrigues(dR)[0] * s
    R = cv2.Rodrigues(rvec)[0] @ v1.R_S_T
    return rd.View(R, v1.r_T_S + s * (v0.r_T_S - v1.r_T_S), v1.sun_T, v1.sunlit, v1.capsules_S, v1.earth)


@dataclass(frozen=True)
class SunModel:
    """The sun as the plant sees it (units/plant/src/environment.c): the
    plant's ephemeris Sun r_sun_I when the input carries it (else a fixed
    direction sun_dir_I in I, the plant's parameter of the same name), and the
    plant's cylindrical Earth shadow (README, "Sun and Earth shadow").

    Where the scene is: from the plant's chaser position r_C_I when the input
    carries it (the plant's J2 orbit), else from the camera's circular
    reference orbit (units/common/frames.py). O turns with the orbit, so the
    sun turns in O at the orbital rate (360 deg per orbit: 3.6 deg/min in LEO)."""

    sun_dir_I: np.ndarray
    orbit: object  # units.common.frames.CircularOrbit

    def __post_init__(self):
        s = np.asarray(self.sun_dir_I, dtype=float).reshape(3)
        n = float(np.linalg.norm(s))
        if not np.isfinite(n) or n == 0.0:
            raise ValueError(f"sun_dir_I must be a non-zero vector, got {self.sun_dir_I!r}")
        object.__setattr__(self, "sun_dir_I", s / n)

    def frame_I(self, t_s: float, r_C_I=None, r_B_O=None) -> tuple[np.ndarray, np.ndarray]:
        """R_I_O and the position in I of O's origin. Without r_C_I: the
        circular reference orbit's. With the plant's chaser position r_C_I
        (the host B at r_B_O taken as the chaser C: exact for a camera on the
        bus; an arm camera within the arm's reach of C, SC2 2.8 m, SC1 4.3 m,
        moves the shadow edge by 0.4 ms at 7.3 km/s, 1.4 ms at 3.1 km/s): z_O the nadir of r_C_I, y_O minus the circular orbit's
        normal made orthogonal to it (the plant's O is the LVLH of its J2
        orbit, whose plane turns by < 1e-4 rad in a run of minutes), and O's
        origin r_C_I - R_I_O r_B_O."""
        if r_C_I is None:
            r0_I, _ = self.orbit.state_I(t_s)
            return self.orbit.dcm_I_O(t_s), r0_I
        r_C_I = np.asarray(r_C_I, dtype=float)
        z = -r_C_I / float(np.linalg.norm(r_C_I))
        y = self.orbit.dcm_I_O(t_s)[:, 1]  # the circular orbit's y_O (minus its normal)
        y = y - (y @ z) * z
        y = y / float(np.linalg.norm(y))
        R_I_O = np.column_stack((np.cross(y, z), y, z))
        return R_I_O, r_C_I - R_I_O @ np.asarray(r_B_O, dtype=float)

    def sun_O(self, t_s: float, r_P_O, r_sun_I=None, r_C_I=None, r_B_O=None) -> tuple[np.ndarray, bool]:
        """Sun direction in O and whether the point r_P_O is lit; from the
        plant's ephemeris Sun r_sun_I when given (geocentric direction, as the
        plant's SRP and shadow take it), else the fixed sun_dir_I; the orbit
        from r_C_I (with the host's r_B_O) when given (frame_I)."""
        R_I_O, r0_I = self.frame_I(t_s, r_C_I, r_B_O)
        r_I = r0_I + R_I_O @ np.asarray(r_P_O, dtype=float)
        s = self.sun_dir_I if r_sun_I is None else np.asarray(r_sun_I, float) / float(np.linalg.norm(r_sun_I))
        return R_I_O.T @ s, not in_earth_shadow(r_I, s)


def in_earth_shadow(r_I, s_I) -> bool:
    """The plant's cylindrical Earth shadow (units/plant/src/environment.c,
    in_shadow): the point r_I (geocentric, in I) is in shadow when it is
    behind the Earth (r_I . s < 0) and within R_E of the Earth-Sun line of
    the unit Sun direction s_I."""
    from proxops.units.common.frames import R_EARTH
    along = float(r_I @ s_I)
    return along < 0.0 and float(np.linalg.norm(r_I - along * s_I)) < R_EARTH

"""Image processing and pose: markers in the image -> pose of frame F in S.

Three pipelines, one per marker set (markers.py), sharing the PnP back end:

* ArucoPipeline  cv2.aruco.ArucoDetector with sub-pixel corner refinement; ids
  give the correspondences.
* RetroPipeline  bright-spot centroids; correspondences from a prior pose when
  one is available (navigation prediction or the last own fix), otherwise by
  acquisition: the convex hull of the nine coplanar reflectors keeps its cyclic
  order under perspective, so a handful of hull-to-hull homography hypotheses
  identifies every spot.
* CirclePipeline  white ellipses on the black plate, identity by size rank,
  P3P seeds refined on the ellipse edges (conic fit), the branch chosen by
  the edge misfit (or, if still ambiguous, by the prior).

PnP: IPPE for coplanar points, SQPnP otherwise, then Levenberg-Marquardt
refinement; points whose residual exceeds ``outlier_px`` are dropped and the
pose is solved again. Every fix carries predicted 1-sigma errors (Gauss-Newton
covariance). A pose is reported valid only when enough correspondences
survive, the RMS reprojection error is below ``max_reproj_px``, a planar
mirror ambiguity is settled (by the residuals, or a prior that clearly
favours one solution) and the predicted attitude sigma is below
``max_sigma_att``; otherwise ``valid`` is false and the pose is not used.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy.optimize import least_squares, linear_sum_assignment

from . import markers as mk
from .render import PinholeCamera


@dataclass
class Measurement:
    valid: bool
    R_S_F: np.ndarray = field(default_factory=lambda: np.eye(3))
    r_F_S: np.ndarray = field(default_factory=lambda: np.zeros(3))
    n_markers: int = 0
    reproj_err_px: float = 0.0
    image_pts: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # used, for the overlay
    object_pts_F: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # their model points, in F
    reason: str = ""
    # predicted 1-sigma errors: position of F and attitude (rotation vector), in S
    sigma_pos_S: np.ndarray = field(default_factory=lambda: np.zeros(3))
    sigma_att_S: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @classmethod
    def invalid(cls, reason: str, n_markers: int = 0) -> "Measurement":
        return cls(False, n_markers=n_markers, reason=reason)


@dataclass(frozen=True)
class Prior:
    """Predicted pose of F in S used to seed matching."""

    R_S_F: np.ndarray
    r_F_S: np.ndarray


def _rodrigues(R):
    return cv2.Rodrigues(np.asarray(R, dtype=float))[0]


def _reproject(camera: PinholeCamera, obj_F, rvec, tvec) -> np.ndarray:
    px, _ = cv2.projectPoints(np.asarray(obj_F, dtype=float).reshape(-1, 1, 3), rvec, tvec, camera.K,
                              camera.dist_coeffs)
    return px.reshape(-1, 2)


def _left_jacobian(phi: np.ndarray) -> np.ndarray:
    """SO(3) left Jacobian: a change d(rvec) of OpenCV's rotation vector
    rotates the frame by J_l(rvec) d(rvec), expressed in S."""
    theta = float(np.linalg.norm(phi))
    P = np.array([[0.0, -phi[2], phi[1]], [phi[2], 0.0, -phi[0]], [-phi[1], phi[0], 0.0]])
    if theta < 1e-8:
        return np.eye(3) + 0.5 * P
    return (np.eye(3) + (1.0 - np.cos(theta)) / theta**2 * P
            + (theta - np.sin(theta)) / theta**3 * (P @ P))


def pose_sigmas(J: np.ndarray, rvec, sigma_px: float) -> tuple[np.ndarray, np.ndarray] | None:
    """1-sigma position (m) and attitude (rad) errors in S from the Jacobian
    (n_residuals x 6, w.r.t. rvec then tvec) of residuals with std sigma_px:
    the Gauss-Newton covariance sigma^2 (J'J)^-1; None when J'J is singular."""
    try:
        cov = sigma_px**2 * np.linalg.inv(J.T @ J)
    except np.linalg.LinAlgError:
        return None
    Jl = _left_jacobian(np.ravel(rvec))
    cov_att = Jl @ cov[:3, :3] @ Jl.T
    diag_pos, diag_att = np.diag(cov[3:, 3:]), np.diag(cov_att)
    if np.any(diag_pos < 0.0) or np.any(diag_att < 0.0):
        return None
    return np.sqrt(diag_pos), np.sqrt(diag_att)


def _is_coplanar(obj: np.ndarray, tol_m: float = 1e-6) -> bool:
    centred = obj - obj.mean(axis=0)
    return np.linalg.svd(centred, compute_uv=False)[-1] < tol_m * max(1.0, len(obj))


class PoseSolver:
    """PnP with outlier rejection, shared by the pipelines."""

    # IPPE's two mirror-image solutions of a planar target are told apart by
    # their reprojection errors only when the worse one is clearly worse; when
    # they are not (small or frontal markers) and differ by more than the flip
    # tolerance, a prior decides, and without one the frame is refused rather
    # than risking a flipped pose
    # the better fit is "clearly" better when its sum of squared residuals is
    # lower by more than this many (sigma_floor_px)^2: a likelihood-ratio test
    # at ~3 sigma
    ambiguity_chi2 = 9.0
    flip_tolerance_rad = np.deg2rad(4.0)

    # floor of the image-point noise used for the predicted sigmas: corner and
    # centroid errors are partly systematic, so a tiny fit residual must not
    # promise a tiny error
    sigma_floor_px = 0.15

    def __init__(self, camera: PinholeCamera, outlier_px: float = 3.0, max_reproj_px: float = 2.0,
                 max_sigma_att_rad: float = np.deg2rad(5.0)):
        self.camera = camera
        self.outlier_px = outlier_px
        self.max_reproj_px = max_reproj_px
        self.max_sigma_att_rad = max_sigma_att_rad
        self.last_reason = ""

    def point_noise(self, n: int, point_sigma_px=None) -> np.ndarray:
        """Image-point noise (px) per point: the caller's, else the floor."""
        if point_sigma_px is None:
            return np.full(n, self.sigma_floor_px)
        return np.maximum(np.asarray(point_sigma_px, dtype=float), self.sigma_floor_px)

    def sigmas(self, obj_F, rvec, tvec, rms_px: float, point_sigma_px=None):
        """Predicted pose errors of a PnP solution (see pose_sigmas): each
        point weighted by its noise, which is at least what the fit's own
        residual says."""
        _, jac = cv2.projectPoints(np.asarray(obj_F, dtype=float).reshape(-1, 1, 3), rvec, tvec, self.camera.K,
                                   self.camera.dist_coeffs)
        n = 2 * len(obj_F)
        noise = np.maximum(self.point_noise(len(obj_F), point_sigma_px), rms_px * np.sqrt(n / max(n - 6, 1)))
        return pose_sigmas(jac[:, :6] / np.repeat(noise, 2)[:, None], rvec, 1.0)

    def solve(self, obj_F: np.ndarray, img: np.ndarray, groups: np.ndarray, min_groups: int,
              min_points: int = 4, prior: Prior | None = None, point_sigma_px=None):
        """Pose from correspondences; ``groups`` labels points of one marker so
        that an outlier marker is removed as a whole. Returns
        (rvec, tvec, keep-mask, rms px) or None."""
        keep = np.ones(len(obj_F), bool)
        noise = self.point_noise(len(obj_F), point_sigma_px)
        self.last_reason = "no consistent pose"
        while True:
            if keep.sum() < min_points or len(np.unique(groups[keep])) < min_groups:
                return None
            sol = self._solve_once(obj_F[keep], img[keep], prior, noise[keep])
            if sol is None:
                return None
            rvec, tvec = sol
            resid = np.linalg.norm(_reproject(self.camera, obj_F, rvec, tvec) - img, axis=1)
            worst_group, worst = None, self.outlier_px
            for g in np.unique(groups[keep]):
                err = float(np.sqrt(np.mean(resid[keep & (groups == g)] ** 2)))
                if err > worst:
                    worst_group, worst = g, err
            if worst_group is None:
                rms = float(np.sqrt(np.mean(resid[keep] ** 2)))
                return rvec, tvec, keep, rms
            keep &= groups != worst_group

    def _solve_once(self, obj, img, prior: Prior | None, noise=None):
        K, dist = self.camera.K, self.camera.dist_coeffs
        obj = np.ascontiguousarray(obj, dtype=np.float64).reshape(-1, 1, 3)
        img = np.ascontiguousarray(img, dtype=np.float64).reshape(-1, 1, 2)
        pts = obj.reshape(-1, 3)
        if _is_coplanar(pts):
            # OpenCV's IPPE misbehaves unless the plane is z = 0 near the
            # origin (84 px residuals seen on a face 1 m from F): solve in a
            # frame P on the plane, then express the solutions for F
            centre = pts.mean(axis=0)
            R_F_P = np.linalg.svd(pts - centre)[2].T  # columns: in-plane, in-plane, normal
            if np.linalg.det(R_F_P) < 0.0:
                R_F_P[:, 2] *= -1.0
            obj_P = ((pts - centre) @ R_F_P).copy()
            obj_P[:, 2] = 0.0
            try:
                n, rvecs_P, tvecs_P, errs = cv2.solvePnPGeneric(obj_P.reshape(-1, 1, 3), img, K, dist,
                                                                flags=cv2.SOLVEPNP_IPPE)
            except cv2.error:
                return None
            rvecs, tvecs = [], []
            for rv, tv in zip(rvecs_P, tvecs_P):
                R_S_P = cv2.Rodrigues(rv)[0]
                R_S_F = R_S_P @ R_F_P.T
                rvecs.append(cv2.Rodrigues(R_S_F)[0])
                tvecs.append(tv - (R_S_F @ centre).reshape(3, 1))
        else:
            try:
                n, rvecs, tvecs, errs = cv2.solvePnPGeneric(obj, img, K, dist, flags=cv2.SOLVEPNP_SQPNP)
            except cv2.error:
                return None
        if n == 0:
            return None
        idx = self._pick(rvecs, tvecs, np.ravel(errs) if errs is not None else np.zeros(n), prior, pts,
                         img.reshape(-1, 2), self.point_noise(len(pts), noise))
        if idx is None:
            return None  # last_reason says why
        rvec, tvec = rvecs[idx], tvecs[idx]
        rvec, tvec = cv2.solvePnPRefineLM(obj, img, K, dist, rvec.copy(), tvec.copy())
        if tvec[2, 0] <= 0.0:
            return None
        return rvec, tvec

    def _pick(self, rvecs, tvecs, errs, prior: Prior | None, obj_F, img, noise) -> int | None:
        """Index of the solution to refine, or None when ambiguous. Two
        solutions matter only when they differ by more than the flip
        tolerance and by more than three predicted sigmas (face-on and far,
        the mirror poses straddle the truth within the pose's own
        uncertainty, which the sigma outputs report). Then the noise-weighted
        residuals decide if they clearly can; a prior, if one is given, must
        agree with them (or decides alone when they cannot); without a clear
        decision the frame is refused."""
        wssr = [float(np.sum(np.sum((_reproject(self.camera, obj_F, r, t) - img) ** 2, axis=1) / noise**2))
                for r, t in zip(rvecs, tvecs)]
        order = np.argsort(wssr)
        best = int(order[0])
        if len(rvecs) < 2:
            return best
        second = int(order[1])
        R_best, R_second = cv2.Rodrigues(rvecs[best])[0], cv2.Rodrigues(rvecs[second])[0]
        apart = _angle(R_best, R_second)
        if apart <= self.flip_tolerance_rad:
            return best
        sig = self.sigmas(obj_F, rvecs[best], tvecs[best], 0.0, noise)
        if sig is not None and apart <= 3.0 * float(np.max(sig[1])):
            return best
        clear = wssr[second] - wssr[best] > self.ambiguity_chi2
        favoured = None if prior is None else _closer_to_prior([best, second], [R_best, R_second], prior)
        if clear and (prior is None or favoured in (None, best)):
            return best
        if not clear and favoured is not None:
            return favoured
        self.last_reason = ("planar pose ambiguous: residuals and prior disagree" if clear else
                            "planar pose ambiguous (mirror solutions fit alike), no prior to decide")
        return None


def _closer_to_prior(indices, rotations, prior: "Prior"):
    """The candidate the prior favours: clearly nearer to it in attitude
    (at most 0.7 times as far as any other); None when the prior lies about
    half way between them and cannot decide (a guess could be the mirror)."""
    d = np.array([_angle(R, prior.R_S_F) for R in rotations])
    order = np.argsort(d)
    if len(d) > 1 and d[order[0]] > 0.7 * d[order[1]]:
        return None
    return indices[int(order[0])]


def _angle(R_a, R_b) -> float:
    c = (np.trace(R_a.T @ R_b) - 1.0) * 0.5
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


class _Pipeline:
    def __init__(self, camera: PinholeCamera, marker_set: mk.MarkerSet, R_T_F: np.ndarray, r_F_T: np.ndarray,
                 outlier_px: float = 3.0, max_reproj_px: float = 2.0, max_sigma_att_rad: float = np.deg2rad(5.0)):
        self.camera = camera
        self.marker_set = marker_set
        self.R_F_T = np.asarray(R_T_F, dtype=float).T
        self.r_F_T = np.asarray(r_F_T, dtype=float)
        self.solver = PoseSolver(camera, outlier_px, max_reproj_px, max_sigma_att_rad)
        if getattr(type(self), "sigma_floor_px", None) is not None:
            self.solver.sigma_floor_px = type(self).sigma_floor_px
        self.timing_s = (0.0, 0.0)

    def measure(self, gray: np.ndarray, prior: Prior | None = None, hidden: frozenset = frozenset()) -> Measurement:
        """Find the features in the image, identify them, solve the pose;
        ``hidden``: ids of markers the chaser's arm cuts (occlusion.py), not
        used even when detected. ``timing_s`` keeps (detection,
        identification + PnP) times."""
        t0 = time.perf_counter()
        found = self.features(gray)
        if hidden:
            found = {i: quad for i, quad in found.items() if i not in hidden}
        t1 = time.perf_counter()
        m = self.solve_features(found, prior)
        self.timing_s = (t1 - t0, time.perf_counter() - t1)
        return m

    def to_F(self, p_T: np.ndarray) -> np.ndarray:
        return (np.asarray(p_T, dtype=float) - self.r_F_T) @ self.R_F_T.T

    def _result(self, sol, obj_F, img_pts, n_markers, point_sigma_px=None) -> Measurement:
        if sol is None:
            return Measurement.invalid(self.solver.last_reason, n_markers)
        rvec, tvec, keep, rms = sol
        if rms > self.solver.max_reproj_px:
            return Measurement.invalid(f"reprojection error {rms:.2f} px too large", n_markers)
        noise = None if point_sigma_px is None else np.asarray(point_sigma_px)[keep]
        sig = self.solver.sigmas(obj_F[keep], rvec, tvec, rms, noise)
        return self._checked(Measurement(True, cv2.Rodrigues(rvec)[0], tvec.ravel().copy(), n_markers, rms,
                                         img_pts[keep], object_pts_F=obj_F[keep]), sig)

    def _checked(self, m: Measurement, sig) -> Measurement:
        """Attach the predicted sigmas; refuse a fix too weak to be trusted
        (a lone small marker seen face-on constrains its tilt by degrees)."""
        if sig is None:
            return Measurement.invalid("pose not observable from these points", m.n_markers)
        m.sigma_pos_S, m.sigma_att_S = sig
        if float(np.max(m.sigma_att_S)) > self.solver.max_sigma_att_rad:
            return Measurement.invalid(f"weak geometry: predicted attitude error "
                                       f"{np.rad2deg(np.max(m.sigma_att_S)):.1f} deg", m.n_markers)
        return m


class ArucoPipeline(_Pipeline):
    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, mk.ARUCO_DICTIONARY))
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        params.cornerRefinementWinSize = 5  # px; 3 leaves ~0.15 px corner bias on 20 cm markers
        params.cornerRefinementMinAccuracy = 0.01
        self.detector = cv2.aruco.ArucoDetector(dictionary, params)
        self.corners_F = {m.marker_id: self.to_F(m.corners_T) for m in self.marker_set.aruco}

    # markers seen more obliquely than ~72 deg (foreshortening < 0.3) are
    # dropped: their corners err by 1-2 px while the 4-corner fit still looks
    # perfect, so neither the residual nor the sigmas would say so
    min_foreshortening = 0.3

    # corner noise grows as markers shrink and turn away (the refinement
    # window spans whole cells; measured ~0.15 px at 150 px face-on, ~0.4 px
    # at 30 px): sigma = k / (mean side x foreshortening)
    corner_noise_k_px2 = 12.0

    def corner_noise_px(self, quad: np.ndarray) -> float:
        side = float(np.mean(np.linalg.norm(np.roll(quad, -1, axis=0) - quad, axis=1)))
        return self.corner_noise_k_px2 / max(side * foreshortening(quad), 1.0)

    def detect(self, gray: np.ndarray):
        """Known markers by id -> their four corners (px), TL, TR, BR, BL."""
        corners, ids, _ = self.detector.detectMarkers(gray)
        found: dict[int, np.ndarray] = {}
        repeated = set()
        if ids is not None:
            for c, i in zip(corners, ids.ravel()):
                i = int(i)
                if i not in self.corners_F:
                    continue
                if i in found:  # each id exists once on the target: both are suspect
                    repeated.add(i)
                    continue
                quad = c.reshape(4, 2).astype(float)
                if foreshortening(quad) >= self.min_foreshortening:
                    found[i] = quad
        for i in repeated:
            found.pop(i, None)
        return found

    def features(self, gray: np.ndarray):
        return self.detect(gray)

    def solve_features(self, found, prior: Prior | None = None) -> Measurement:
        if not found:
            return Measurement.invalid("no marker detected")
        ids = sorted(found)
        obj = np.concatenate([self.corners_F[i] for i in ids])
        img = np.concatenate([found[i] for i in ids])
        groups = np.repeat(np.arange(len(ids)), 4)
        noise = np.repeat([self.corner_noise_px(found[i]) for i in ids], 4)
        sol = self.solver.solve(obj, img, groups, min_groups=1, prior=prior, point_sigma_px=noise)
        m = self._result(sol, obj, img, len(ids), noise)
        if m.valid:
            m.n_markers = int(len(np.unique(groups[sol[2]])))
        return m


def foreshortening(quad: np.ndarray) -> float:
    """~cos(view angle) of a square imaged as quad (TL, TR, BR, BL): the ratio
    of the singular values of its mean edge vectors (exact for an affine view,
    whatever the in-plane rotation)."""
    tl, tr, br, bl = quad
    A = np.column_stack((0.5 * ((tr - tl) + (br - bl)), 0.5 * ((bl - tl) + (br - tr))))
    s = np.linalg.svd(A, compute_uv=False)
    return float(s[1] / s[0]) if s[0] > 0.0 else 0.0


def homography_dlt(src: np.ndarray, dst: np.ndarray) -> np.ndarray | None:
    """Least-squares homography dst ~ H src from >= 4 point pairs by the
    normalised DLT (Hartley). Written out because cv2.findHomography costs
    ~0.5 ms a call here, and acquisition tries dozens of hypotheses."""
    def normaliser(p):
        c = p.mean(axis=0)
        scale = np.sqrt(2.0) / max(np.mean(np.linalg.norm(p - c, axis=1)), 1e-12)
        return np.array([[scale, 0.0, -scale * c[0]], [0.0, scale, -scale * c[1]], [0.0, 0.0, 1.0]])
    Ts, Td = normaliser(src), normaliser(dst)
    a = (np.column_stack((src, np.ones(len(src)))) @ Ts.T)
    b = (np.column_stack((dst, np.ones(len(dst)))) @ Td.T)
    zero = np.zeros((len(a), 3))
    A = np.vstack((np.hstack((a, zero, -b[:, :1] * a)), np.hstack((zero, a, -b[:, 1:2] * a))))
    h = np.linalg.svd(A)[2][-1]
    H = np.linalg.inv(Td) @ h.reshape(3, 3) @ Ts
    if not np.all(np.isfinite(H)) or abs(H[2, 2]) < 1e-12:
        return None
    return H / H[2, 2]


def _weighted_centroid(gray: np.ndarray, x, y, w, h, floor: float, pad: int = 2):
    H, W = gray.shape
    x0, y0, x1, y1 = max(x - pad, 0), max(y - pad, 0), min(x + w + pad, W), min(y + h + pad, H)
    patch = gray[y0:y1, x0:x1].astype(np.float64) - floor
    np.maximum(patch, 0.0, out=patch)
    total = patch.sum()
    if total <= 0.0:
        return None
    ys, xs = np.mgrid[y0:y1, x0:x1]
    return np.array([(patch * xs).sum() / total, (patch * ys).sum() / total])


class RetroPipeline(_Pipeline):
    # spots peak at 250 DN at 5 m (~120 at 6 m); behind the narrowband filter
    # the sunlit bus stays below ~10 DN and panel backs below ~16 DN
    threshold_dn = 40.0
    min_area_px, max_area_px = 2, 4000
    gate_px = 25.0
    min_tracked = 6  # reflectors a prior-seeded fix must use to be accepted
    # spot centroids of these ideal spots err by ~0.005 px; 0.15 px (the corner
    # floor) would make the predicted sigmas 20x too cautious
    sigma_floor_px = 0.02

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.points_F = self.to_F(self.marker_set.points_T())
        # in-plane coordinates (the layout's rows at height 0, first): identification works in the face plane
        plane = [p for p in self.marker_set.points if p.height_m == 0.0]
        self.n_coplanar = len(plane)
        ab = np.array([p.ab_m for p in plane])
        hull = cv2.convexHull(ab.astype(np.float32), returnPoints=False).ravel()
        self.model_ab = ab
        self.hull_idx = hull
        self.inner_idx = np.array([i for i in range(len(ab)) if i not in set(hull)])

    def spots(self, gray: np.ndarray) -> np.ndarray:
        _, binary = cv2.threshold(gray, self.threshold_dn, 255, cv2.THRESH_BINARY)
        # outer contours: ~10x faster than connectedComponentsWithStats on a
        # sparse megapixel frame (a few spots on black)
        contours, _ = cv2.findContours(binary, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        out = []
        for contour in contours:
            x, y, w, h = cv2.boundingRect(contour)
            area = cv2.countNonZero(binary[y:y + h, x:x + w])
            if self.min_area_px <= area <= self.max_area_px and max(w, h) <= 4 * min(w, h) + 2:
                c = _weighted_centroid(gray, x, y, w, h, 0.5 * self.threshold_dn)
                if c is not None:
                    out.append(c)
        return np.array(out).reshape(-1, 2)

    def features(self, gray: np.ndarray):
        return self.spots(gray)

    def solve_features(self, spots, prior: Prior | None = None) -> Measurement:
        if len(spots) < 4:
            return Measurement.invalid(f"{len(spots)} spots, need 4", len(spots))
        if prior is not None:
            pairs = self._match_prior(spots, prior)
            if pairs is not None:
                m = self._solve_pairs(spots, pairs, prior)
                # a fix seeded by the prior must explain most spots; otherwise the
                # prior may be off (or stale) and matching starts from scratch
                if m.valid and m.n_markers >= min(self.min_tracked, len(spots)):
                    return m
        pairs = self._acquire(spots)
        if pairs is None:
            return Measurement.invalid("spots not identified", len(spots))
        return self._solve_pairs(spots, pairs, None)

    def _solve_pairs(self, spots, pairs, prior: Prior | None) -> Measurement:
        model_idx, spot_idx = pairs
        obj, img = self.points_F[model_idx], spots[spot_idx]
        sol = self.solver.solve(obj, img, np.arange(len(obj)), min_groups=4, prior=prior)
        m = self._result(sol, obj, img, len(obj))
        if m.valid:
            m.n_markers = int(sol[2].sum())
        return m

    def _match_prior(self, spots, prior: Prior):
        rvec, tvec = _rodrigues(prior.R_S_F), prior.r_F_S.reshape(3, 1)
        pred = _reproject(self.camera, self.points_F, rvec, tvec)
        cost = np.linalg.norm(pred[:, None, :] - spots[None, :, :], axis=2)
        rows, cols = linear_sum_assignment(np.where(cost < self.gate_px, cost, 1e6))
        ok = cost[rows, cols] < self.gate_px
        if ok.sum() < 4:
            return None
        return rows[ok], cols[ok]

    def _acquire(self, spots):
        """Hull-order hypotheses: drop at most one spot (the out-of-plane one
        may sit on the hull), match the remaining hull to the model hull for
        every cyclic shift and both orientations, verify the inner points by
        the homography, keep the hypothesis that explains most spots."""
        n_hull = len(self.hull_idx)
        best, best_score = None, (0, np.inf)
        for drop in [None, *range(len(spots))]:
            keep = np.array([i for i in range(len(spots)) if i != drop])
            if len(keep) < self.n_coplanar:
                continue
            pts = spots[keep].astype(np.float32)
            hull = cv2.convexHull(pts, returnPoints=False).ravel()
            if len(hull) != n_hull:
                continue
            for direction in (1, -1):
                for shift in range(n_hull):
                    order = keep[hull[(shift + direction * np.arange(n_hull)) % n_hull]]
                    H = homography_dlt(self.model_ab[self.hull_idx], spots[order])
                    if H is None:
                        continue
                    pred = cv2.perspectiveTransform(self.model_ab[None, :, :].astype(np.float64), H)[0]
                    cost = np.linalg.norm(pred[:, None, :] - spots[None, :, :], axis=2)
                    rows, cols = linear_sum_assignment(cost)
                    ok = cost[rows, cols] < 0.5 * self.gate_px
                    score = (int(ok.sum()), float(cost[rows, cols][ok].sum()))
                    if score[0] > best_score[0] or (score[0] == best_score[0] and score[1] < best_score[1]):
                        best, best_score = (rows[ok], cols[ok]), score
            if best_score[0] == self.n_coplanar and best_score[1] < 0.1 * self.gate_px * self.n_coplanar:
                break  # every coplanar reflector explained: no need to try more drops
        if best is None or best_score[0] < self.n_coplanar:
            return None
        model_idx, spot_idx = best
        return self._add_offset_point(spots, model_idx, spot_idx)

    def _add_offset_point(self, spots, model_idx, spot_idx):
        """Pose from the identified plane, then look for the offset reflector."""
        sol = self.solver._solve_once(self.points_F[model_idx], spots[spot_idx], None)
        if sol is None:
            return model_idx, spot_idx
        rvec, tvec = sol
        free = [i for i in range(len(spots)) if i not in set(spot_idx)]
        if free:
            pred = _reproject(self.camera, self.points_F[9:10], rvec, tvec)[0]
            d = np.linalg.norm(spots[free] - pred, axis=1)
            j = int(np.argmin(d))
            if d[j] < self.gate_px:
                return np.append(model_idx, 9), np.append(spot_idx, free[j])
        return model_idx, spot_idx


class CirclePipeline(_Pipeline):
    threshold_dn = 20.0  # between the black plate (<10 DN in full sun) and a white circle in earthshine (~26 DN)
    min_area_px = 12
    # RMS contour misfit (px) after refinement: a right pose scores ~0.2-0.3 px
    # (pixel quantisation of the edge points); above this the fix is refused
    max_misfit_px = 0.6
    ambiguity_px = 0.1  # refined solutions closer than this in misfit are indistinguishable
    contour_points = 48  # edge points per circle used by the refinement

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.points_F = self.to_F(self.marker_set.points_T())
        self.radii = np.array([p.radius_m for p in self.marker_set.points])
        self.rank = np.argsort(self.radii)  # model index of the smallest, middle, largest
        # centre, in-plane axes and radius of each circle in F, for the conic model
        pts = self.marker_set.points
        self._circle_c = self.to_F(np.array([p.centre_T for p in pts]))
        self._circle_u = np.array([self.R_F_T @ p.u_T for p in pts])
        self._circle_v = np.array([self.R_F_T @ p.v_T for p in pts])
        self._circle_r = np.array([p.radius_m for p in pts])

    def blobs(self, gray: np.ndarray):
        """White, elliptical blobs with a dark surround: (centre, area, contour)."""
        _, binary = cv2.threshold(gray, self.threshold_dn, 255, cv2.THRESH_BINARY)
        contours, _ = cv2.findContours(binary, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
        out = []
        for c in contours:
            area = cv2.contourArea(c)
            if area < self.min_area_px or len(c) < 8:
                continue
            (cx, cy), (d1, d2), ang = cv2.fitEllipse(c)
            if min(d1, d2) < 3.0 or not self._is_ellipse(c, (cx, cy), (d1, d2), ang):
                continue
            levels = self._dark_surround(gray, (cx, cy), (d1, d2), ang)
            if levels is None:
                continue
            x, y, w, h = cv2.boundingRect(c)
            centre = _weighted_centroid(gray, x, y, w, h, 0.5 * self.threshold_dn, pad=1)
            edge = self._mid_level_contour(gray, (x, y, w, h), 0.5 * (levels[0] + levels[1]))
            if centre is not None and edge is not None:
                out.append((centre, area, edge))
        return out

    @staticmethod
    def _mid_level_contour(gray, box, level, pad: int = 3):
        """Edge points of a blob at the level half way between plate and
        circle (where an anti-aliased edge truly is, whatever the lighting):
        the contour of the thresholded blob runs through boundary pixel
        centres, half a pixel inside that level, so it is pushed out by 0.5 px."""
        H, W = gray.shape
        x, y, w, h = box
        x0, y0, x1, y1 = max(x - pad, 0), max(y - pad, 0), min(x + w + pad, W), min(y + h + pad, H)
        binary = (gray[y0:y1, x0:x1] > level).astype(np.uint8)
        contours, _ = cv2.findContours(binary, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        if not contours:
            return None
        pts = max(contours, key=len).reshape(-1, 2).astype(float) + (x0, y0)
        if len(pts) < 8:
            return None
        radial = pts - pts.mean(axis=0)
        radial /= np.maximum(np.linalg.norm(radial, axis=1, keepdims=True), 1e-9)
        return pts + 0.5 * radial

    @staticmethod
    def _is_ellipse(contour, centre, axes, angle_deg, tol: float = 0.06) -> bool:
        """All contour points within tol (relative) of the fitted ellipse:
        rejects quads (bus faces, panels), whose corners stick out ~15 %."""
        a, b = 0.5 * axes[0], 0.5 * axes[1]
        t = np.deg2rad(angle_deg)
        d = contour.reshape(-1, 2) - np.asarray(centre)
        x = d[:, 0] * np.cos(t) + d[:, 1] * np.sin(t)
        y = -d[:, 0] * np.sin(t) + d[:, 1] * np.cos(t)
        rho = np.sqrt((x / a) ** 2 + (y / b) ** 2)
        return bool(np.max(np.abs(rho - 1.0)) < tol + 1.5 / min(a, b))

    def _dark_surround(self, gray, centre, axes, angle_deg):
        """(plate level, circle level) in DN when the blob sits on a dark
        surround, else None."""
        H, W = gray.shape
        big = (axes[0] * 1.8, axes[1] * 1.8)
        small = (axes[0] * 1.3, axes[1] * 1.3)
        r = int(np.ceil(0.5 * max(big))) + 2
        x0, y0 = int(centre[0]) - r, int(centre[1]) - r
        if x0 < 0 or y0 < 0 or x0 + 2 * r >= W or y0 + 2 * r >= H:
            return None  # surround not fully in the image: cannot be judged
        roi = gray[y0:y0 + 2 * r, x0:x0 + 2 * r]
        mask = np.zeros_like(roi)
        c = (centre[0] - x0, centre[1] - y0)
        cv2.ellipse(mask, (c, big, angle_deg), 255, -1)
        cv2.ellipse(mask, (c, small, angle_deg), 0, -1)
        inner = np.zeros_like(roi)
        cv2.ellipse(inner, (c, (axes[0] * 0.6, axes[1] * 0.6), angle_deg), 255, -1)
        ring = cv2.mean(roi, mask)[0]
        core = cv2.mean(roi, inner)[0]
        return (ring, core) if ring < 0.35 * core else None

    def features(self, gray: np.ndarray):
        return self.blobs(gray)

    def solve_features(self, blobs, prior: Prior | None = None) -> Measurement:
        if len(blobs) < 3:
            return Measurement.invalid(f"{len(blobs)} circles, need 3", len(blobs))
        if len(blobs) == 3:  # identity by size rank: needs no prior, cannot be misled by one
            chosen = [blobs[i] for i in np.argsort([b[1] for b in blobs])]
            chosen = {int(self.rank[k]): chosen[k] for k in range(3)}
        elif prior is not None:  # extra blobs: the prediction picks the three
            chosen = self._match_prior(blobs, prior)
        else:
            chosen = None
        if not chosen or len(chosen) < 3:
            return Measurement.invalid("circles not identified", len(blobs))
        model = np.array(sorted(chosen))
        img = np.array([chosen[i][0] for i in model])
        obj = self.points_F[model]
        K, dist = self.camera.K, self.camera.dist_coeffs
        n, rvecs, tvecs = cv2.solveP3P(obj.reshape(-1, 1, 3), img.reshape(-1, 1, 2), K, dist,
                                       flags=cv2.SOLVEPNP_P3P)
        if n == 0:
            return Measurement.invalid("P3P has no solution", 3)
        n_S = self.to_F(self.marker_set.points[0].n_T + self.r_F_T)  # plate normal, in F
        edges = self._edge_points(model, chosen)
        plausible = []
        for rvec, tvec in zip(rvecs, tvecs):
            R = cv2.Rodrigues(rvec)[0]
            if tvec[2, 0] <= 0.0 or (R @ n_S) @ (R @ obj[0] + tvec.ravel()) >= 0.0:
                continue  # behind the camera, or the plate turned away
            x = np.concatenate((rvec.ravel(), tvec.ravel()))
            plausible.append((float(np.sqrt(np.mean(self._conic_residuals(x, model, edges) ** 2))), rvec, tvec))
        plausible.sort(key=lambda c: c[0])
        candidates = []
        for _, rvec, tvec in plausible[:2]:  # the two best-fitting seeds: refining all four costs 2x
            rvec, tvec, cost, jac = self._refine(model, edges, rvec, tvec)
            R = cv2.Rodrigues(rvec)[0]
            if tvec[2, 0] <= 0.0:
                continue
            candidates.append((cost, rvec, tvec, R, jac))
        if not candidates:
            return Measurement.invalid("no P3P solution in front of the camera", 3)
        candidates.sort(key=lambda c: c[0])
        fitting = [c for c in candidates if c[0] < candidates[0][0] + self.ambiguity_px]
        distinct = [c for c in fitting if _angle(c[3], fitting[0][3]) > np.deg2rad(1.0)]
        if distinct:  # solutions that fit the edges alike but differ in attitude
            if prior is None:
                return Measurement.invalid("P3P ambiguous without a prior", 3)
            # the prediction (navigation, or the last fix) decides, if it clearly can
            pick = _closer_to_prior(list(range(len(fitting))), [c[3] for c in fitting], prior)
            if pick is None:
                return Measurement.invalid("P3P ambiguous and the prior cannot decide", 3)
            candidates = [fitting[pick]]
        rms, rvec, tvec, _, jac = candidates[0]
        if rms > self.max_misfit_px:
            return Measurement.invalid(f"ellipse misfit {rms:.2f} px too large", 3)
        n = len(jac) if jac is not None else 0
        sig = None if jac is None else pose_sigmas(
            jac, rvec, max(rms * np.sqrt(n / max(n - 6, 1)), self.solver.sigma_floor_px))
        return self._checked(Measurement(True, cv2.Rodrigues(rvec)[0], tvec.ravel().copy(), 3, rms, img,
                                         object_pts_F=obj), sig)

    def _edge_points(self, model, chosen):
        """Undistorted edge points of each identified circle, evenly thinned."""
        out = []
        for i in model:
            pts = chosen[i][2]
            pts = pts[np.linspace(0, len(pts) - 1, min(len(pts), self.contour_points)).astype(int)]
            if self.camera.distorted:
                pts = cv2.undistortPoints(pts.reshape(-1, 1, 2), self.camera.K, self.camera.dist_coeffs,
                                          P=self.camera.K).reshape(-1, 2)
            out.append(np.column_stack((pts, np.ones(len(pts)))))
        return out

    def _conic_residuals(self, x, model, edges) -> np.ndarray:
        """Approximate geometric distance (px) of every edge point from the
        image conic of its circle under pose x = (rvec, tvec): the circle's
        plane maps to the image by H = K [R u, R v, R c + t], its conic
        diag(1, 1, -r^2) to C = H^-T Q H^-1, and x'Cx / |grad| ~ distance."""
        R = cv2.Rodrigues(x[:3])[0]
        t = x[3:]
        c_F, u_F, v_F, r = (self._circle_c[model], self._circle_u[model], self._circle_v[model],
                            self._circle_r[model])
        # (n, 3, 3): columns R u, R v, R c + t of each circle, then K
        H = np.einsum("ij,njk->nik", self.camera.K,
                      np.stack((u_F @ R.T, v_F @ R.T, c_F @ R.T + t), axis=2))
        try:
            H_inv = np.linalg.inv(H)
        except np.linalg.LinAlgError:
            return np.full(sum(len(e) for e in edges), 1e3)
        Q = np.zeros((len(model), 3, 3))
        Q[:, 0, 0] = Q[:, 1, 1] = 1.0
        Q[:, 2, 2] = -r * r
        C = np.transpose(H_inv, (0, 2, 1)) @ Q @ H_inv
        res = []
        for k, pts in enumerate(edges):
            Cx = pts @ C[k].T
            f = np.einsum("ij,ij->i", pts, Cx)
            res.append(f / np.maximum(2.0 * np.hypot(Cx[:, 0], Cx[:, 1]), 1e-12))
        return np.concatenate(res)

    def _refine(self, model, edges, rvec, tvec):
        """Pose fitted to all edge points (Levenberg-Marquardt from a P3P
        solution): uses the ellipses' shapes, not only their centres, and
        removes the perspective bias of the blob centroids. Returns
        (rvec, tvec, RMS misfit px, residual Jacobian)."""
        x0 = np.concatenate((np.ravel(rvec), np.ravel(tvec)))
        try:
            sol = least_squares(self._conic_residuals, x0, args=(model, edges), method="lm", x_scale="jac",
                                xtol=1e-7, ftol=1e-7, max_nfev=100)
            x, jac = sol.x, sol.jac
        except (ValueError, np.linalg.LinAlgError):
            x, jac = x0, None
        rms = float(np.sqrt(np.mean(self._conic_residuals(x, model, edges) ** 2)))
        return x[:3].reshape(3, 1), x[3:].reshape(3, 1), rms, jac

    def _match_prior(self, blobs, prior: Prior):
        rvec, tvec = _rodrigues(prior.R_S_F), prior.r_F_S.reshape(3, 1)
        pred = _reproject(self.camera, self.points_F, rvec, tvec)
        cost = np.array([[np.linalg.norm(p - b[0]) for b in blobs] for p in pred])
        rows, cols = linear_sum_assignment(cost)
        # gate: under half the predicted spacing, so a match cannot swap circles
        spacing = min(np.linalg.norm(pred[i] - pred[j]) for i in range(len(pred)) for j in range(i))
        gate = 0.45 * spacing
        return {int(r): blobs[c] for r, c in zip(rows, cols) if cost[r, c] < gate}


PIPELINES = {mk.ARUCO: ArucoPipeline, mk.REFLECTOR: RetroPipeline, mk.CIRCLE: CirclePipeline}


def make_pipeline(camera, marker_set, R_T_F, r_F_T, **kw) -> _Pipeline:
    return PIPELINES[marker_set.kind](camera, marker_set, R_T_F, r_F_T, **kw)


def annotations(camera: PinholeCamera, m: Measurement) -> dict:
    """What the image processing found, to draw over the frame in a viewer: the
    detected features the fix used (circles) and their model points reprojected
    with the measured pose (crosses), plus a line of text; the JSON form of
    foxglove.ImageAnnotations without timestamps (the image's are taken). Foxglove
    puts the origin at the top-left corner of the top-left pixel, OpenCV at its
    centre: +0.5 px."""
    def pts(uv):
        return [{"x": round(float(u) + 0.5, 2), "y": round(float(v) + 0.5, 2)} for u, v in uv]

    green, orange = {"r": 0.1, "g": 1.0, "b": 0.2, "a": 1.0}, {"r": 1.0, "g": 0.55, "b": 0.0, "a": 1.0}
    doc = {"circles": [{"position": p, "diameter": 14.0, "thickness": 2.0, "outline_color": green}
                       for p in pts(m.image_pts)],
           "points": [], "texts": []}
    if m.valid and len(m.object_pts_F):
        uv = _reproject(camera, m.object_pts_F, _rodrigues(m.R_S_F), m.r_F_S.reshape(3, 1))
        doc["points"].append({"type": "POINTS", "points": pts(uv), "thickness": 6.0, "outline_color": orange})
        label = f"fix: {m.n_markers} markers, reprojection {m.reproj_err_px:.2f} px"
    else:
        label = f"no fix: {m.reason}"
    doc["texts"].append({"position": {"x": 12.0, "y": 36.0}, "text": label, "font_size": 24.0,
                         "text_color": {"r": 1.0, "g": 1.0, "b": 1.0, "a": 1.0},
                         "background_color": {"r": 0.0, "g": 0.0, "b": 0.0, "a": 0.6}})
    return doc


def draw_overlay(gray: np.ndarray, camera: PinholeCamera, m: Measurement, axis_len_m: float = 0.1) -> np.ndarray:
    """Colour debug image: used image points (green) and the axes of F drawn
    with the measured pose (x red, y green, z blue)."""
    out = cv2.cvtColor(gray, cv2.COLOR_GRAY2BGR)
    for p in m.image_pts:
        cv2.circle(out, (int(round(p[0] * 16)), int(round(p[1] * 16))), 5 * 16, (0, 255, 0), 1, cv2.LINE_AA, 4)
    if m.valid:
        cv2.drawFrameAxes(out, camera.K, camera.dist_coeffs, _rodrigues(m.R_S_F), m.r_F_S.reshape(3, 1),
                          axis_len_m, 2)
    label = f"valid n={m.n_markers} err={m.reproj_err_px:.2f}px" if m.valid else f"invalid: {m.reason}"
    cv2.putText(out, label, (10, 30), cv2.FONT_HERSHEY_SIMPLEX, 0.8, (0, 200, 255), 2, cv2.LINE_AA)
    return out

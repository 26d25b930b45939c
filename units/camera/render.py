"""Synthetic image of the target: pinhole camera, OpenCV rasterisation, no GPU.

Camera frame S (OpenCV convention): z_S along the boresight, x_S to the image
right, y_S to the image bottom; pixel (0, 0) is the centre of the top-left
pixel. Projection u = fx x/z + cx, v = fy y/z + cy, then optional Brown-Conrady
lens distortion (OpenCV's k1, k2, p1, p2, k3).

What is drawn, in painter's order (exact for these shapes, see `_draw_order`):
the two panels (both sides: cells / white back), the bus (back faces culled)
with its marker decals, each surface shaded by the sun (Lambert + ambient
earthshine); retroreflector spots (lit by the chaser's own laser, seen
through a narrowband filter that dims the sunlit scene), then optics blur
(Gaussian PSF), read noise, 8-bit quantisation. Space is black.

Why hand-written: no maintained CPU rasteriser in Python renders textured
polygons into an 8-bit OpenCV image at ~10 ms per megapixel; cv2.fillConvexPoly
(anti-aliased, sub-pixel) and cv2.warpPerspective (marker textures) do the
pixel work, numpy the geometry.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from . import markers as mk
from .occlusion import Z_NEAR_M, clip_capsule
from .worker import Worker

SUBPIXEL_BITS = 4  # cv2 drawing "shift": coordinates carry 1/16 px
_SHIFT_SCALE = float(1 << SUBPIXEL_BITS)


@dataclass(frozen=True)
class PinholeCamera:
    width_px: int = 1024
    height_px: int = 1024
    fov_x_rad: float = np.deg2rad(50.0)  # full horizontal field of view
    dist_coeffs: np.ndarray = field(default_factory=lambda: np.zeros(5))  # k1 k2 p1 p2 k3
    focal_scale: float = 1.0  # true / nominal focal length (calibration error of the real lens)
    principal_offset_px: np.ndarray = field(default_factory=lambda: np.zeros(2))  # true - nominal principal point

    def __post_init__(self):
        if self.width_px < 16 or self.height_px < 16:
            raise ValueError(f"camera resolution must be at least 16x16 px, got {self.width_px}x{self.height_px}")
        if not 0.0 < self.fov_x_rad < np.pi * 0.95:
            raise ValueError(f"camera fov_x_rad must be in (0, 0.95 pi), got {self.fov_x_rad}")
        object.__setattr__(self, "dist_coeffs", np.asarray(self.dist_coeffs, dtype=float).reshape(5))
        object.__setattr__(self, "principal_offset_px", np.asarray(self.principal_offset_px, dtype=float).reshape(2))
        if not 0.5 < self.focal_scale < 2.0:
            raise ValueError(f"camera focal_scale must be in (0.5, 2), got {self.focal_scale}")
        f = 0.5 * self.width_px / np.tan(0.5 * self.fov_x_rad) * self.focal_scale
        c = 0.5 * (np.array([self.width_px, self.height_px]) - 1.0) + self.principal_offset_px
        object.__setattr__(self, "_K", np.array([[f, 0.0, c[0]], [0.0, f, c[1]], [0.0, 0.0, 1.0]]))

    @property
    def focal_px(self) -> float:
        return float(self._K[0, 0])

    @property
    def K(self) -> np.ndarray:
        return self._K.copy()

    @property
    def distorted(self) -> bool:
        return bool(np.any(self.dist_coeffs != 0.0))

    def project(self, p_S: np.ndarray) -> np.ndarray:
        """Ideal (undistorted) pixel coordinates of points (N, 3) in S, z > 0."""
        K = self._K
        z = p_S[:, 2:3]
        return p_S[:, :2] / z * K[0, 0] + K[:2, 2]


@dataclass(frozen=True)
class Optics:
    """Radiometry and sensor (DN = 8-bit digital number)."""

    # unit vector toward the sun, in O; default: from behind the chaser (which
    # sits at -x_O) and above (-z_O is zenith), so the -x_T face is lit
    sun_dir_O: np.ndarray = field(default_factory=lambda: np.array([-0.6, 0.3, -0.75]))
    ambient: float = 0.12  # earthshine/scattered light as a fraction of full sun
    full_sun_dn: float = 230.0  # DN of a white Lambertian surface facing the sun
    # retroreflectors under the chaser's laser: returned flux falls as 1/d^4
    # (illumination 1/d^2, return 1/d^2); retro_dn is the spot peak at retro_ref_range_m
    retro_dn: float = 250.0
    retro_ref_range_m: float = 5.0
    ir_filter_gain: float = 0.1  # sunlit scene through the laser's narrowband filter (retro set only)
    retro_blur_px: float = 0.8  # Gaussian sigma of a reflector spot (optics PSF)
    psf_sigma_px: float = 0.0  # optional Gaussian blur of the whole frame
    read_noise_dn: float = 2.0  # Gaussian read noise sigma
    exposure_s: float = 0.0  # >0: motion blur over the exposure (needs the previous pose)
    ambient_eclipse: float = 0.0  # irradiance fraction in the Earth's shadow (no sun, no earthshine)
    blur_subframes: int = 1  # 1: one render + line kernel; >= 2: that many sub-frames averaged

    def __post_init__(self):
        sun = np.asarray(self.sun_dir_O, dtype=float).reshape(3)
        n = np.linalg.norm(sun)
        if not np.isfinite(n) or n == 0.0:
            raise ValueError(f"sun_dir_O must be a non-zero vector, got {self.sun_dir_O!r}")
        object.__setattr__(self, "sun_dir_O", sun / n)
        if self.retro_ref_range_m <= 0.0:
            raise ValueError(f"optics retro_ref_range_m must be > 0, got {self.retro_ref_range_m}")
        for name in ("ambient", "ambient_eclipse", "read_noise_dn", "psf_sigma_px", "exposure_s", "retro_dn", "ir_filter_gain"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"optics {name} must be >= 0, got {getattr(self, name)}")


# Albedos (fraction of full-sun DN)
ALBEDO_BUS = 0.45  # MLI-covered bus
ALBEDO_CELLS = 0.12  # solar-cell side of the panels
ALBEDO_PANEL_BACK = 0.7
ALBEDO_WHITE = 0.95
ALBEDO_BLACK = 0.04
ALBEDO_ARM = 0.35  # arm links: grey thermal blanket (assumed)
ALBEDO_EARTH = 0.3  # Bond albedo of the Earth
_EARTH_GRID = 4  # the Earth's limb is computed on a grid this much coarser, then interpolated
_EARTH_SKIP_MARGIN = 1e-5  # cos units: far above the few float32 ulps of the interpolation

_MIP_CELL_PX = (2, 4, 8, 16, 32)  # ArUco texture resolutions (px per cell)


def _aruco_textures(marker_id: int) -> list[np.ndarray]:
    """Marker texture with its quiet zone (one white cell), at several
    resolutions: warping from the level nearest the on-screen size avoids the
    aliasing of a single large texture (a poor man's mipmap)."""
    dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, mk.ARUCO_DICTIONARY))
    cells = mk.ARUCO_BITS + 2
    out = []
    for cell_px in _MIP_CELL_PX:
        img = cv2.aruco.generateImageMarker(dictionary, marker_id, cells * cell_px, borderBits=1)
        img = cv2.copyMakeBorder(img, cell_px, cell_px, cell_px, cell_px, cv2.BORDER_CONSTANT, value=255)
        out.append(np.where(img > 127, ALBEDO_WHITE, ALBEDO_BLACK).astype(np.float32))
    return out


@dataclass(frozen=True)
class EarthView:
    """The Earth seen from the camera: direction of its centre in S, angular
    radius, and the radiance of the disc (fraction of full sun)."""

    centre_S: np.ndarray
    angular_radius_rad: float
    radiance: float


@dataclass
class View:
    """Relative geometry of one frame: target T seen from camera S."""

    R_S_T: np.ndarray  # rotation T -> S
    r_T_S: np.ndarray  # target origin in S (m)
    sun_T: np.ndarray  # unit vector toward the sun, in T
    sunlit: bool = True  # False in the Earth's shadow: no direct sun, only ambient_eclipse
    # the chaser's own arm links as capsules (p0_S, p1_S, radius_m), drawn over
    # the target: they hide the markers behind them (self-occlusion)
    capsules_S: tuple = ()
    earth: "EarthView | None" = None  # the Earth disc behind the target, when in view

    @property
    def camera_T(self) -> np.ndarray:
        """Camera centre in T."""
        return -self.R_S_T.T @ self.r_T_S

    def to_S(self, p_T: np.ndarray) -> np.ndarray:
        return p_T @ self.R_S_T.T + self.r_T_S


def clip_near(poly_S: np.ndarray, z_near: float = Z_NEAR_M) -> np.ndarray:
    """Sutherland-Hodgman clip of a convex polygon (N, 3) against z >= z_near."""
    inside = poly_S[:, 2] >= z_near
    if inside.all():
        return poly_S
    if not inside.any():
        return poly_S[:0]
    out = []
    n = len(poly_S)
    for i in range(n):
        a, b = poly_S[i], poly_S[(i + 1) % n]
        a_in, b_in = a[2] >= z_near, b[2] >= z_near
        if a_in:
            out.append(a)
        if a_in != b_in:
            s = (z_near - a[2]) / (b[2] - a[2])
            out.append(a + s * (b - a))
    return np.array(out)


class Renderer:
    """Draws frames of one target (geometry + marker set) for one camera."""

    def __init__(self, camera: PinholeCamera, geometry: mk.TargetGeometry, marker_set: mk.MarkerSet,
                 optics: Optics):
        self.camera = camera
        self.geometry = geometry
        self.marker_set = marker_set
        self.optics = optics
        self.faces = {f.name: f for f in geometry.faces()}
        self.panels = geometry.panels()
        self.textures = {m.marker_id: _aruco_textures(m.marker_id) for m in marker_set.aruco}
        self._distort_maps = self._make_distortion_maps() if camera.distorted else None
        gain = optics.ir_filter_gain if marker_set.kind == mk.REFLECTOR else 1.0
        self.scene_dn = optics.full_sun_dn * gain
        self.last_smear_px = 0.0  # diagnostics: image smear of the last blurred frame
        self._rays_cache = None
        self.read_noise = ReadNoise((camera.height_px, camera.width_px), optics.read_noise_dn)

    @property
    def _rays(self) -> np.ndarray:
        """Unit rays in S (H/4, W/4, 3) at the centres of a 4x coarser pixel grid
        (cv2.resize's: coarse pixel i is centred on full pixel 4 i + 1.5),
        built on first use."""
        if self._rays_cache is None:
            cam = self.camera
            K = cam.K
            hs, ws = -(-cam.height_px // _EARTH_GRID), -(-cam.width_px // _EARTH_GRID)
            sy, sx = cam.height_px / hs, cam.width_px / ws
            ys, xs = np.mgrid[0:hs, 0:ws].astype(np.float32)
            ys, xs = (ys + 0.5) * sy - 0.5, (xs + 0.5) * sx - 0.5
            r = np.stack(((xs - K[0, 2]) / K[0, 0], (ys - K[1, 2]) / K[1, 1], np.ones_like(xs)), axis=-1)
            self._rays_cache = (r / np.linalg.norm(r, axis=-1, keepdims=True)).astype(np.float32)
        return self._rays_cache

    @property
    def _half_diag_fov(self) -> float:
        cam = self.camera
        return float(np.arctan(0.5 * np.hypot(cam.width_px, cam.height_px) / cam.focal_px))

    # --- public -----------------------------------------------------------------
    def render(self, view: View, t_ns: int, seed: int, previous: View | None = None) -> np.ndarray:
        """8-bit grey frame. ``previous`` (the view one exposure earlier)
        switches on motion blur by averaging sub-frames along the motion."""
        if self.optics.exposure_s > 0.0 and previous is not None:
            img = self._motion_blurred(view, previous)
        else:
            img = self._render_clean(view)
        return self._sensor(img, t_ns, seed)

    def render_clean(self, view: View) -> np.ndarray:
        """Noise-free 8-bit frame, for tests and calibration."""
        return self._render_clean(view)

    # --- geometry -----------------------------------------------------------------
    def _draw_order(self, view: View) -> list[str]:
        """Painter's order of the three disjoint convex parts: a panel lies
        beyond the plane |y_T| = bus_y/2, so whichever side of that plane the
        camera is on decides which of the two is drawn last (separating-plane
        test: exact, unlike depth sorting of centroids)."""
        y_c = view.camera_T[1]
        y_edge = 0.5 * self.geometry.bus_size_m[1]
        if y_c > y_edge:
            return ["panel-1", "bus", "panel+1"]
        if y_c < -y_edge:
            return ["panel+1", "bus", "panel-1"]
        # between the planes: both panels behind the bus's planes; of the two
        # (separated by y = 0) the one on the camera's side goes last
        return ["panel-1", "panel+1", "bus"] if y_c >= 0.0 else ["panel+1", "panel-1", "bus"]

    def _shade(self, n_T: np.ndarray, view: View) -> float:
        """Irradiance factor of a surface of normal n: Lambert + ambient; in
        eclipse only the (much weaker) eclipse ambient is left."""
        if not view.sunlit:
            return self.optics.ambient_eclipse
        return self.optics.ambient + (1.0 - self.optics.ambient) * max(0.0, float(n_T @ view.sun_T))

    def _polygon_px(self, poly_T: np.ndarray, view: View) -> np.ndarray | None:
        poly_S = clip_near(view.to_S(poly_T))
        if len(poly_S) < 3:
            return None
        return self.camera.project(poly_S)

    def _fill(self, img: np.ndarray, px: np.ndarray, value: float, antialias: bool = True) -> None:
        """Fill a convex polygon given in exact pixel coordinates. OpenCV's
        rasteriser paints every polygon too large (measured: edges 0.7 px
        outward with LINE_AA, 0.5 px with LINE_8), which would bias every
        feature edge and so the poses; the polygon is inset by that much first."""
        px = inset_convex(px, AA_GROWTH_PX if antialias else LINE8_GROWTH_PX)
        if px is None:
            return  # thinner than the rasteriser's growth: below one pixel wide
        # keep coordinates inside int range of the rasteriser (points behind
        # z_near are clipped already; far off-screen ones are harmless)
        pts = np.clip(np.round(px * _SHIFT_SCALE), -(1 << 26), 1 << 26).astype(np.int32)
        cv2.fillConvexPoly(img, pts, float(value), lineType=cv2.LINE_AA if antialias else cv2.LINE_8,
                           shift=SUBPIXEL_BITS)

    # --- drawing ------------------------------------------------------------------
    def _render_clean(self, view: View) -> np.ndarray:
        cam = self.camera
        # uint8: cv2's anti-aliased polygon fill only blends in 8-bit images
        img = np.zeros((cam.height_px, cam.width_px), np.uint8)
        panels = {p.name: p for p in self.panels}
        cam_T = view.camera_T
        if view.earth is not None:
            self._draw_earth(img, view.earth)
        for part in self._draw_order(view):
            if part == "bus":
                self._draw_bus(img, view, cam_T)
                if self.marker_set.kind == mk.REFLECTOR:
                    self._draw_retro(img, view, cam_T)
            elif part in panels:
                self._draw_panel(img, panels[part], view, cam_T)
        for capsule in view.capsules_S:
            self._draw_capsule(img, *capsule, view)
        if self._distort_maps is not None:
            img = cv2.remap(img, *self._distort_maps, interpolation=cv2.INTER_LINEAR)
        return img

    def _draw_capsule(self, img, p0_S, p1_S, radius_m: float, view: View) -> None:
        """An arm link: a cylinder of radius r between p0 and p1 with round ends,
        drawn as the quad of its silhouette (each end's projected radius) and two
        discs. The arm is between the camera and the target until the grasp, so
        it is drawn over the target (no depth test). Grey thermal blanket, lit by
        the sun on the side facing the camera."""
        axis = clip_capsule(p0_S, p1_S, radius_m)
        if axis is None:
            return
        p0, p1 = axis
        mid = 0.5 * (p0 + p1)
        toward_cam = -mid / np.linalg.norm(mid)
        if view.sunlit:
            sun_S = view.R_S_T @ view.sun_T
            shade = self.optics.ambient + (1.0 - self.optics.ambient) * max(0.0, float(sun_S @ toward_cam))
        else:
            shade = self.optics.ambient_eclipse
        value = ALBEDO_ARM * shade * self.scene_dn
        f = self.camera.focal_px
        u = self.camera.project(np.vstack((p0, p1)))
        rho = f * radius_m / np.array([p0[2], p1[2]])
        d = u[1] - u[0]
        n = np.linalg.norm(d)
        if n > 1e-9:
            perp = np.array([-d[1], d[0]]) / n
            quad = np.array([u[0] + rho[0] * perp, u[1] + rho[1] * perp, u[1] - rho[1] * perp, u[0] - rho[0] * perp])
            self._fill(img, quad, value)
        for c, r in zip(u, rho):
            if np.all(np.abs(c) < 1e6) and r < 1e5:
                cv2.circle(img, tuple(int(v) for v in np.round(c * _SHIFT_SCALE)), int(round(r * _SHIFT_SCALE)),
                           float(value), thickness=-1, lineType=cv2.LINE_AA, shift=SUBPIXEL_BITS)

    def _draw_earth(self, img, earth: "EarthView") -> None:
        """The Earth disc: pixels whose ray is within the angular radius of the
        Earth's centre. Uniform radiance (albedo x solar elevation at the point
        below the chaser): a disc edge (the limb) and its brightness are what
        matter to the detectors, not the clouds."""
        cos_r = np.cos(earth.angular_radius_rad)
        c = np.asarray(earth.centre_S, np.float32)
        # skip the per-pixel test when the disc is out of the field of view
        if float(c @ np.array([0.0, 0.0, 1.0])) < np.cos(earth.angular_radius_rad + self._half_diag_fov):
            return
        if earth.radiance <= 0.0:
            return
        # cos(angle to the Earth's centre) is smooth over the image: evaluated on
        # a 4x coarser grid and interpolated bilinearly, the limb lands within a
        # fraction of a pixel at 1/16 of the cost of every pixel's ray
        h, w = img.shape
        coarse = self._rays @ c
        # every full-resolution value is a convex combination of coarse ones
        # (weights 1/8 .. 7/8, exact in float32): when no coarse value reaches
        # the limb, no pixel does (the margin covers the rounding of the two
        # passes), so the full-frame resize and test would paint nothing. The
        # SC2 body camera's cone grazes the Earth in every frame but its image
        # never holds a pixel of it.
        if float(coarse.max()) < cos_r - _EARTH_SKIP_MARGIN:
            return
        cos_field = cv2.resize(coarse, (w, h), interpolation=cv2.INTER_LINEAR)
        img[cos_field > cos_r] = np.uint8(min(255.0, earth.radiance * self.scene_dn + 0.5))

    def _draw_panel(self, img, panel: mk.Face, view: View, cam_T) -> None:
        side = float(panel.n_T @ (cam_T - panel.centre_T))
        n_seen = panel.n_T if side >= 0.0 else -panel.n_T
        albedo = ALBEDO_CELLS if side >= 0.0 else ALBEDO_PANEL_BACK
        px = self._polygon_px(panel.corners_T(), view)
        if px is not None:
            self._fill(img, px, albedo * self._shade(n_seen, view) * self.scene_dn)

    def _draw_bus(self, img, view: View, cam_T) -> None:
        for face in self.faces.values():
            if face.n_T @ (cam_T - face.centre_T) <= 0.0:
                continue  # back face
            shade = self._shade(face.n_T, view) * self.scene_dn
            px = self._polygon_px(face.corners_T(), view)
            if px is None:
                continue
            self._fill(img, px, ALBEDO_BUS * shade)
            for marker in self.marker_set.aruco:
                if marker.face == face.name:
                    self._draw_aruco(img, marker, view, shade)
            for face_name, plate in self.marker_set.plates:
                if face_name == face.name:
                    self._draw_plate_and_circles(img, face, plate, view, shade)

    def _draw_aruco(self, img, marker: mk.ArucoMarker, view: View, shade_dn: float) -> None:
        quiet_S = view.to_S(marker.quiet_T)
        if np.any(quiet_S[:, 2] < Z_NEAR_M):
            return  # straddles the camera plane: too close to be imaged usefully
        dst = self.camera.project(quiet_S).astype(np.float32)
        h, w = img.shape
        x0, y0 = np.floor(dst.min(axis=0)).astype(int) - 1
        x1, y1 = np.ceil(dst.max(axis=0)).astype(int) + 2
        x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
        if x1 <= x0 or y1 <= y0:
            return
        side_px = float(np.max(np.linalg.norm(np.roll(dst, -1, axis=0) - dst, axis=1)))
        cells = mk.ARUCO_BITS + 4  # incl. quiet zone
        level = int(np.searchsorted(_MIP_CELL_PX, side_px / cells))
        tex = self.textures[marker.marker_id][min(level, len(_MIP_CELL_PX) - 1)]
        n = tex.shape[0]
        src = np.array([[-0.5, -0.5], [n - 0.5, -0.5], [n - 0.5, n - 0.5], [-0.5, n - 0.5]], np.float32)
        H = cv2.getPerspectiveTransform(src, dst - np.array([x0, y0], np.float32))
        roi = np.ascontiguousarray(img[y0:y1, x0:x1])
        tex_dn = np.clip(tex * np.float32(shade_dn) + 0.5, 0, 255).astype(np.uint8)
        cv2.warpPerspective(tex_dn, H, (x1 - x0, y1 - y0), dst=roi,
                            flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_TRANSPARENT)
        img[y0:y1, x0:x1] = roi

    def _draw_plate_and_circles(self, img, face: mk.Face, plate_T, view: View, shade_dn: float) -> None:
        px = self._polygon_px(plate_T, view)
        if px is None:
            return
        self._fill(img, px, ALBEDO_BLACK * shade_dn)
        angles = np.linspace(0.0, 2.0 * np.pi, 64, endpoint=False)
        for p in self.marker_set.points:
            ring_T = (p.centre_T + p.radius_m * (np.outer(np.cos(angles), p.u_T) + np.outer(np.sin(angles), p.v_T)))
            ring_px = self._polygon_px(ring_T, view)
            if ring_px is not None:
                self._fill(img, ring_px, ALBEDO_WHITE * shade_dn)

    def _draw_retro(self, img, view: View, cam_T, acceptance_rad: float = np.deg2rad(70.0)) -> None:
        """Laser-lit corner cubes: the reflector's aperture disc blurred by
        the PSF (~ a Gaussian) where it is in front of the camera and within
        its acceptance cone; flux ~ cos(incidence) / d^4. Drawn with the bus,
        so a nearer panel still hides them."""
        h, w = img.shape
        cos_acc = np.cos(acceptance_rad)
        f = self.camera.focal_px
        sigma = self.optics.retro_blur_px
        for p in self.marker_set.points:
            los = cam_T - p.centre_T
            dist = np.linalg.norm(los)
            if p.n_T @ los < cos_acc * dist:
                continue
            p_S = view.to_S(p.centre_T[None, :])
            if p_S[0, 2] < Z_NEAR_M:
                continue
            uv = self.camera.project(p_S)[0]
            radius_px = f * p.radius_m / p_S[0, 2]
            s = np.hypot(sigma, 0.5 * radius_px)  # disc blurred by the PSF ~ Gaussian
            d_ref = self.optics.retro_ref_range_m
            s_ref = np.hypot(sigma, 0.5 * f * p.radius_m / d_ref)
            peak = (self.optics.retro_dn * (d_ref / dist) ** 4 * (s_ref / s) ** 2
                    * float(p.n_T @ los) / dist)
            half = int(np.ceil(4.0 * s)) + 1
            cx, cy = int(round(uv[0])), int(round(uv[1]))
            xa, xb, ya, yb = max(cx - half, 0), min(cx + half + 1, w), max(cy - half, 0), min(cy + half + 1, h)
            if xb <= xa or yb <= ya:
                continue
            xs = np.arange(xa, xb, dtype=np.float32) - uv[0]
            ys = np.arange(ya, yb, dtype=np.float32) - uv[1]
            spot = np.exp(-0.5 * (ys[:, None] ** 2 + xs[None, :] ** 2) / (s * s))
            spot_dn = np.clip(peak * spot + 0.5, 0, 255).astype(np.uint8)  # saturates up close
            patch = img[ya:yb, xa:xb]
            np.maximum(patch, spot_dn, out=patch)

    def _motion_blurred(self, view: View, previous: View) -> np.ndarray:
        """Motion blur over the exposure, ``blur_subframes`` >= 2: the average of
        that many sub-frames with the pose interpolated (position linearly,
        rotation by normalised linear interpolation of the quaternion) between
        the start and the end of the exposure -- exact, and that many renders.
        ``blur_subframes`` = 1 (the cheap default): one render at mid-exposure
        convolved with a line kernel along the mean image motion of the bus
        corners in view -- exact for a translation across the view, and at the
        relative rates of the scenarios (< 0.1 px in 5 ms) the frame is left
        sharp below a quarter pixel of smear, at no cost."""
        from proxops.units.common import quaternion as quat
        q0, q1 = quat.from_dcm(previous.R_S_T), quat.from_dcm(view.R_S_T)
        if q0 @ q1 < 0.0:
            q1 = -q1

        def at(s_):
            q = quat.normalize((1.0 - s_) * q0 + s_ * q1)
            return View(quat.dcm(q), (1.0 - s_) * previous.r_T_S + s_ * view.r_T_S, view.sun_T, view.sunlit,
                        view.capsules_S, view.earth)

        n = int(self.optics.blur_subframes)
        if n >= 2:
            acc = None
            for s_ in np.linspace(0.0, 1.0, n):
                frame = self._render_clean(at(s_)).astype(np.float32)
                acc = frame if acc is None else acc + frame
            return np.clip(acc / n + 0.5, 0, 255).astype(np.uint8)
        mid = self._render_clean(at(0.5))
        d = self.smear_px(previous, view)
        length = float(np.hypot(*d))
        self.last_smear_px = length
        if length < 0.25:
            return mid
        half = int(np.ceil(0.5 * length)) + 1
        kernel = np.zeros((2 * half + 1, 2 * half + 1), np.float32)
        a = (half - 0.5 * d[0], half - 0.5 * d[1])
        b = (half + 0.5 * d[0], half + 0.5 * d[1])
        samples = max(2, int(np.ceil(4.0 * length)))
        for s_ in np.linspace(0.0, 1.0, samples):  # bilinear splat of points along the segment
            x, y = a[0] + s_ * (b[0] - a[0]), a[1] + s_ * (b[1] - a[1])
            ix, iy = int(np.floor(x)), int(np.floor(y))
            fx, fy = x - ix, y - iy
            kernel[iy, ix] += (1 - fx) * (1 - fy)
            kernel[iy, ix + 1] += fx * (1 - fy)
            kernel[iy + 1, ix] += (1 - fx) * fy
            kernel[iy + 1, ix + 1] += fx * fy
        kernel /= kernel.sum()
        return cv2.filter2D(mid, -1, kernel, borderType=cv2.BORDER_CONSTANT)

    def smear_px(self, start: View, end: View) -> np.ndarray:
        """Mean image displacement (px, [du, dv]) of the bus corners in front of
        the camera between two views."""
        corners = np.array([[sx, sy, sz] for sx in (-0.5, 0.5) for sy in (-0.5, 0.5) for sz in (-0.5, 0.5)])
        corners = corners * self.geometry.bus_size_m
        p0, p1 = start.to_S(corners), end.to_S(corners)
        ok = (p0[:, 2] > Z_NEAR_M) & (p1[:, 2] > Z_NEAR_M)
        if not ok.any():
            return np.zeros(2)
        return np.mean(self.camera.project(p1[ok]) - self.camera.project(p0[ok]), axis=0)

    # --- sensor ---------------------------------------------------------------------
    def prefetch_noise(self, t_ns: int, seed: int) -> None:
        """Start drawing the read noise of the frame at ``t_ns`` in a worker
        thread, while the other units step: render() takes it from there if
        that frame comes (README, "Worker threads and determinism")."""
        if self.optics.read_noise_dn > 0.0:
            self.read_noise.prefetch(t_ns, seed)

    def _sensor(self, img: np.ndarray, t_ns: int, seed: int) -> np.ndarray:
        if self.optics.psf_sigma_px > 0.0:
            img = cv2.GaussianBlur(img, (0, 0), self.optics.psf_sigma_px)
        if self.optics.read_noise_dn > 0.0:
            img = cv2.add(img, self.read_noise.get(t_ns, seed), dtype=cv2.CV_8U)  # saturating
        return img

    def _make_distortion_maps(self):
        """Maps for cv2.remap taking the ideal image to the distorted one: for
        each output (distorted) pixel, where it lands in the ideal image."""
        cam = self.camera
        ys, xs = np.mgrid[0:cam.height_px, 0:cam.width_px].astype(np.float32)
        pts = np.stack([xs.ravel(), ys.ravel()], axis=1)[:, None, :]
        ideal = cv2.undistortPoints(pts, cam.K, cam.dist_coeffs, P=cam.K).reshape(cam.height_px, cam.width_px, 2)
        # fixed-point maps (1/32 px): cv2.remap is about twice as fast with them
        return cv2.convertMaps(ideal[..., 0].copy(), ideal[..., 1].copy(), cv2.CV_16SC2)


AA_GROWTH_PX = 0.75  # outward edge shift of cv2.fillConvexPoly, LINE_AA (test_camera_render checks it)
LINE8_GROWTH_PX = 0.5  # same, LINE_8


def inset_convex(px: np.ndarray, d: float) -> np.ndarray | None:
    """Convex polygon (N, 2) with every edge moved inward by d pixels, or
    None when it collapses. Written out because no library offers a
    sub-pixel convex inset on numpy arrays: offset each edge line along its
    inward normal, intersect consecutive lines. (Neighbours by index arrays
    rather than np.roll: the same values, half the time on these 4-64
    vertex polygons.)"""
    p = np.asarray(px, dtype=float)
    e = np.concatenate((p[1:], p[:1])) - p
    length = np.hypot(e[:, 0], e[:, 1])
    keep = length > 1e-9
    if not keep.all():
        p, e, length = p[keep], e[keep], length[keep]
    n = len(p)
    if n < 3:
        return None
    nxt, prv = np.r_[1:n, 0], np.r_[n - 1, 0:n - 1]
    x, y = p[:, 0], p[:, 1]
    area2 = float(np.sum(x * y[nxt] - x[nxt] * y))
    if abs(area2) < 1e-12:
        return None
    sign = 1.0 if area2 > 0 else -1.0
    normal = sign * np.column_stack((-e[:, 1], e[:, 0])) / length[:, None]  # inward
    q = p + d * normal  # a point on each offset edge line
    e_prev, q_prev = e[prv], q[prv]
    # vertex i = intersection of offset line i-1 (q_prev + s e_prev) and line i (q + t e)
    denom = e_prev[:, 0] * e[:, 1] - e_prev[:, 1] * e[:, 0]
    if np.any(np.abs(denom) < 1e-12 * length * length[prv]):
        return None
    diff = q - q_prev
    s_ = (diff[:, 0] * e[:, 1] - diff[:, 1] * e[:, 0]) / denom
    out = q_prev + s_[:, None] * e_prev
    ox, oy = out[:, 0], out[:, 1]
    area2_out = float(np.sum(ox * oy[nxt] - ox[nxt] * oy))
    if area2_out * sign <= 0.0 or abs(area2_out) > abs(area2):
        return None
    # edges that flipped direction mean the inset polygon degenerated
    if np.any(np.sum((out[nxt] - out) * e, axis=1) <= 0.0):
        return None
    return out


class ReadNoise:
    """The sensor's read noise: int16 samples of N(0, sigma_dn), each rounded
    to whole DN as the ADC would, a pure function of (seed, image time).

    cv2's RNG is ~5x faster than numpy's normal for a megapixel; it is seeded
    per frame from (seed, image time), so a frame's bits depend on nothing
    else: not on how many frames came before, nor on other instances, nor on
    the thread that draws them (cv2's RNG is per thread, seeded here each
    time). ``prefetch`` draws one frame ahead in a worker thread (cv2 releases
    the GIL); ``get`` waits for it when it is that frame's, else draws in the
    caller's thread -- the same bits either way."""

    def __init__(self, shape: tuple[int, int], sigma_dn: float):
        self.shape = shape
        self.sigma_dn = float(sigma_dn)
        self._pending = None  # ((seed, t_ns), Worker) of the draw in flight

    def draw(self, t_ns: int, seed: int) -> np.ndarray:
        noise = np.empty(self.shape, np.int16)
        cv2.setRNGSeed(frame_seed(seed, t_ns))
        cv2.randn(noise, 0.0, self.sigma_dn)
        return noise

    def prefetch(self, t_ns: int, seed: int) -> None:
        self.wait()  # at most one draw in flight
        self._pending = ((seed, t_ns), Worker(self.draw, t_ns, seed))

    def join(self) -> None:
        """Let a draw in flight finish and keep it for its frame (benchmarks)."""
        if self._pending is not None:
            self._pending[1].result()

    def wait(self) -> None:
        """Let a draw in flight finish (the end of a run) and forget it."""
        self.get(-1, 0, draw=False)

    def get(self, t_ns: int, seed: int, draw: bool = True) -> np.ndarray | None:
        pending, self._pending = self._pending, None
        if pending is not None:
            key, worker = pending
            noise = worker.result()
            if key == (seed, t_ns):
                return noise
        return self.draw(t_ns, seed) if draw else None


def frame_seed(seed: int, t_ns: int) -> int:
    """31-bit (C int) RNG seed of one frame from the unit seed and the image time."""
    return int(np.random.SeedSequence([int(seed) & 0xFFFFFFFF, int(t_ns) & 0xFFFFFFFFFFFF]).generate_state(1)[0] & 0x7FFFFFFF)

"""Target geometry and fiducial marker sets seen by the camera (paper §4).

Everything here is expressed in the target body frame T (origin at the target
CoM, which is the bus centre; panels on beams along +-y_T, panel plane x-y, as
the plant builds them, units/plant/README.md). The renderer draws these features and the
vision pipeline matches detections against the *same* tables, so the camera
never has two copies of the geometry.

Marker sets (Integer parameter ``marker_set``):

1 ``sc2_aruco``   SC2: one 20 cm ArUco marker (DICT_4X4_50) at the centre of each
                  face not hosting a panel (-x, +x, -z, +z; ids 0..3) and one 5 cm
                  marker (id 4) on the -x_T face next to the grapple fixture
                  (on -x_T "up" = +y_T; just clear of the big marker when the
                  fixture is at the face centre, as in both scenarios).
2 ``sc1_retro``   SC1 body camera: ten retroreflectors on the -x_T face, nine in
                  the face plane at irregular positions (so that the convex hull
                  identifies them, see vision.py) and one on a post out of plane.
3 ``sc1_circles`` SC1 arm camera: three white circles of different radii on a
                  black square plate next to the grasping point.

Marker size convention (OpenCV): the side of the black ArUco square; a white
quiet zone of one cell surrounds it on the target.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MARKER_SETS = {1: "sc2_aruco", 2: "sc1_retro", 3: "sc1_circles"}
SC2_ARUCO, SC1_RETRO, SC1_CIRCLES = 1, 2, 3

ARUCO_DICTIONARY = "DICT_4X4_50"
ARUCO_BITS = 4  # data cells per side of DICT_4X4_*

# Bus faces by outward normal axis: index into (x, y, z) and sign.
FACE_NAMES = ("-x", "+x", "-y", "+y", "-z", "+z")
FACE_AXIS_SIGN = {"-x": (0, -1), "+x": (0, 1), "-y": (1, -1), "+y": (1, 1), "-z": (2, -1), "+z": (2, 1)}


@dataclass(frozen=True)
class Face:
    """A planar rectangle: centre, outward unit normal n, in-plane unit axes
    u (right) and v (up) with u x v = n, half extents along u and v (m)."""

    name: str
    centre_T: np.ndarray
    n_T: np.ndarray
    u_T: np.ndarray
    v_T: np.ndarray
    half_u_m: float
    half_v_m: float

    def point_T(self, a_m: float, b_m: float, height_m: float = 0.0) -> np.ndarray:
        """Point at in-plane coordinates (a, b) and height above the face."""
        return self.centre_T + a_m * self.u_T + b_m * self.v_T + height_m * self.n_T

    def corners_T(self, a_m: float = 0.0, b_m: float = 0.0, half_u=None, half_v=None,
                  height_m: float = 0.0) -> np.ndarray:
        """Four corners (4, 3) of a rectangle centred at (a, b), in the order
        top-left, top-right, bottom-right, bottom-left as seen from outside
        (the order OpenCV uses for ArUco corners)."""
        hu = self.half_u_m if half_u is None else half_u
        hv = self.half_v_m if half_v is None else half_v
        signs = ((-1, 1), (1, 1), (1, -1), (-1, -1))
        return np.array([self.point_T(a_m + su * hu, b_m + sv * hv, height_m) for su, sv in signs])


@dataclass(frozen=True)
class TargetGeometry:
    """Bus box and the two panels (the scenario's target, no default)."""

    bus_size_m: np.ndarray
    panel_size_m: np.ndarray  # along x_T, y_T; 0 = no panels
    beam_length_m: float

    def __post_init__(self):
        bus = np.asarray(self.bus_size_m, dtype=float)
        panel = np.asarray(self.panel_size_m, dtype=float)
        if bus.shape != (3,) or np.any(bus <= 0.0):
            raise ValueError(f"target bus_size_m must be 3 positive lengths, got {self.bus_size_m!r}")
        if panel.shape != (2,) or np.any(panel < 0.0) or self.beam_length_m < 0.0:
            raise ValueError(f"target panel_size_m must be 2 lengths >= 0 and beam_length_m >= 0, "
                             f"got {self.panel_size_m!r}, {self.beam_length_m!r}")
        object.__setattr__(self, "bus_size_m", bus)
        object.__setattr__(self, "panel_size_m", panel)

    def face(self, name: str) -> Face:
        axis, sign = FACE_AXIS_SIGN[name]
        n = np.zeros(3)
        n[axis] = sign
        # v ("up" on the face) is the next axis cyclically, u = v x n
        v = np.zeros(3)
        v[(axis + 1) % 3] = 1.0
        u = np.cross(v, n)
        half = 0.5 * self.bus_size_m
        return Face(name, n * half[axis], n, u, v,
                    half_u_m=float(abs(u) @ half), half_v_m=float(abs(v) @ half))

    def faces(self) -> list[Face]:
        return [self.face(name) for name in FACE_NAMES]

    def panels(self) -> list[Face]:
        """The two panels (plane x-y of T, normal +z_T; drawn from both sides)."""
        if np.any(self.panel_size_m == 0.0):
            return []
        out = []
        for side in (+1, -1):
            y = side * (0.5 * self.bus_size_m[1] + self.beam_length_m + 0.5 * self.panel_size_m[1])
            out.append(Face(f"panel{side:+d}", np.array([0.0, y, 0.0]), np.array([0.0, 0.0, 1.0]),
                            np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]),
                            half_u_m=0.5 * self.panel_size_m[0], half_v_m=0.5 * self.panel_size_m[1]))
        return out


@dataclass(frozen=True)
class ArucoMarker:
    marker_id: int
    face: str
    size_m: float
    corners_T: np.ndarray  # (4, 3): TL, TR, BR, BL of the black square
    quiet_T: np.ndarray  # (4, 3): the white quiet zone around it, same order


@dataclass(frozen=True)
class PointFeature:
    """A retroreflector or circle: centre, radius (m), the face it sits on."""

    feature_id: int
    face: str
    centre_T: np.ndarray
    radius_m: float
    n_T: np.ndarray
    u_T: np.ndarray
    v_T: np.ndarray


@dataclass(frozen=True)
class MarkerSet:
    kind: int
    aruco: tuple[ArucoMarker, ...] = ()
    points: tuple[PointFeature, ...] = ()
    plates: tuple[tuple[str, np.ndarray], ...] = ()  # (face, corners (4,3)) black plates

    @property
    def name(self) -> str:
        return MARKER_SETS[self.kind]

    def points_T(self) -> np.ndarray:
        return np.array([p.centre_T for p in self.points]).reshape(-1, 3)


def _aruco(geometry: TargetGeometry, marker_id: int, face_name: str, size_m: float,
           a_m: float = 0.0, b_m: float = 0.0) -> ArucoMarker:
    face = geometry.face(face_name)
    half = 0.5 * size_m
    cell = size_m / (ARUCO_BITS + 2)
    return ArucoMarker(marker_id, face_name, size_m,
                       face.corners_T(a_m, b_m, half, half),
                       face.corners_T(a_m, b_m, half + cell, half + cell))


def sc2_aruco(geometry: TargetGeometry, r_G_T, big_m: float = 0.20, small_m: float = 0.05,
              gap_m: float = 0.03) -> MarkerSet:
    """20 cm markers at the centre of the four faces without panels; the 5 cm
    marker on the -x_T face beside the grapple fixture's foot (gap_m from it
    along v), pushed out along v when it would overlap the big marker's quiet
    zone (as it does when the fixture sits at the face centre)."""
    markers = [_aruco(geometry, i, name, big_m) for i, name in enumerate(("-x", "+x", "-z", "+z"))]
    face = geometry.face("-x")
    g = np.asarray(r_G_T, dtype=float) - face.centre_T
    a_g, b_g = float(g @ face.u_T), float(g @ face.v_T)
    quiet = 1 + 2 / (ARUCO_BITS + 2)  # side with quiet zone / marker side
    clearance = 0.5 * (big_m + small_m) * quiet
    b_small = b_g + 0.5 * small_m * quiet + gap_m
    if abs(a_g) < clearance and abs(b_small) < clearance:
        b_small = clearance + 0.01
    markers.append(_aruco(geometry, 4, "-x", small_m, a_g, b_small))
    return MarkerSet(SC2_ARUCO, aruco=tuple(markers))


# Nine in-plane positions on the face, as fractions of the half extents: an
# irregular hexagon (hull, ccw seen from outside) and three inner points, no
# symmetry, so the hull order pins down identities (vision.RetroPipeline).
_RETRO_LAYOUT = np.array([
    [-0.80, -0.70], [0.10, -0.85], [0.85, -0.45], [0.75, 0.70], [-0.05, 0.85], [-0.70, 0.50],
    [-0.30, -0.20], [0.35, 0.05], [0.05, 0.45],
])
_RETRO_POST_AB = (0.30, -0.40)  # in-plane position of the offset reflector (fractions)


def sc1_retro(geometry: TargetGeometry, span_m: float = 0.8, post_m: float = 0.25,
              radius_m: float = 0.02) -> MarkerSet:
    """Ten retroreflectors on the -x_T face: nine coplanar within +-span/2 and
    one on a post of height post_m (out of plane), paper §4."""
    face = geometry.face("-x")
    half = 0.5 * span_m
    pts = [PointFeature(i, "-x", face.point_T(a * half, b * half), radius_m, face.n_T, face.u_T, face.v_T)
           for i, (a, b) in enumerate(_RETRO_LAYOUT)]
    pts.append(PointFeature(9, "-x", face.point_T(_RETRO_POST_AB[0] * half, _RETRO_POST_AB[1] * half, post_m),
                            radius_m, face.n_T, face.u_T, face.v_T))
    return MarkerSet(SC1_RETRO, points=tuple(pts))


def sc1_circles(geometry: TargetGeometry, r_G_T, radii_m=(0.010, 0.015, 0.020),
                spacing_m: float = 0.06) -> MarkerSet:
    """Three white circles of distinct radii (identity by size) on a black
    plate on the -x_T face, centred 0.12 m from the grasping point's foot."""
    face = geometry.face("-x")
    g = np.asarray(r_G_T, dtype=float) - face.centre_T
    a0, b0 = float(g @ face.u_T), float(g @ face.v_T) + 0.12
    offsets = ((-spacing_m, -0.5 * spacing_m), (spacing_m, -0.5 * spacing_m), (0.0, 0.6 * spacing_m))
    pts = tuple(PointFeature(i, "-x", face.point_T(a0 + da, b0 + db), r, face.n_T, face.u_T, face.v_T)
                for i, ((da, db), r) in enumerate(zip(offsets, radii_m)))
    half_plate = spacing_m + max(radii_m) + 0.02
    plate = face.corners_T(a0, b0, half_plate, half_plate)
    return MarkerSet(SC1_CIRCLES, points=pts, plates=(("-x", plate),))


def make_marker_set(kind: int, geometry: TargetGeometry, r_G_T) -> MarkerSet:
    if kind == SC2_ARUCO:
        return sc2_aruco(geometry, r_G_T)
    if kind == SC1_RETRO:
        return sc1_retro(geometry)
    if kind == SC1_CIRCLES:
        return sc1_circles(geometry, r_G_T)
    raise ValueError(f"marker_set must be one of {MARKER_SETS} (Integer), got {kind!r}")

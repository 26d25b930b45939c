"""Pictures of a run for report.html, drawn only from what run.mcap holds.

* the images of every scene ``pinhole`` view at key times (start, middle, the
  scenario's event), with the frames listed in its ``overlay`` projected into
  them through the recorded calibration: the imager's own estimates (frames
  attached to its frame) as axes, other frames (truth and other estimates) as
  labelled points;
* a 3-D snapshot of the configuration at the event, from outside;
* a GIF of the run from a chase view.

The 3-D pictures draw the recorded foxglove.SceneUpdate entities (the same ones
Foxglove shows) on the recorded /tf frames, with matplotlib; the GIF is written
with Pillow. What to show is declared by a ``[[scene]]`` entry with ``report``::

    [[scene]]
    report = "media"
    event = "guidance.grip"      # key time: the first time this is true (optional)
    look_at = ["C", "T"]          # the 3-D views centre between these frames
    view = [25.0, -60.0]          # outside view: elevation, azimuth [deg]
    chase = [30.0, -105.0]        # view of the animation [deg]
    after_event = 3.0             # s of the animation after the event
    frames = 40                   # animation frames

The master knows no spacecraft: frame names and events come from the scenario.
"""
from __future__ import annotations

import base64
import html
import io
from bisect import bisect_right
from pathlib import Path

import numpy as np

from . import foxglove as fg
from .scene import IDENTITY, FrameTree, quat_rotate



def media_spec(scene_entries):
    for e in scene_entries or []:
        if isinstance(e, dict) and "report" in e:
            return e
    return None


# -- reading the MCAP ----------------------------------------------------------
class Recording:
    """The Foxglove side of a run.mcap: /tf history, scene, images, calibrations."""

    def __init__(self, mcap_path):
        self.tf_times, self.tf = [], []       # grid times (ns), [(parent, child, r, q)]
        self.scenes = []                      # (t, SceneUpdate)
        self.images = {}                      # topic -> [(t, frame_id, bytes)]
        self.calibrations = {}                # frame_id -> (K 3x3, D, width, height)
        for topic, t, msg in fg.read_messages(mcap_path):
            name = type(msg).DESCRIPTOR.full_name
            if name == "foxglove.FrameTransforms":
                self.tf_times.append(t)
                self.tf.append([(tr.parent_frame_id, tr.child_frame_id,
                                 (tr.translation.x, tr.translation.y, tr.translation.z),
                                 (tr.rotation.w, tr.rotation.x, tr.rotation.y, tr.rotation.z))
                                for tr in msg.transforms])
            elif name == "foxglove.SceneUpdate":
                self.scenes.append((t, msg))
            elif name == "foxglove.CompressedImage":
                self.images.setdefault(topic, []).append((t, msg.frame_id, bytes(msg.data)))
            elif name == "foxglove.CameraCalibration":
                self.calibrations[msg.frame_id] = (np.reshape(msg.K, (3, 3)), np.array(msg.D),
                                                   msg.width, msg.height)

    def tree(self, t_ns) -> FrameTree:
        """Frames as of the last /tf message at or before t_ns."""
        k = max(0, bisect_right(self.tf_times, t_ns) - 1)
        tree = FrameTree()
        if self.tf:
            tree.update(self.tf[k])
        return tree

    def scene(self, t_ns):
        best = None
        for t, msg in self.scenes:
            if t <= t_ns or best is None:
                best = msg
        return best

    @property
    def end_ns(self):
        return self.tf_times[-1] if self.tf_times else 0


# -- imager frames -------------------------------------------------------------
def _project(K, D, p_S):
    import cv2

    p = np.asarray(p_S, dtype=float).reshape(-1, 3)
    if np.any(p[:, 2] <= 0.01):
        return None
    uv, _ = cv2.projectPoints(p, np.zeros(3), np.zeros(3), K, D)
    return uv.reshape(-1, 2)


def _rot(q):
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _outline(img, rec, K, D, pose_in_cam, shapes_of, t_ns, scale):
    """Edges of the box entities of frame ``shapes_of`` (markers, bus), drawn at
    ``pose_in_cam`` (r, q of that body as an estimate places it in the imager)."""
    import cv2

    scene = rec.scene(t_ns)
    if scene is None:
        return 0
    r_b, q_b = pose_in_cam
    drawn = 0
    for ent in scene.entities:
        if ent.frame_id != shapes_of:
            continue
        for cube in ent.cubes:
            half = np.array([cube.size.x, cube.size.y, cube.size.z]) / 2
            c = np.array([cube.pose.position.x, cube.pose.position.y, cube.pose.position.z])
            o = cube.pose.orientation
            q_c = np.array([o.w, o.x, o.y, o.z]) if (o.w or o.x or o.y or o.z) else np.array(IDENTITY)
            corners = [c + quat_rotate(q_c, half * np.array([sx, sy, sz]))
                       for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
            pts = [r_b + quat_rotate(q_b, p) for p in corners]
            uv = _project(K, D, pts)
            if uv is None:
                continue
            uv = np.round(uv).astype(int)
            for a, b in ((0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7),
                         (0, 4), (1, 5), (2, 6), (3, 7)):
                cv2.line(img, tuple(uv[a]), tuple(uv[b]), (0, 230, 255), scale, cv2.LINE_AA)
            drawn += 1
    return drawn


def image_frame(rec: Recording, topic, t_ns, overlay=(), overlay_delay_s=0.0, axis_m=0.1,
                outline=None):
    """(picture BGR uint8 or None, image time ns, text notes) nearest to t_ns.

    ``outline = (frame, body)``: the box entities of ``body`` drawn at ``frame``
    (e.g. a body as the imager's own fix places it)."""
    import cv2

    frames = rec.images.get(topic)
    if not frames:
        return None, None, []
    t_img, frame_id, data = min(frames, key=lambda f: abs(f[0] - t_ns))
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    calib = rec.calibrations.get(frame_id)
    notes = []
    if calib is None or not (overlay or outline):
        return img, t_img, notes
    K, D, _, _ = calib
    scale = max(1, img.shape[1] // 512)  # line widths readable after downscaling
    tree = rec.tree(t_img)
    later = rec.tree(t_img + int(round(overlay_delay_s * 1e9)))
    if outline:
        frame, body = outline
        try:
            _outline(img, rec, K, D, later.pose(frame, root=frame_id), body, t_img, scale)
        except KeyError:
            notes.append(f"{frame}: not on /tf")
    colours = [(60, 60, 255), (60, 220, 60), (255, 160, 40), (255, 60, 255), (40, 220, 255)]
    for k, name in enumerate(overlay):
        col = colours[k % len(colours)]
        own = later.edges.get(name, (None,))[0] == frame_id
        try:
            r, q = (later if own else tree).pose(name, root=frame_id)
        except KeyError:
            notes.append(f"{name}: not on /tf")
            continue
        if own:  # the imager's own estimate: its axes, as the pipeline placed them
            R = _rot(q)
            pts = [r] + [r + axis_m * R[:, j] for j in range(3)]
            uv = _project(K, D, pts)
            if uv is None:
                notes.append(f"{name}: behind the imager")
                continue
            o = tuple(int(round(c)) for c in uv[0])
            for j, axis_col in enumerate(((0, 0, 255), (0, 200, 0), (255, 80, 0))):
                cv2.line(img, o, tuple(int(round(c)) for c in uv[j + 1]), axis_col, 2 * scale,
                         cv2.LINE_AA)
            cv2.putText(img, name, (o[0] + 8 * scale, o[1] - 8 * scale), cv2.FONT_HERSHEY_SIMPLEX,
                        0.6 * scale, (255, 255, 255), scale, cv2.LINE_AA)
        else:
            uv = _project(K, D, [r])
            if uv is None:
                notes.append(f"{name}: behind the imager")
                continue
            c = tuple(int(round(v)) for v in uv[0])
            cv2.circle(img, c, 10 * scale, col, 2 * scale, cv2.LINE_AA)
            cv2.drawMarker(img, c, col, cv2.MARKER_CROSS, 14 * scale, scale, cv2.LINE_AA)
            # labels of neighbouring points alternate sides, so a truth and its
            # estimate a few pixels apart stay readable
            (tw, _), _ = cv2.getTextSize(name, cv2.FONT_HERSHEY_SIMPLEX, 0.6 * scale, scale)
            x = c[0] + 14 * scale if k % 2 == 0 else c[0] - 14 * scale - tw
            cv2.putText(img, name, (x, c[1] + (24 if k % 2 == 0 else -16) * scale),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.6 * scale, col, scale, cv2.LINE_AA)
    return img, t_img, notes


# -- 3-D pictures --------------------------------------------------------------
_CUBE_FACES = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]


def _polys(scene, tree):
    """World-frame polygons [(vertices (n,3), rgba)] and lines of the scene entities."""
    polys, lines = [], []
    for ent in scene.entities:
        try:
            r_f, q_f = tree.pose(ent.frame_id)
        except KeyError:
            continue

        def world(p, pose):
            r_p = np.array([pose.position.x, pose.position.y, pose.position.z])
            q_p = np.array([pose.orientation.w, pose.orientation.x, pose.orientation.y,
                            pose.orientation.z])
            if not np.any(q_p):
                q_p = np.array(IDENTITY)
            local = r_p + np.array([quat_rotate(q_p, v) for v in p])
            return r_f + np.array([quat_rotate(q_f, v) for v in local])

        rgba = lambda c: (c.r, c.g, c.b, c.a)
        for cube in ent.cubes:
            s = np.array([cube.size.x, cube.size.y, cube.size.z]) / 2
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * s
            w = world(corners, cube.pose)
            polys += [(w[list(f)], rgba(cube.color)) for f in _CUBE_FACES]
        for cyl in ent.cylinders:
            rad, h, n = cyl.size.x / 2, cyl.size.z, 12
            ang = np.linspace(0, 2 * np.pi, n, endpoint=False)
            ring = np.c_[rad * np.cos(ang), rad * np.sin(ang), np.zeros(n)]
            bot, top = world(ring - [0, 0, h / 2], cyl.pose), world(ring + [0, 0, h / 2], cyl.pose)
            polys += [(np.array([bot[i], bot[(i + 1) % n], top[(i + 1) % n], top[i]]), rgba(cyl.color))
                      for i in range(n)]
        for sph in ent.spheres:
            # an octahedron-ish ball: three orthogonal discs read as a sphere at report size
            rad, n = sph.size.x / 2, 10
            ang = np.linspace(0, 2 * np.pi, n, endpoint=False)
            for disc in (np.c_[np.cos(ang), np.sin(ang), 0 * ang], np.c_[np.cos(ang), 0 * ang, np.sin(ang)],
                         np.c_[0 * ang, np.cos(ang), np.sin(ang)]):
                polys.append((world(rad * disc, sph.pose), rgba(sph.color)))
        for line in ent.lines:
            pts = np.array([[p.x, p.y, p.z] for p in line.points])
            if len(pts) < 2:
                continue
            w = world(pts, line.pose)
            segs = [w[i:i + 2] for i in range(0, len(w) - 1, 2)] if line.type == 2 else [w]
            lines += [(s, rgba(line.color)) for s in segs]  # type 2: LINE_LIST
    return polys, lines


def render_3d(rec: Recording, t_ns, look_at=("C", "T"), view=(25.0, -60.0), size_px=(640, 480),
              title=None, half_width_m=None, ax=None):
    """A matplotlib figure (or draws into ``ax``) of the scene at t_ns."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    tree, scene = rec.tree(t_ns), rec.scene(t_ns)
    fig = None
    if ax is None:
        fig = plt.figure(figsize=(size_px[0] / 100, size_px[1] / 100), dpi=100)
        ax = fig.add_subplot(projection="3d")
    polys, lines = _polys(scene, tree) if scene is not None else ([], [])
    if polys:
        ax.add_collection3d(Poly3DCollection([p for p, _ in polys], facecolors=[c for _, c in polys],
                                             edgecolors=(0, 0, 0, 0.15), linewidths=0.3),
                         autolim=False)  # the limits are set below, around look_at
    if lines:
        ax.add_collection3d(Line3DCollection([seg for seg, _ in lines], colors=[c for _, c in lines],
                                             linewidths=1.2), autolim=False)
    c, spread_m = _framing(tree, look_at)
    if half_width_m is None:
        half_width_m = spread_m
    for setter, k in ((ax.set_xlim, 0), (ax.set_ylim, 1), (ax.set_zlim, 2)):
        setter(c[k] - half_width_m, c[k] + half_width_m)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=view[0], azim=view[1])
    ax.set_xlabel("x_O [m]", fontsize=7)
    ax.set_ylabel("y_O [m]", fontsize=7)
    ax.set_zlabel("z_O [m]", fontsize=7)
    ax.tick_params(labelsize=6)
    if title:
        ax.set_title(title, fontsize=9)
    return fig


def _framing(tree, look_at) -> tuple:
    """(centre, half width in m) of a view on the frames ``look_at`` (those the
    tree has): their mean, and 1.1 x their largest distance from it + 0.6 m."""
    centres = []
    for name in look_at:
        try:
            centres.append(tree.pose(name)[0])
        except KeyError:
            pass
    c = np.mean(centres, axis=0) if centres else np.zeros(3)
    return c, 1.1 * max((np.linalg.norm(p - c) for p in centres), default=1.0) + 0.6


def _png(fig) -> bytes:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()


def animation_gif(rec: Recording, t0_ns, t1_ns, n_frames=40, look_at=("C", "T"), view=(30.0, -105.0),
                  size_px=(480, 360)) -> bytes:
    """A looping GIF from t0 to t1 (chase view, fixed framing so motion shows)."""
    import matplotlib.pyplot as plt
    from PIL import Image

    frames = []
    times = np.linspace(t0_ns, t1_ns, max(2, n_frames)).astype(np.int64)
    # one framing for the whole clip: the bodies' spread at its start
    _, half = _framing(rec.tree(int(times[0])), look_at)
    for t in times:
        fig = render_3d(rec, int(t), look_at, view, size_px, title=f"t = {t / 1e9:.1f} s",
                        half_width_m=half)
        frames.append(Image.open(io.BytesIO(_png(fig))).convert("P", palette=Image.ADAPTIVE, colors=64))
        plt.close("all")
    buf = io.BytesIO()
    duration_ms = max(60, int(round(4000 / len(frames))))
    frames[0].save(buf, format="GIF", save_all=True, append_images=frames[1:], duration=duration_ms,
                   loop=0, optimize=True)
    return buf.getvalue()


# -- the report section --------------------------------------------------------
def key_times(rec: Recording, signals, spec) -> list[tuple[str, int]]:
    """[(label, t ns)]: start, mid-approach, the event (or the run's end)."""
    from .report import _first_true

    start, end = (rec.tf_times[0] if rec.tf_times else 0), rec.end_ns
    event_ns = None
    if spec.get("event"):
        try:
            at = _first_true(signals, spec["event"], "[[scene]] report event")
        except Exception:  # noqa: BLE001 - a signal missing from a shortened record
            at = None
        if at is not None:
            event_ns = int(round(at * 1e9))
    if event_ns is not None:
        return [("start", start), ("mid-approach", (start + event_ns) // 2),
                (f"{spec['event']} (t = {event_ns / 1e9:.2f} s)", event_ns)]
    return [("start", start), ("mid-run", (start + end) // 2),
            (f"end of the run (no {spec.get('event', 'event')})", end)]


def _data_uri(mime, data: bytes) -> str:
    return f"data:{mime};base64,{base64.b64encode(data).decode()}"


def _jpeg(img, width=512) -> bytes:
    import cv2

    h = int(round(img.shape[0] * width / img.shape[1]))
    small = cv2.resize(img, (width, h), interpolation=cv2.INTER_AREA)
    ok, enc = cv2.imencode(".jpg", small, [cv2.IMWRITE_JPEG_QUALITY, 88])
    return enc.tobytes()


def build(sc, out_dir: Path, signals) -> str:
    """The HTML of the report's "Scene" section (empty when the scenario declares no
    ``report`` entry in [[scene]]); also writes the pictures into out_dir/media/."""
    spec = media_spec(sc.extra.get("scene"))
    mcap = Path(out_dir) / "run.mcap"
    if spec is None or not mcap.exists():
        return ""
    rec = Recording(mcap)
    if not rec.tf_times:
        return ""
    media = Path(out_dir) / "media"
    media.mkdir(exist_ok=True)
    esc = html.escape
    look_at = tuple(spec.get("look_at", ["C", "T"]))
    times = key_times(rec, signals, spec)
    parts = ["<h2>Scene</h2>"]
    pinholes = [e for e in sc.extra.get("scene", []) if isinstance(e, dict) and "pinhole" in e]
    frame_of = {s["instance"]: s.get("frame_id", s["instance"]) for s in sc.extra.get("images", [])}
    for cam in pinholes:
        inst = cam["pinhole"]
        topic = next((s.get("topic", f"/{s['instance']}/image") for s in sc.extra.get("images", [])
                      if s["instance"] == inst), f"/{inst}/image")
        overlay = cam.get("overlay", [])
        cells = []
        for (label, t), tag in zip(times, ("start", "mid", "event")):
            img, t_img, notes = image_frame(rec, topic, t, overlay, float(cam.get("overlay_delay", 0.0)),
                                            outline=tuple(cam["outline"]) if cam.get("outline") else None)
            if img is None:
                continue
            data = _jpeg(img)
            name = f"{inst}_{tag}.jpg"
            (media / name).write_bytes(data)
            note = f"; {esc('; '.join(notes))}" if notes else ""
            cells.append(f'<figure class="cam"><img alt="{esc(inst)} at {esc(label)}" '
                         f'src="{_data_uri("image/jpeg", data)}"><figcaption>{esc(inst)} '
                         f'({esc(frame_of.get(inst, inst))}), {esc(label)}: image at '
                         f'{t_img / 1e9:.2f} s{note}</figcaption></figure>')
        if cells:
            legend = (f"Drawn over the images: {esc(', '.join(overlay))} (axes: the imager's own "
                      f"estimate, red x, green y, blue z; circles: frames projected with the recorded "
                      f"calibration)." if overlay else "")
            if cam.get("outline"):
                legend += (f" Yellow edges: the boxes of {esc(cam['outline'][1])} (markers, bus) where "
                           f"{esc(cam['outline'][0])}, the imager's own fix, puts them.")
            parts.append(f'<h3>Images of {esc(inst)}</h3><p>{legend}</p><div class="row">{"".join(cells)}</div>')
    label, t_event = times[-1]
    snap = _png(render_3d(rec, t_event, look_at, tuple(spec.get("view", [25.0, -60.0])),
                          title=f"configuration at {label}"))
    (media / "snapshot.png").write_bytes(snap)
    parts.append(f'<h3>3-D view at {esc(label)}</h3><figure><img alt="3-D snapshot" '
                 f'src="{_data_uri("image/png", snap)}"><figcaption>the scene entities of /scene on '
                 f'the recorded /tf frames (media/snapshot.png)</figcaption></figure>')
    t1 = min(rec.end_ns, t_event + int(float(spec.get("after_event", 3.0)) * 1e9))
    gif = animation_gif(rec, times[0][1], max(t1, times[0][1] + 1), int(spec.get("frames", 40)),
                        look_at, tuple(spec.get("chase", [30.0, -105.0])))
    (media / "approach.gif").write_bytes(gif)
    parts.append(f'<h3>Approach and capture</h3><figure><img class="anim" alt="animation" '
                 f'src="{_data_uri("image/gif", gif)}"><figcaption>chase view, '
                 f'{times[0][1] / 1e9:.1f} to {t1 / 1e9:.1f} s (media/approach.gif)</figcaption></figure>')
    return "\n".join(parts)


def scatter(xs, ys, runs, path: Path, xlabel, ylabel, title="", limits=(None, None)):
    """Campaign scatter of one metric against another, one point per run (coloured
    by run index), with the requirement limits as dashed lines when given."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .report import save_png

    fig, ax = plt.subplots(figsize=(5.2, 4.2))
    pts = ax.scatter(xs, ys, c=runs, cmap="viridis", s=24, edgecolors="0.2", linewidths=0.4)
    if len(xs):
        fig.colorbar(pts, ax=ax, label="run")
    x_max, y_max = limits
    if x_max is not None:
        ax.axvline(x_max, color="#b00", ls="--", lw=0.9, label=f"limit {x_max:g}")
    if y_max is not None:
        ax.axhline(y_max, color="#b00", ls=":", lw=0.9, label=f"limit {y_max:g}")
    if x_max is not None or y_max is not None:
        ax.legend(fontsize=7)
    ax.set_xlim(left=0.0)
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    return save_png(fig, path, dpi=100)


__all__ = ["build", "Recording", "render_3d", "animation_gif", "image_frame", "scatter"]

"""What each available encoder needs, per logged camera frame, to be as close to
the raw frame as JPEG quality 90 of that frame: for docs/master.md (*Recording
sizes*) and docs/foxglove.md.

    python docs/measure_log_frames.py RUN.mcap [--window 12] [--at 0,200,400]
                                               [--seed SEED] [--only x264,webp]

RUN.mcap is a run recorded with exact frames (``--set camera_cs.frame_png=true
--set camera_as.frame_png=true``). The criterion, per frame: PSNR and SSIM
(scikit-image's definition: 7 x 7 uniform window, sample covariance) against the
raw frame, both no lower than those of OpenCV's JPEG quality 90 of that frame.
For each encoder the quality setting is searched (bisection over its scale)
for the cheapest one at which every frame of the sample passes; a video codec
encodes each window as one stream (no B-frames, a keyframe every 10 frames, as
a foxglove.CompressedVideo channel would hold it) with one setting per stream.
Printed: bytes per frame at that setting (mean, max), the worst frame's margins,
and the MB that 850 frames (a full SC2 run, both cameras at 5 Hz) would take.

It also prints, per frame, the rate-distortion function of the frame at quality
90's error, R(D90), given its noise-free scene (recovered from the raw frame and
the read noise, which is a pure function of the seed and the image time: see
render.ReadNoise): computed by Blahut-Arimoto for each scene value, the sensor's
noise being rounded N(0, sigma^2) clipped at 0 and 255. No encoder that does not
know the scene can do better on average (a lower bound; it ignores SSIM).
Written by hand because no library computes a rate-distortion function of a
discrete source: the Blahut-Arimoto iteration is a few lines.
"""
from __future__ import annotations

import argparse
import io
import sys
import time
import zlib
from fractions import Fraction
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FULL_RUN_FRAMES = 850
GOP = 10


# --- the criterion ------------------------------------------------------------------
def ssim(a, b):
    """skimage.metrics.structural_similarity(a, b, data_range=255) with its defaults
    (7 x 7 uniform window, sample covariance, the mean over the window-cropped
    image), by box filters: the same number (checked to 1e-12) in a tenth of the time."""
    a, b = a.astype(np.float64), b.astype(np.float64)
    w = 7
    cov = w * w / (w * w - 1)

    def f(x):
        return cv2.blur(x, (w, w), borderType=cv2.BORDER_REFLECT)

    ux, uy = f(a), f(b)
    vx, vy = cov * (f(a * a) - ux * ux), cov * (f(b * b) - uy * uy)
    vxy = cov * (f(a * b) - ux * uy)
    c1, c2 = (0.01 * 255) ** 2, (0.03 * 255) ** 2
    s = ((2 * ux * uy + c1) * (2 * vxy + c2)) / ((ux * ux + uy * uy + c1) * (vx + vy + c2))
    p = (w - 1) // 2
    return float(s[p:-p, p:-p].mean())


def psnr(a, b):
    mse = np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2)
    return float(10 * np.log10(255.0 ** 2 / mse)) if mse > 0 else float("inf")


def imdecode(data):
    return cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)


def jpeg90(raw):
    return cv2.imencode(".jpg", raw, [cv2.IMWRITE_JPEG_QUALITY, 90])[1].tobytes()


# --- encoders: (frames, setting) -> list of encoded bytes, decode -> frames ----------
def _cv2(ext, flag, extra=()):
    def enc(frames, q):
        return [cv2.imencode(ext, f, [flag, int(q), *extra])[1].tobytes() for f in frames]

    def dec(data):  # WebP and AVIF decode to colour: their luma as a viewer shows it in gray
        return [cv2.imdecode(np.frombuffer(d, np.uint8), cv2.IMREAD_GRAYSCALE) for d in data]
    return enc, dec


def _jpeg_flat(frames, step):
    from PIL import Image

    out = []
    for f in frames:
        b = io.BytesIO()
        Image.fromarray(f).save(b, "JPEG", qtables=[[int(step)] * 64], optimize=True)
        out.append(b.getvalue())
    return out


def _video(codec, qkey, options):
    import av

    def enc(frames, q):
        h, w = frames[0].shape
        ctx = av.CodecContext.create(codec, "w")
        ctx.width, ctx.height, ctx.pix_fmt = w, h, "yuv420p"
        ctx.time_base, ctx.framerate = Fraction(1, 5), Fraction(5)
        ctx.gop_size, ctx.max_b_frames = GOP, 0
        ctx.color_range = 2  # full range: the frame's 0..255 as they are
        ctx.options = {**options, qkey: str(q)}
        packets = []
        for i, img in enumerate(frames):
            fr = av.VideoFrame(w, h, "yuv420p")
            y = fr.planes[0]
            buf = np.zeros((h, y.line_size), np.uint8)
            buf[:, :w] = img
            y.update(buf.tobytes())
            for p in fr.planes[1:]:
                p.update(bytes([128]) * p.buffer_size)
            fr.pts, fr.color_range = i, 2
            packets += [bytes(p) for p in ctx.encode(fr)]
        packets += [bytes(p) for p in ctx.encode(None)]
        assert len(packets) == len(frames), (codec, len(packets), len(frames))
        return packets

    def dec(packets):
        ctx = av.CodecContext.create({"libx264": "h264", "libx265": "hevc", "libsvtav1": "libdav1d",
                                      "libvpx-vp9": "libvpx-vp9"}.get(codec, codec), "r")
        out = []
        for data in [*packets, None]:
            for fr in ctx.decode(av.Packet(data) if data is not None else None):
                y = fr.planes[0]
                out.append(np.frombuffer(bytes(y), np.uint8).reshape(fr.height, y.line_size)[:, :fr.width])
        return out

    return enc, dec


def encoders():
    """name -> (encode, decode, settings from the smallest file to the largest)."""
    jpeg = [cv2.IMWRITE_JPEG_OPTIMIZE, 1, cv2.IMWRITE_JPEG_PROGRESSIVE, 1]
    e = {
        "jpeg (optimised, progressive)": (*_cv2(".jpg", cv2.IMWRITE_JPEG_QUALITY, jpeg), list(range(80, 91))),
        "jpeg flat table (step)": (_jpeg_flat, _cv2(".jpg", 0)[1], list(range(12, 0, -1))),
        "webp": (*_cv2(".webp", cv2.IMWRITE_WEBP_QUALITY), list(range(50, 101))),
        "avif": (*_cv2(".avif", cv2.IMWRITE_AVIF_QUALITY), list(range(50, 101))),
        "h264 (libx264)": (*_video("libx264", "qp", {
            "preset": "medium", "tune": "psnr", "aq-mode": "0",
            "x264-params": "psy-rd=0,0:ipratio=1.0"}), list(range(24, 10, -1))),
        # the step between two QPs is 12 % in quantiser: at QP 18 the deadzone
        # (without trellis) sets the rate between those of QP 18 and 17
        "h264 (libx264, QP 18, deadzone)": (*_video("libx264", "x264-params", {
            "preset": "medium", "tune": "psnr", "aq-mode": "0", "qp": "18"}), [
            f"psy-rd=0,0:ipratio=1.0:trellis=0:deadzone-inter={dz}:deadzone-intra={dz}"
            for dz in range(21, -1, -1)]),
        "h265 (libx265)": (*_video("libx265", "x265-params", {
            "preset": "medium", "tune": "psnr"}), [
            f"aq-mode=0:psy-rd=0:psy-rdoq=0:bframes=0:ipratio=1:log-level=error:qp={q}"
            for q in range(26, 10, -1)]),
        "vp9 (libvpx-vp9)": (*_video("libvpx-vp9", "crf", {
            "b": "0", "lag-in-frames": "0", "auto-alt-ref": "0", "aq-mode": "0", "tune": "psnr",
            "deadline": "good", "cpu-used": "4"}), list(range(40, 0, -2))),
        "av1 (libsvtav1)": (*_video("libsvtav1", "crf", {
            "preset": "8", "svtav1-params": "pred-struct=1:tune=1:enable-tf=0"}), list(range(50, 0, -2))),
    }
    return e


# --- the frames of a run ------------------------------------------------------------
def run_frames(mcap_path):
    """{topic: [(t_ns, frame)]} of the image channels (PNG: exact frames)."""
    from proxops.master.foxglove import read_messages

    out = {}
    for topic, t, msg in read_messages(mcap_path):
        if topic.endswith("/image"):
            img = imdecode(msg.data)
            if msg.format != "png":
                sys.exit(f"{mcap_path}: {topic} holds {msg.format} frames; record exact frames (frame_png = true)")
            out.setdefault(topic, []).append((t, img))
    return out


# --- the rate-distortion bound ------------------------------------------------------
def _source(s, sigma):
    k = np.arange(-int(8 * sigma) - 1, int(8 * sigma) + 2)
    from scipy.stats import norm

    p = norm.cdf((k + 0.5) / sigma) - norm.cdf((k - 0.5) / sigma)
    x = np.clip(s + k, 0, 255)
    vals, inv = np.unique(x, return_inverse=True)
    return vals.astype(float), np.bincount(inv, weights=p / p.sum())


def _blahut_arimoto(s, sigma, beta, iters=400):
    """(D, R bits) on the rate-distortion curve of clip(s + n) at slope parameter beta."""
    xv, p = _source(s, sigma)
    y = np.arange(max(0.0, xv.min() - 2), min(255.0, xv.max() + 2) + 1)
    d = (xv[:, None] - y[None, :]) ** 2
    a = np.exp(-beta * d)
    q = np.full(len(y), 1.0 / len(y))
    for _ in range(iters):
        c = a * q
        c /= c.sum(axis=1, keepdims=True)
        q = p @ c
    c = a * q
    c /= c.sum(axis=1, keepdims=True)
    ratio = np.where(c > 0, c / np.maximum(q, 1e-300), 1.0)
    return float((p[:, None] * c * d).sum()), float((p[:, None] * c * np.log2(ratio)).sum())


class RateBound:
    """R(D) of a frame given its scene: the scene values 0..L-1 (clipped by the
    noise at 0) each on their own, every value >= L as one unclipped class."""

    def __init__(self, sigma):
        self.L = int(np.ceil(4 * sigma))
        betas = np.logspace(-2.5, 1.5, 160)
        self.curves = [np.array([_blahut_arimoto(s, sigma, b) for b in betas])
                       for s in [*range(self.L), 128]]

    def bits(self, scene, d_target):
        f = np.bincount(np.minimum(scene.ravel(), self.L), minlength=self.L + 1) / scene.size
        dt = sum(fc * c[:, 0] for fc, c in zip(f, self.curves))
        rt = sum(fc * c[:, 1] for fc, c in zip(f, self.curves))
        o = np.argsort(dt)
        return float(np.interp(d_target, dt[o], rt[o])) * scene.size


def scene_of(raw, noise):
    """The noise-free frame: raw - noise where the sum was not clipped at 0 (black space)."""
    r = raw.astype(np.int32)
    return np.where(r > 0, r - noise, 0).clip(0, 255)


# --- search -------------------------------------------------------------------------
def evaluate(enc, dec, windows, refs, q):
    """Per frame (bytes, PSNR margin, SSIM margin) at setting q over all windows."""
    rows = []
    for frames, ref in zip(windows, refs):
        data = enc(frames, q)
        out = dec(data)
        rows += [(len(b), psnr(f, o) - r[0], ssim(f, o) - r[1]) for b, f, o, r in zip(data, frames, out, ref)]
    return rows


def cheapest(enc, dec, windows, refs, settings):
    """The first setting (bisection; passing is taken as monotone along the list)
    at which every frame passes, and its rows; None if even the last fails."""
    lo, hi, best = 0, len(settings) - 1, None
    memo = {}
    while lo <= hi:
        mid = (lo + hi) // 2
        rows = memo[mid] = evaluate(enc, dec, windows, refs, settings[mid])
        if all(p >= 0 and s >= 0 for _, p, s in rows):
            best, hi = mid, mid - 1
        else:
            lo = mid + 1
    if best is None:
        return None, memo[len(settings) - 1] if len(settings) - 1 in memo else None
    return settings[best], memo[best]


def jpeg_all(frames):
    """Quality 90 as OpenCV writes it, with optimised Huffman tables, and progressive:
    the same pixels (checked on every frame), their sizes over the whole run."""
    flags = {"plain": [], "optimised": [cv2.IMWRITE_JPEG_OPTIMIZE, 1],
             "optimised, progressive": [cv2.IMWRITE_JPEG_OPTIMIZE, 1, cv2.IMWRITE_JPEG_PROGRESSIVE, 1]}
    for topic, items in sorted(frames.items()):
        total = dict.fromkeys(flags, 0)
        for _, f in items:
            ref = None
            for name, extra in flags.items():
                data = cv2.imencode(".jpg", f, [cv2.IMWRITE_JPEG_QUALITY, 90, *extra])[1].tobytes()
                px = imdecode(data)
                assert ref is None or np.array_equal(px, ref), (topic, name)
                ref, total[name] = px, total[name] + len(data)
        print(f"{topic}: {len(items)} frames, JPEG quality 90 (the same pixels each) "
              + ", ".join(f"{n} {b / 1e6:.2f} MB" for n, b in total.items()))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("mcap")
    ap.add_argument("--window", type=int, default=12, help="frames per sample window")
    ap.add_argument("--at", default="0,200,400", help="first frame of each window")
    ap.add_argument("--seed", type=int, default=1, help="the run's scenario seed (for the read noise)")
    ap.add_argument("--sigma", type=float, default=2.0, help="the cameras' read noise [DN]")
    ap.add_argument("--only", default="", help="comma-separated encoder name prefixes")
    ap.add_argument("--jpeg-all", action="store_true",
                    help="also: JPEG quality 90 plain, optimised and progressive over every frame")
    args = ap.parse_args(argv)
    from proxops.units.camera.render import ReadNoise

    frames = run_frames(args.mcap)
    if args.jpeg_all:
        jpeg_all(frames)
    starts = [int(x) for x in args.at.split(",")]
    windows, refs, bounds = [], [], []
    rb = RateBound(args.sigma)
    q90_bytes = []
    for topic, items in sorted(frames.items()):
        inst = topic.split("/")[1]
        # master/scenario.py instance_seed: the camera's noise seed
        seed = (args.seed * 1_000_003 + zlib.crc32(inst.encode())) % (2 ** 31 - 1)
        noise = ReadNoise(items[0][1].shape, args.sigma)
        for s0 in starts:
            win = [f for _, f in items[s0:s0 + args.window]]
            if not win:
                continue
            ref = []
            for (t, f) in items[s0:s0 + args.window]:
                q90 = jpeg90(f)
                x = imdecode(q90)
                ref.append((psnr(f, x), ssim(f, x)))
                q90_bytes.append(len(q90))
                d90 = 255.0 ** 2 / 10 ** (ref[-1][0] / 10)
                bounds.append(rb.bits(scene_of(f, noise.draw(t, seed)), d90) / 8)
            windows.append(win)
            refs.append(ref)
    n = sum(len(w) for w in windows)
    scale = FULL_RUN_FRAMES / 1e6
    print(f"{n} frames ({len(windows)} windows of {args.window}) of {args.mcap}")
    print(f"  JPEG quality 90 (OpenCV, the reference): {np.mean(q90_bytes) / 1e3:.1f} kB/frame, "
          f"x{FULL_RUN_FRAMES} = {np.mean(q90_bytes) * scale:.1f} MB")
    print(f"  R(D90) given the scene (lower bound): {np.mean(bounds) / 1e3:.1f} kB/frame "
          f"(max {np.max(bounds) / 1e3:.1f}), x{FULL_RUN_FRAMES} = {np.mean(bounds) * scale:.1f} MB")
    only = [o.strip() for o in args.only.split(",") if o.strip()]
    for name, (enc, dec, settings) in encoders().items():
        if only and not any(name.startswith(o) for o in only):
            continue
        t0 = time.perf_counter()
        try:
            q, rows = cheapest(enc, dec, windows, refs, settings)
        except Exception as exc:  # noqa: BLE001 -- an encoder this machine lacks is reported, not fatal
            print(f"  {name}: not measured ({type(exc).__name__}: {exc})")
            continue
        dt = time.perf_counter() - t0
        if q is None:
            print(f"  {name}: no setting passes (at {settings[-1]!r}: worst dPSNR "
                  f"{min(r[1] for r in rows):+.2f} dB, dSSIM {min(r[2] for r in rows):+.4f}) [{dt:.0f} s]")
            continue
        b = np.array([r[0] for r in rows])
        print(f"  {name} at {q!r}: {b.mean() / 1e3:.1f} kB/frame (max {b.max() / 1e3:.1f}), "
              f"x{FULL_RUN_FRAMES} = {b.mean() * scale:.1f} MB; worst frame dPSNR "
              f"{min(r[1] for r in rows):+.2f} dB, dSSIM {min(r[2] for r in rows):+.4f} [{dt:.0f} s]", flush=True)


if __name__ == "__main__":
    main()

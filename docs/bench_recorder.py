"""Writer cost per message of the recorder, for docs/master.md (*Recording*).

    python docs/bench_recorder.py RUN.mcap [--rev GIT_REVISION]

Replays the images, /tf frames and image annotations of a recorded run through
``Recorder.image``, ``Recorder.transforms`` and (the annotations, built from
their JSON form as the image importer does) ``Recorder.message`` into a scratch
file and prints microseconds per message (median of 5 passes) and the bytes
written. With ``--rev`` the recorder
of that git revision is timed instead (e.g. the one before the Foxglove
protobuf messages), so before and after are measured on the same data and
machine. Each pass writes 100 images, 400 /tf messages and 100 annotations.
"""
from __future__ import annotations

import argparse
import importlib.util
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _recorder_module(rev):
    if rev is None:
        from proxops.master import recorder

        return recorder
    src = subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:master/recorder.py"],
                         capture_output=True, text=True, check=True).stdout
    tmp = Path(tempfile.mkdtemp()) / "recorder_rev.py"
    tmp.write_text(src)
    # the old module imports its siblings relatively: load it inside proxops.master
    spec = importlib.util.spec_from_file_location("proxops.master._recorder_rev", tmp)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def _inputs(mcap_path, n_images=100, n_tf=400):
    from google.protobuf.json_format import MessageToDict

    from proxops.master import foxglove as fg

    images, tfs, notes = [], [], []
    for topic, t, msg in fg.read_messages(mcap_path):
        name = type(msg).DESCRIPTOR.full_name
        if name == "foxglove.ImageAnnotations" and len(notes) < n_images:
            doc = MessageToDict(msg, preserving_proto_field_name=True,
                                always_print_fields_with_no_presence=True)
            notes.append((topic, t, {k: doc.get(k, []) for k in ("circles", "points", "texts")}))
        elif name == "foxglove.CompressedImage" and len(images) < n_images:
            images.append((topic, t, bytes(msg.data), msg.format, msg.frame_id))
        elif name == "foxglove.FrameTransforms" and len(tfs) < n_tf:
            tfs.append((t, [(tr.parent_frame_id, tr.child_frame_id,
                             (tr.translation.x, tr.translation.y, tr.translation.z),
                             (tr.rotation.w, tr.rotation.x, tr.rotation.y, tr.rotation.z))
                            for tr in msg.transforms]))
    return images, tfs, notes


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mcap")
    ap.add_argument("--rev", default=None)
    args = ap.parse_args()
    mod = _recorder_module(args.rev)
    from proxops.master import foxglove as fg

    images, tfs, notes = _inputs(args.mcap)
    res = {"image": [], "tf": [], "annotations": []}
    sizes = {}
    for _ in range(5):
        # each kind into its own file, closing included: a recorder that queues
        # messages (to write them in log-time order) pays at flush and close
        for kind, items in (("image", images), ("tf", tfs), ("annotations", notes)):
            if not items:
                continue
            with tempfile.TemporaryDirectory() as d:
                rec = mod.Recorder(d)
                t0 = time.perf_counter()
                if kind == "image":
                    for topic, t, data, fmt, frame in items:
                        rec.image(topic, t, data, fmt, frame)
                elif kind == "annotations":
                    for topic, t, doc in items:
                        rec.message(topic, t, fg.image_annotations(t, doc))
                else:
                    for t, frames in items:
                        rec.transforms(t, frames)
                rec.close()
                res[kind].append((time.perf_counter() - t0) / len(items) * 1e6)
                sizes[kind] = (Path(d) / "run.mcap").stat().st_size
    n_frames = len(tfs[0][1]) if tfs else 0
    print(f"recorder {'of ' + args.rev if args.rev else '(this tree)'}: "
          f"image {statistics.median(res['image']):.0f} us/message ({len(images)} images), "
          f"/tf {statistics.median(res['tf']):.1f} us/message ({n_frames} frames each), "
          f"files {sizes['image'] / 1e6:.2f} MB (images), {sizes['tf'] / 1e3:.0f} kB (/tf)"
          + (f"; annotations {statistics.median(res['annotations']):.0f} us/message, "
             f"{sizes['annotations'] / 1e3:.0f} kB" if notes else ""))


if __name__ == "__main__":
    main()

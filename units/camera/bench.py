"""Camera benchmark: per-frame time (render, detect, PnP) and pose-error
statistics versus range for every marker set; table on stdout, PNG plot, and
the fitted error model that camera_ideal uses (``--fit``), and one annotated
sample frame per case (camera_views.png).

    proxops bench camera [--frames 25] [--out bench_out] [--fit] [--threads 1]

The four cameras are the paper scenarios' instances (CAMERAS): their spacecraft
data and lens as the scenario files give them, every other setting at the
unit's default.

Without a prior every frame is an acquisition from scratch; "track" and the
circles case get a prediction 3 deg / 1 cm off (what the navigation or the
unit's own last fix supplies in a run).

Range d: distance from the camera to the feature's face plane when looking
straight at it; the camera sits on a sphere about the target (body cameras)
or about the grasping point (arm cameras), with view angles as the scenario
allows (SC2 tumbles about y_T: +-60 deg; SC1 is held: +-8 deg), pointing
jitter and the seeded sensor noise. Errors are measured - truth, position in
S (x, y lateral, z along the boresight) and attitude as the rotation vector of
q_S_F_meas (x) q_S_F_true^-1, in S. ``e/sig`` is the RMS of the errors divided
by the unit's own predicted sigmas (sigma_r_F_S, sigma_att_S): 1 means honest,
below 1 cautious. Timing: median per frame on one core (render; detection;
identification + PnP + refinement), and the worst total.
"""
from __future__ import annotations

import argparse
import os
import time
from dataclasses import dataclass

import numpy as np

from proxops.units.common import quaternion as quat

from proxops.units.common.scenario_data import composer, instance_parameters, unit_parameters

from . import testing
from .model import CameraModel, log_jpeg
from .slave import instance_config, spacecraft_config
from .vision import Prior

DEG = np.pi / 180.0
# the benchmark's cameras: (scenario, instance)
CAMERAS = {"sc2_body": ("sc2-leo", "camera_cs"), "sc2_arm": ("sc2-leo", "camera_as"),
           "sc1_body": ("sc1-geo", "camera_cs"), "sc1_arm": ("sc1-geo", "camera_as")}


@dataclass(frozen=True)
class Case:
    name: str
    camera: str  # a key of CAMERAS
    ranges_m: tuple[float, ...]
    view_deg: float  # half-range of the view angle about y_T
    about: str  # "target" (body cameras) or "feature" (arm cameras)
    use_prior: bool = False


CASES = (
    Case("sc2_aruco body", "sc2_body", (1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0), 60.0, "target"),
    # tracking: a navigation prediction (3 deg, 1 cm off) seeds the frame, as
    # the unit's own last fix does in a run; it resolves mirror ambiguities
    Case("sc2_aruco track", "sc2_body", (1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0), 60.0, "target", use_prior=True),
    Case("sc1_retro body", "sc1_body", (1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0), 8.0, "target"),
    Case("sc2_aruco arm", "sc2_arm", (0.3, 0.4, 0.6, 0.8, 1.0), 20.0, "feature"),
    Case("sc1_circles arm", "sc1_arm", (0.3, 0.4, 0.5, 0.6, 0.8), 8.0, "feature", use_prior=True),
)


def _camera_placement(model: CameraModel, case: Case, d: float, rng):
    """Camera position and look-at point in T for one random frame."""
    face_x = -0.5 * model.cfg.geometry.bus_size_m[0]
    phi = rng.uniform(-case.view_deg, case.view_deg) * DEG
    R = quat.dcm(quat.from_axis_angle([0, 1, 0], phi))
    if case.about == "target":
        centre = np.zeros(3)
        radius = d - face_x
    else:
        centre = model.marker_set.points_T().mean(axis=0) if model.marker_set.points else model.cfg.r_G_T.copy()
        centre[0] = face_x
        radius = d
    camera_T = centre + R @ np.array([-radius, 0.0, 0.0]) + rng.uniform(-0.05, 0.05, 3) * d
    look_T = centre + rng.uniform(-0.03, 0.03, 3) * d
    return camera_T, look_T


def scenario_cameras(compose) -> dict:
    """Instance parameters of every camera of CAMERAS, through the master's compose."""
    composed = {}
    for scenario, _ in CAMERAS.values():
        if scenario not in composed:
            composed[scenario] = composer(compose, scenario)(scenario)
    return {name: instance_parameters(composed[sc], inst) for name, (sc, inst) in CAMERAS.items()}


def run_case(case: Case, cameras: dict, n_frames: int, seed: int = 0) -> list[dict]:
    model = CameraModel(spacecraft_config(cameras[case.camera], seed=seed))
    rng = np.random.default_rng(seed)
    rows = []
    for d in case.ranges_m:
        errs_r, errs_q, t_render, t_detect, t_pnp, n_valid, normalised = [], [], [], [], [], 0, []
        ranges_F = []
        for k in range(n_frames):
            camera_T, look_T = _camera_placement(model, case, d, rng)
            q_O_T = quat.from_rotvec(rng.uniform(-1.0, 1.0, 3) * DEG)
            poses = testing.poses_for(model, camera_T, look_T, q_O_T)
            prior = None
            if case.use_prior:  # a navigation prediction 3 deg / 1 cm off
                r_true, q_true = model.true_feature_pose(poses)
                q_p = quat.mul(quat.from_rotvec(rng.normal(size=3) * 3 * DEG / np.sqrt(3)), q_true)
                prior = Prior(quat.dcm(q_p), r_true + rng.normal(size=3) * 0.01 / np.sqrt(3))
            model.reset()
            _, m = model.capture(0.2 * k, poses, prior)
            t_render.append(model.render_time_s)
            t_detect.append(model.pipeline.timing_s[0])
            t_pnp.append(model.pipeline.timing_s[1])
            if not m.valid:
                continue
            n_valid += 1
            r_true, q_true = model.true_feature_pose(poses)
            ranges_F.append(float(np.linalg.norm(r_true)))
            errs_r.append(m.r_F_S - r_true)
            errs_q.append(quat.to_rotvec(quat.mul(quat.from_dcm(m.R_S_F), quat.conj(q_true))))
            normalised.append(np.concatenate((errs_r[-1] / m.sigma_pos_S, errs_q[-1] / m.sigma_att_S)))
        er, eq = np.array(errs_r).reshape(-1, 3), np.array(errs_q).reshape(-1, 3)
        rows.append(dict(
            case=case.name, range_m=d, valid=n_valid / n_frames,
            range_F_m=float(np.mean(ranges_F)) if ranges_F else np.nan,  # mean |r_F_S|
            rms_pos_S=np.sqrt(np.mean(er**2, axis=0)) if len(er) else np.full(3, np.nan),
            p95_pos=float(np.percentile(np.linalg.norm(er, axis=1), 95)) if len(er) else np.nan,
            rms_att_S=np.sqrt(np.mean(eq**2, axis=0)) if len(eq) else np.full(3, np.nan),
            p95_att=float(np.percentile(np.linalg.norm(eq, axis=1), 95)) if len(eq) else np.nan,
            t_render=float(np.median(t_render)), t_detect=float(np.median(t_detect)),
            t_pnp=float(np.median(t_pnp)),
            t_total_max=float(np.max(np.array(t_render) + np.array(t_detect) + np.array(t_pnp))),
            # RMS of error / predicted sigma over all axes: 1 = honest sigmas, < 1 = cautious
            consistency=float(np.sqrt(np.mean(np.square(normalised)))) if normalised else np.nan))
    return rows


SUN_CASES = (  # (case name, camera, range d [m], view half-angle [deg], about, prior)
    ("sc2_aruco body", "sc2_body", 1.35, 20.0, "target", True),
    ("sc2_aruco arm", "sc2_arm", 0.4, 10.0, "feature", True),
    ("sc1_retro body", "sc1_body", 2.5, 8.0, "target", False),
    ("sc1_circles arm", "sc1_arm", 0.5, 8.0, "feature", True),
)


def sun_sweep(cameras: dict, angles_deg=(0, 30, 60, 75, 85, 95, 120, 150, 180), n_frames: int = 20, seed: int = 0,
              ambients=(0.12, 0.01)) -> list[dict]:
    """Detection rate and pose error versus the sun angle: the angle between the
    direction to the sun and the outward normal of the marked face (-x_T): 0 =
    sun behind the camera, face fully lit; 90 = grazing; > 90 = the face in its
    own shadow, lit only by the ambient earthshine. The sun turns in the x-z
    plane of T. Camera placement as the range cases (prior: 3 deg / 1 cm).
    Two ambient levels: 0.12 of full sun (the unit's default, LEO earthshine
    on a face looking along the horizon) and 0.01 (GEO: the Earth subtends
    17 deg, earthshine ~ albedo (R_E / r)^2 ~ 0.007)."""
    from dataclasses import replace
    rows = []
    for name, camera, d, view_deg, about, use_prior in SUN_CASES:
        case = Case(name, camera, (d,), view_deg, about, use_prior)
        for amb, a in ((amb, a) for amb in ambients for a in angles_deg):
            th = np.deg2rad(a)
            base = spacecraft_config(cameras[camera], seed=seed)
            sun_T = np.array([-np.cos(th), 0.0, -np.sin(th)])
            model = CameraModel(replace(base, optics=replace(base.optics, sun_dir_O=sun_T, ambient=amb)))
            rng = np.random.default_rng(seed)
            er, eq, ok = [], [], 0
            for k in range(n_frames):
                camera_T, look_T = _camera_placement(model, case, d, rng)
                poses = testing.poses_for(model, camera_T, look_T)  # O = T: sun_dir_O is in T
                prior = None
                if use_prior:
                    r_true, q_true = model.true_feature_pose(poses)
                    q_p = quat.mul(quat.from_rotvec(rng.normal(size=3) * 3 * DEG / np.sqrt(3)), q_true)
                    prior = Prior(quat.dcm(q_p), r_true + rng.normal(size=3) * 0.01 / np.sqrt(3))
                model.reset()
                _, m = model.capture(0.2 * k, poses, prior)
                if not m.valid:
                    continue
                ok += 1
                dr, dphi = testing.pose_error_S(model, poses, m)
                er.append(dr)
                eq.append(dphi)
            er, eq = np.array(er).reshape(-1, 3), np.array(eq).reshape(-1, 3)
            rows.append(dict(case=name, sun_deg=a, ambient=amb, valid=ok / n_frames,
                             rms_pos=float(np.sqrt(np.mean(np.sum(er ** 2, axis=1)))) if ok else np.nan,
                             rms_att=float(np.sqrt(np.mean(np.sum(eq ** 2, axis=1)))) if ok else np.nan))
    return rows


def print_sun_table(rows: list[dict]) -> None:
    print("| case | ambient | sun angle [deg] | valid | RMS abs(dr) [mm] | RMS abs(dphi) [deg] |")
    print("| --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print(f"| {r['case']} | {r['ambient']:g} | {r['sun_deg']:.0f} | {r['valid']:.0%} | {r['rms_pos'] * 1e3:.2f} | "
              f"{np.degrees(r['rms_att']):.3f} |")


def print_table(rows: list[dict]) -> None:
    head = (f"{'case':16s} {'d[m]':>5s} {'valid':>5s} {'rms pos x/y/z [mm]':>22s} {'p95|r|[mm]':>10s} "
            f"{'rms att x/y/z [deg]':>21s} {'p95 att':>8s} {'e/sig':>5s} {'render':>7s} {'detect':>7s} {'pnp':>6s} "
            f"{'max tot':>7s}")
    print(head)
    print("-" * len(head))
    for r in rows:
        pos = "/".join(f"{v * 1e3:6.2f}" for v in r["rms_pos_S"])
        att = "/".join(f"{v / DEG:5.2f}" for v in r["rms_att_S"])
        print(f"{r['case']:16s} {r['range_m']:5.2f} {r['valid']:5.0%} {pos:>22s} {r['p95_pos'] * 1e3:10.2f} "
              f"{att:>21s} {r['p95_att'] / DEG:8.2f} {r['consistency']:5.2f} {r['t_render'] * 1e3:6.1f}ms {r['t_detect'] * 1e3:6.1f}ms "
              f"{r['t_pnp'] * 1e3:5.1f}ms {r['t_total_max'] * 1e3:6.1f}ms")


def fit_error_model(rows: list[dict]) -> dict:
    """sigma_i(d) = sigma_i(1 m) * d**k_i per axis with d = |r_F_S| (the
    range camera_ideal sees), least squares in log-log."""
    out = {}
    for name in dict.fromkeys(r["case"] for r in rows):
        sel = [r for r in rows if r["case"] == name and r["valid"] > 0.5 and np.all(np.isfinite(r["rms_pos_S"]))]
        if len(sel) < 2:
            continue
        logd = np.log([r["range_F_m"] for r in sel])
        fit = {}
        for key in ("rms_pos_S", "rms_att_S"):
            y = np.log(np.array([r[key] for r in sel]))
            A = np.column_stack((np.ones_like(logd), logd))
            coef = np.linalg.lstsq(A, y, rcond=None)[0]
            fit[key] = (np.exp(coef[0]), coef[1])
        out[name] = fit
    return out


def plot(rows: list[dict], path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for name in dict.fromkeys(r["case"] for r in rows):
        sel = [r for r in rows if r["case"] == name]
        d = [r["range_m"] for r in sel]
        axes[0].semilogy(d, [np.linalg.norm(r["rms_pos_S"]) * 1e3 for r in sel], "o-", label=name)
        axes[1].semilogy(d, [np.linalg.norm(r["rms_att_S"]) / DEG for r in sel], "o-", label=name)
        axes[2].plot(d, [(r["t_render"] + r["t_detect"] + r["t_pnp"]) * 1e3 for r in sel], "o-", label=name)
    axes[0].set(xlabel="range d [m]", ylabel="RMS position error [mm]", title="position error |rms(dr_S)|")
    axes[1].set(xlabel="range d [m]", ylabel="RMS attitude error [deg]", title="attitude error |rms(dphi_S)|")
    axes[2].set(xlabel="range d [m]", ylabel="median time [ms]", title="render + detect + PnP per 1024x1024 frame")
    axes[2].axhline(20.0, color="k", ls="--", lw=0.8)
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def sample_views(path: str, cameras: dict, seed: int = 0) -> None:
    """One annotated frame per case at its second range (debug overlay:
    used image points and the measured axes of F), tiled into one PNG."""
    import cv2
    from .vision import draw_overlay
    tiles = []
    for case in CASES:
        if case.name.endswith("track"):
            continue
        model = CameraModel(spacecraft_config(cameras[case.camera], seed=seed))
        rng = np.random.default_rng(seed)
        camera_T, look_T = _camera_placement(model, case, case.ranges_m[1], rng)
        _, m = model.capture(0.0, testing.poses_for(model, camera_T, look_T))
        tile = draw_overlay(model.last_image, model.cfg.camera, m, axis_len_m=0.1 if "arm" in case.name else 0.3)
        cv2.putText(tile, f"{case.name}, d = {case.ranges_m[1]} m", (10, tile.shape[0] - 20),
                    cv2.FONT_HERSHEY_SIMPLEX, 1.0, (255, 255, 255), 2, cv2.LINE_AA)
        tiles.append(cv2.resize(tile, (512, 512), interpolation=cv2.INTER_AREA))
    while len(tiles) % 2:
        tiles.append(np.zeros_like(tiles[0]))
    rows = [np.hstack(tiles[i:i + 2]) for i in range(0, len(tiles), 2)]
    cv2.imwrite(path, np.vstack(rows))


FRAME_STAGES = ("render", "detect", "solve", "noise", "jpeg")


def frame_costs(compose, n_frames: int = 20, seed: int = 0) -> dict:
    """Per-frame cost (ms, median) of each stage of the four scenario cameras
    with every setting their instance has in the scenario (realism, lens,
    frames for the log), at the scenario's start geometry (chaser, target and
    arm as the plant starts them), the chaser jittered by 1 cm / 0.2 deg per
    frame, frames 0.2 s apart (the motion blur's previous view). "render" is
    the critical path's drawing (view, rasteriser, blur, distortion, adding
    the noise); "detect" and "solve" the pipeline (features; identification
    + PnP); "noise" (drawn one frame ahead) and "jpeg" (the frame for the
    log, encoded while the pipeline runs) are the two worker-thread pieces,
    timed alone here."""
    from proxops.units.common import arm_model
    from .geometry import Poses
    composed = {}
    out = {}
    rng = np.random.default_rng(seed)
    for name, (scenario, inst) in CAMERAS.items():
        if scenario not in composed:
            composed[scenario] = composer(compose, scenario)(scenario)
        plant = unit_parameters(composed[scenario], "plant")
        model = CameraModel(instance_config(instance_parameters(composed[scenario], inst), seed=seed,
                                            save_frames=False))  # JPEG timed alone below
        ee = name.endswith("_arm")  # the arm cameras ride on E
        arm = arm_model.Arm.kinematic(np.asarray(plant["l_arm"], float), np.asarray(plant["r_A0_C"], float),
                                      np.asarray(plant["q_C_A0"], float), float(plant["r_link"]))
        q_arm = np.asarray(plant["q0"], float)
        times = {k: [] for k in FRAME_STAGES}
        for k in range(n_frames + 1):
            r_C_O = np.asarray(plant["r_C_O0"], float) + rng.normal(0.0, 0.01, 3)
            q_O_C = quat.mul(np.asarray(plant["q_O_C0"], float), quat.from_rotvec(rng.normal(0.0, 0.2 * DEG, 3)))
            r_B_O, q_O_B = arm_model.end_effector_O(arm, r_C_O, q_O_C, q_arm) if ee else (r_C_O, q_O_C)
            p = Poses(r_B_O, q_O_B, np.asarray(plant["r_T_O0"], float), np.asarray(plant["q_O_T0"], float), q_arm)
            t_s = 0.2 * k
            c0 = time.perf_counter()
            model.prefetch(t_s)  # as the step before does in a run
            model.renderer.read_noise.join()
            c1 = time.perf_counter()
            image, _ = model.capture(t_s, p)
            c2 = time.perf_counter()
            log_jpeg(image, model.cfg.optics.read_noise_dn)  # the frame for the log, as _save encodes it
            c3 = time.perf_counter()
            if k == 0:
                continue  # the first frame has no previous view (no blur) and warms caches
            detect, solve = model.pipeline.timing_s
            times["render"].append(c2 - c1 - detect - solve)
            times["detect"].append(detect)
            times["solve"].append(solve)
            times["noise"].append(c1 - c0)
            times["jpeg"].append(c3 - c2)
        out[name] = {k: 1e3 * float(np.median(v)) for k, v in times.items()}
    return out


def print_frame_costs(costs: dict) -> None:
    print("| camera | " + " | ".join(FRAME_STAGES) + " | critical path |")
    print("| --- " * (len(FRAME_STAGES) + 2) + "|")
    for name, c in costs.items():
        path = c["render"] + c["detect"] + c["solve"]
        print(f"| {name} | " + " | ".join(f"{c[k]:.2f}" for k in FRAME_STAGES) + f" | {path:.2f} |")


def main(argv=None, compose=None) -> int:
    ap = argparse.ArgumentParser(prog="proxops bench camera", description=__doc__.split("\n")[0])
    ap.add_argument("--frames", type=int, default=25, help="frames per range (default 25)")
    ap.add_argument("--out", default="bench_out", help="folder for camera_bench.png")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--fit", action="store_true", help="print the camera_ideal error model fitted to the results")
    ap.add_argument("--threads", type=int, default=1, help="OpenCV threads (default 1: the one-core figure)")
    ap.add_argument("--frame-costs", action="store_true",
                    help="per-frame cost of each stage (ms, median) of the four scenario cameras as the scenarios set them")
    ap.add_argument("--sun-sweep", action="store_true",
                    help="detection rate and pose error versus the sun angle (markdown table) instead of the range cases")
    args = ap.parse_args(argv)
    import cv2
    cv2.setNumThreads(args.threads)
    cameras = scenario_cameras(compose)
    t0 = time.perf_counter()
    if args.frame_costs:
        print_frame_costs(frame_costs(compose, n_frames=args.frames, seed=args.seed))
        print(f"\n({time.perf_counter() - t0:.1f} s, {args.threads} OpenCV thread(s))")
        return 0
    if args.sun_sweep:
        print_sun_table(sun_sweep(cameras, n_frames=args.frames, seed=args.seed))
        print(f"\n({time.perf_counter() - t0:.1f} s)")
        return 0
    rows = [r for case in CASES for r in run_case(case, cameras, args.frames, args.seed)]
    print_table(rows)
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "camera_bench.png")
    plot(rows, path)
    views = os.path.join(args.out, "camera_views.png")
    sample_views(views, cameras, args.seed)
    print(f"\nplot: {path}, sample frames: {views}   ({time.perf_counter() - t0:.1f} s)")
    if args.fit:
        print("\nerror model sigma(d) = sigma(1 m) * d**k  (per S axis; position m, attitude rad)")
        for name, fit in fit_error_model(rows).items():
            for key, (a, k) in fit.items():
                print(f"  {name:16s} {key}: sigma_1m = {np.array2string(a, precision=6)}  k = {np.array2string(k, precision=2)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

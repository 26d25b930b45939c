"""Writes docs/foxglove-layout.json, the Foxglove layout for proxops runs.

    python docs/make_foxglove_layout.py        # rewrites docs/foxglove-layout.json

The layout (see docs/foxglove.md): a 3-D panel in the orbit frame O with the scene,
the two camera images with their calibrations and annotations, a plot of the Fig. 20-style errors
and a state-transition panel of the mission phase. The errors are computed in
Foxglove by a User Script (TypeScript, stored in the layout) from the recorded
per-instance channels (the truth from /plant, the references from /guidance),
with the same definitions as the scenario's [[plots]]: eps = X_real - X_guid
(paper §6.1). ``SCRIPT_FIELDS`` lists every channel field
the script reads; tests/foxglove checks them against a run and runs the script.
"""
from __future__ import annotations

import json
from pathlib import Path

OUT = Path(__file__).resolve().parent / "foxglove-layout.json"
ERRORS_TOPIC = "/studio_script/proxops_errors"

# (topic, field) the user script reads
SCRIPT_FIELDS = [
    ("/plant", "t"), ("/plant", "r_C_O"), ("/plant", "q_O_C"), ("/plant", "r_E_O"), ("/plant", "q_O_E"),
    ("/plant", "r_G_O"), ("/plant", "q"),
    ("/guidance", "t"), ("/guidance", "r_C_O_ref"), ("/guidance", "q_O_C_ref"),
    ("/guidance", "r_E_O_ref"), ("/guidance", "q_O_E_ref"), ("/guidance", "q_ref"), ("/guidance", "phase"),
    ("/nav", "t"), ("/nav", "r_G_O_est"),
]

# output field -> (label, the scenario expression it equals, for the test)
ERRORS = {
    "chaser_pos_err_m": ("chaser position error [m] (Fig. 20a)", "norm(plant.r_C_O - guidance.r_C_O_ref)"),
    "chaser_att_err_deg": ("chaser attitude error [deg] (Fig. 20b)", "qangle_deg(plant.q_O_C, guidance.q_O_C_ref)"),
    "ee_pos_err_m": ("EE position error [m] (Fig. 20c)", "norm(plant.r_E_O - guidance.r_E_O_ref)"),
    "ee_att_err_deg": ("EE attitude error [deg] (Fig. 20d)", "qangle_deg(plant.q_O_E, guidance.q_O_E_ref)"),
    "ee_to_grasp_point_m": ("EE to grasp point [m]", "norm(plant.r_E_O - plant.r_G_O)"),
    "grasp_point_est_err_m": ("grasp point estimate error [m]", "norm(plant.r_G_O - nav.r_G_O_est)"),
    "joint_err_max_rad": ("joint error, max over joints [rad] (Fig. 22)", "maxabs(plant.q - guidance.q_ref)"),
}

SCRIPT = """\
// Fig. 20-style errors of a proxops run (eps = X_real - X_guid, paper section 6.1),
// from the recorded per-instance channels; the same definitions as the
// scenario's [[plots]]. Written by docs/make_foxglove_layout.py.
import { Input } from "./types";

export const inputs = ["/plant", "/nav", "/guidance"];
export const output = "%(topic)s";

type Output = {
%(fields)s
};

type Vec = number[];
let plant: any = undefined;
let nav: any = undefined;

function norm(a: Vec, b: Vec): number {
  let s = 0;
  for (let i = 0; i < a.length; i++) s += (a[i] - b[i]) * (a[i] - b[i]);
  return Math.sqrt(s);
}

// rotation angle between two scalar-first quaternions [deg]
function qangleDeg(a: Vec, b: Vec): number {
  const dot = Math.abs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]);
  const n = Math.hypot(a[0], a[1], a[2], a[3]) * Math.hypot(b[0], b[1], b[2], b[3]);
  return (2 * Math.acos(Math.min(1, Math.max(0, dot / n))) * 180) / Math.PI;
}

function maxabs(a: Vec, b: Vec): number {
  let m = 0;
  for (let i = 0; i < a.length; i++) m = Math.max(m, Math.abs(a[i] - b[i]));
  return m;
}

// the guidance (the references) is recorded after the plant and the navigation
// at each time, so its message completes a set of samples of one instant
export default function script(
  event: Input<"/plant"> | Input<"/nav"> | Input<"/guidance">,
): Output | undefined {
  const m: any = event.message;
  if (event.topic === "/plant") { plant = m; return undefined; }
  if (event.topic === "/nav") { nav = m; return undefined; }
  if (plant === undefined || nav === undefined || plant.t !== m.t || nav.t !== m.t) return undefined;
  return {
    t: m.t,
    chaser_pos_err_m: norm(plant.r_C_O, m.r_C_O_ref),
    chaser_att_err_deg: qangleDeg(plant.q_O_C, m.q_O_C_ref),
    ee_pos_err_m: norm(plant.r_E_O, m.r_E_O_ref),
    ee_att_err_deg: qangleDeg(plant.q_O_E, m.q_O_E_ref),
    ee_to_grasp_point_m: norm(plant.r_E_O, plant.r_G_O),
    grasp_point_est_err_m: norm(plant.r_G_O, nav.r_G_O_est),
    joint_err_max_rad: maxabs(plant.q, m.q_ref),
    phase: m.phase,
  };
}
"""


def _image_panel(topic, calibration, annotations):
    return {
        "cameraState": {"distance": 4, "perspective": True, "phi": 60, "target": [0, 0, 0],
                        "targetOffset": [0, 0, 0], "targetOrientation": [0, 0, 0, 1],
                        "thetaOffset": 45, "fovy": 45, "near": 0.01, "far": 5000},
        "followMode": "follow-pose", "scene": {}, "transforms": {},
        # the scene drawn into the image through the calibration: frusta hidden
        "topics": {"/scene": {"visible": True}},
        "layers": {}, "publish": {"type": "point", "poseTopic": "/move_base_simple/goal",
                                  "pointTopic": "/clicked_point", "poseEstimateTopic": "/initialpose",
                                  "poseEstimateXDeviation": 0.5, "poseEstimateYDeviation": 0.5,
                                  "poseEstimateThetaDeviation": 0.26179939},
        # the camera's detections and its fix's reprojected markers drawn over the image
        "imageMode": {"imageTopic": topic, "calibrationTopic": calibration,
                      "annotations": {annotations: {"visible": True}}},
    }


def layout() -> dict:
    fields = "\n".join(["  t: number;"] + [f"  {k}: number;" for k in ERRORS] + ["  phase: number;"])
    script = SCRIPT % {"topic": ERRORS_TOPIC, "fields": fields}
    plot_paths = [{"value": f"{ERRORS_TOPIC}.{k}", "enabled": True, "timestampMethod": "receiveTime",
                   "label": label} for k, (label, _) in ERRORS.items()]
    config = {
        "3D!proxops_scene": {
            "cameraState": {"distance": 7.0, "perspective": True, "phi": 55, "thetaOffset": 150,
                            "target": [0, 0, 0], "targetOffset": [-1.2, 0, 0],
                            "targetOrientation": [0, 0, 0, 1], "fovy": 45, "near": 0.01, "far": 5000},
            "followMode": "follow-none",
            "followTf": "O",
            "scene": {"transforms": {"showLabel": False, "axisScale": 0.4}},
            "transforms": {},
            "topics": {"/scene": {"visible": True},
                       "/nav/grasp_point_est": {"visible": True},
                       "/nav/target_est": {"visible": True},
                       "/camera_cs/image": {"visible": False},
                       "/camera_as/image": {"visible": False}},
            "layers": {"grid": {"layerId": "foxglove.Grid", "visible": True, "frameId": "O", "size": 10,
                                "divisions": 20, "lineWidth": 1, "color": "#248eff40",
                                "position": [0, 0, -1.5], "rotation": [0, 0, 0], "order": 1}},
            "publish": {"type": "point", "poseTopic": "/move_base_simple/goal",
                        "pointTopic": "/clicked_point", "poseEstimateTopic": "/initialpose",
                        "poseEstimateXDeviation": 0.5, "poseEstimateYDeviation": 0.5,
                        "poseEstimateThetaDeviation": 0.26179939},
            "imageMode": {},
        },
        "Image!camera_cs": _image_panel("/camera_cs/image", "/camera_cs/calibration", "/camera_cs/annotations"),
        "Image!camera_as": _image_panel("/camera_as/image", "/camera_as/calibration", "/camera_as/annotations"),
        "Plot!errors": {"paths": plot_paths, "showXAxisLabels": True, "showYAxisLabels": True,
                        "showLegend": True, "legendDisplay": "floating", "showPlotValuesInLegend": True,
                        "isSynced": True, "xAxisVal": "timestamp", "sidebarDimension": 240,
                        "title": "errors (paper Fig. 20)"},
        "StateTransitions!phase": {"paths": [{"value": "/guidance.phase", "timestampMethod": "receiveTime",
                                              "label": "phase: 0 approach, 1 capture, 2 post-capture"},
                                             {"value": "/guidance.grip", "timestampMethod": "receiveTime",
                                              "label": "gripper closed"}],
                                   "isSynced": True},
    }
    return {
        "configById": config,
        "globalVariables": {},
        "userNodes": {"proxops_errors": {"name": "proxops errors", "sourceCode": script}},
        "playbackConfig": {"speed": 1.0},
        "layout": {
            "direction": "row",
            "first": "3D!proxops_scene",
            "second": {
                "direction": "column",
                "first": {"direction": "row", "first": "Image!camera_cs", "second": "Image!camera_as",
                          "splitPercentage": 50},
                "second": {"direction": "column", "first": "Plot!errors", "second": "StateTransitions!phase",
                           "splitPercentage": 72},
                "splitPercentage": 42,
            },
            "splitPercentage": 48,
        },
    }


def text() -> str:
    return json.dumps(layout(), indent=2) + "\n"


if __name__ == "__main__":
    OUT.write_text(text())
    print(f"wrote {OUT.name}")

"""Navigation errors of a closed-loop run, read back from its run.mcap.

    python -m proxops.units.navigation.errors_from_log runs/sc1-geo/run.mcap 10 75

prints the rms and max, over [t0, t1] s, of the relative T/C position and
attitude, the grasping point relative to the chaser, the chaser attitude and the
target rate -- estimate (nav.*_est) against truth (plant.*). Relative errors are
what the filters estimate; absolute ones would carry the chaser's own error.
"""
import sys
import numpy as np
from proxops.contract.runlog import load_signals
from proxops.units.common import quaternion as quat

def main() -> None:
    if len(sys.argv) != 4:
        raise SystemExit(__doc__)
    path, t0, t1 = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
    s = load_signals(path)
    p, n = s["plant"], s["nav"]
    tp, tn = p["t"], n["t"]
    idx = [int(np.searchsorted(tp, t)) for t in tn]
    mask = (tn >= t0) & (tn <= t1)
    e_rel = [np.linalg.norm((n["r_T_O_est"][k] - n["r_C_O_est"][k]) - (p["r_T_O"][i] - p["r_C_O"][i])) for k, i in enumerate(idx)]
    e_G = [np.linalg.norm((n["r_G_O_est"][k] - n["r_C_O_est"][k]) - (p["r_G_O"][i] - p["r_C_O"][i])) for k, i in enumerate(idx)]
    def qerr(qa, qb):
        return np.degrees(quat.angle_between(qa, qb))
    e_att_rel = [qerr(quat.mul(quat.conj(n["q_O_C_est"][k]), n["q_O_T_est"][k]), quat.mul(quat.conj(p["q_O_C"][i]), p["q_O_T"][i])) for k, i in enumerate(idx)]
    e_att_G = [qerr(n["q_O_G_est"][k], p["q_O_G"][i]) for k, i in enumerate(idx)]
    e_att_C = [qerr(n["q_O_C_est"][k], p["q_O_C"][i]) for k, i in enumerate(idx)]
    e_w = [np.degrees(np.linalg.norm(n["w_TO_T_est"][k] - p["w_TO_T"][i])) for k, i in enumerate(idx)]
    for name, e, unit, scale in [("T/C relative position", e_rel, "mm", 1e3), ("G relative to C position", e_G, "mm", 1e3),
                                  ("T/C relative attitude", e_att_rel, "deg", 1), ("G attitude", e_att_G, "deg", 1),
                                  ("chaser attitude", e_att_C, "deg", 1), ("target rate", e_w, "deg/s", 1)]:
        a = np.array(e)[mask] * scale
        print(f"{name:28s} rms {np.sqrt(np.mean(a**2)):.3g} {unit}, max {a.max():.3g} {unit}")


if __name__ == "__main__":
    main()

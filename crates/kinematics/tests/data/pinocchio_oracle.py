#!/usr/bin/env python3
"""Writes pinocchio_oracle.json: tip poses, Jacobians and gravity torques of the
project's robot models computed by pinocchio (pip package `pin`, 4.1.0), as an
independent oracle for tests/oracle.rs.

usage: python pinocchio_oracle.py   (run from this folder; reads ../../../../robots)
"""
import json
import os

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
ROBOTS = os.path.join(HERE, "..", "..", "..", "..", "robots")
CASES = [
    ("baxter.urdf", "base", "left_gripper"),
    ("baxter.urdf", "base", "right_gripper"),
    ("wam7.urdf", "world", "wam/wrist_palm_stump_link"),
    ("schunk_lwa4p.urdf", "world", "arm_6_link"),
]
GRAVITY = [0.0, 0.0, -9.81]


def main():
    rng = np.random.default_rng(2026)
    out = {"pinocchio": pin.__version__, "gravity": GRAVITY, "cases": []}
    for file, root, tip in CASES:
        model = pin.buildModelFromUrdf(os.path.join(ROBOTS, file))
        model.gravity.linear = np.array(GRAVITY)
        data = model.createData()
        fid = model.getFrameId(tip)
        # The joints on the root -> tip path, in order.
        path = []
        j = model.frames[fid].parentJoint
        while j > 0:
            path.append(j)
            j = model.parents[j]
        path.reverse()
        names = [model.names[j] for j in path]
        idx_q = [model.joints[j].idx_q for j in path]
        idx_v = [model.joints[j].idx_v for j in path]
        lo, hi = model.lowerPositionLimit, model.upperPositionLimit
        samples = []
        for _ in range(5):
            q = pin.neutral(model)
            for iq in idx_q:
                q[iq] = lo[iq] + (hi[iq] - lo[iq]) * rng.random()
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacements(model, data)
            m = data.oMf[fid]
            jac = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            g = pin.computeGeneralizedGravity(model, data, q)
            samples.append({
                "q": [float(q[i]) for i in idx_q],
                "translation": m.translation.tolist(),
                "rotation_row_major": m.rotation.reshape(-1).tolist(),
                "jacobian_row_major": jac[:, idx_v].reshape(-1).tolist(),
                "gravity": [float(g[i]) for i in idx_v],
            })
        out["cases"].append({"file": file, "root": root, "tip": tip, "joints": names, "samples": samples})
    with open(os.path.join(HERE, "pinocchio_oracle.json"), "w") as f:
        json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()

"""The peers' pinocchio Python driver (benches/peers/run): the r2 chain of
fprog's crates/fprog-core/src/robot/manutec.rs as a pinocchio model, FK + frame Jacobian and
the same followed by numpy's solve; best of 7 loops over 64 joint vectors,
ns per call, printed as `name ns` lines."""
import math
import time

import numpy as np
import pinocchio as pin


def r2():
    m = pin.Model()
    tz = lambda z: pin.SE3(np.eye(3), np.array([0.0, 0.0, z]))
    j = 0
    for kind, z, name in [(pin.JointModelRZ, 0.7, "q1"), (pin.JointModelRY, 0.0, "q2"),
                          (pin.JointModelRY, 0.5, "q3"), (pin.JointModelRZ, 0.0, "q4"),
                          (pin.JointModelRY, 0.73, "q5"), (pin.JointModelRZ, 0.0, "q6")]:
        j = m.addJoint(j, kind(), tz(z), name)
    m.addFrame(pin.Frame("tip", j, tz(0.3), pin.FrameType.OP_FRAME))
    return m


def best_ns(calls, f):
    best = math.inf
    for _ in range(7):
        t0 = time.perf_counter()
        for i in range(calls):
            f(i)
        best = min(best, (time.perf_counter() - t0) * 1e9 / calls)
    return best


def main():
    model = r2()
    data = model.createData()
    tip = model.getFrameId("tip")
    qs = [np.array([0.3 * math.sin(0.7 * t), -0.5 + 0.2 * math.cos(1.1 * t),
                    1.2 + 0.3 * math.sin(0.9 * t), 0.4 * math.cos(1.3 * t),
                    0.9 + 0.3 * math.sin(0.5 * t), 0.5 * math.cos(0.8 * t)])
          for t in map(float, range(64))]
    twist = np.array([1e-4, -2e-4, 3e-4, 2e-3, -1e-3, 5e-4])
    frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    jac = lambda i: pin.computeFrameJacobian(model, data, qs[i % 64], tip, frame)
    fkj = best_ns(20000, jac)
    solve = best_ns(20000, lambda i: np.linalg.solve(jac(i), twist))
    print(f"fk_jacobian {fkj:.1f}\njacobian_solve {solve:.1f}")


if __name__ == "__main__":
    main()

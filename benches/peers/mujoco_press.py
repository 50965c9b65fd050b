"""The peers' MuJoCo driver (benches/peers/run): the r2 chain of fprog's
crates/fprog-core/src/robot/manutec.rs as an MJCF (joint axes and lengths as there, link
masses and inertias of the order of the r3's), one position actuator per
joint, the tool tip a 5 mm sphere pressing on a plane 2260 N/m stiff as in
benches/peers/r2_press.fprog; `mujoco.rollout` advances the model for the
simulated time at the given step. Prints `mujoco_<step> <real-time factor>`,
best of three rollouts."""
import math
import sys
import time

import mujoco
import numpy as np
from mujoco import rollout

MJCF = """
<mujoco model="r2">
  <option timestep="{step}" gravity="0 0 -9.81" integrator="implicitfast"/>
  <default>
    <joint damping="2" armature="0.1"/>
    <position kp="3000" kv="100" forcerange="-2000 2000"/>
  </default>
  <worldbody>
    <geom name="table" type="plane" size="2 2 0.1" pos="0 0 0.4" solref="-2260 -60"/>
    <body name="l1" pos="0 0 0.7">
      <joint name="q1" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="20" diaginertia="1.2 1.2 1.2"/>
      <body name="l2">
        <joint name="q2" axis="0 1 0"/>
        <inertial pos="0 0 0.25" mass="56" diaginertia="2.6 2.6 0.4"/>
        <body name="l3" pos="0 0 0.5">
          <joint name="q3" axis="0 1 0"/>
          <inertial pos="0 0 0.3" mass="26" diaginertia="1.2 1.2 0.1"/>
          <body name="l4">
            <joint name="q4" axis="0 0 1"/>
            <inertial pos="0 0 0.5" mass="1" diaginertia="0.01 0.01 0.01"/>
            <body name="l5" pos="0 0 0.73">
              <joint name="q5" axis="0 1 0"/>
              <inertial pos="0 0 0" mass="1.5" diaginertia="0.01 0.01 0.01"/>
              <body name="l6">
                <joint name="q6" axis="0 0 1"/>
                <inertial pos="0 0 0.1" mass="1" diaginertia="0.01 0.01 0.01"/>
                <geom name="tip" type="sphere" size="0.005" pos="0 0 0.3" contype="1" conaffinity="1"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <contact><exclude body1="l1" body2="l2"/></contact>
  <actuator>
    {actuators}
  </actuator>
</mujoco>
"""


def pressing_joints(depth):
    """Joints that put the tool, pointing down, `depth` below the table at
    (0.6, 0, 0.4) m: wrist centre 0.3 m above the tip, elbow down."""
    a, b = 0.5, 0.73
    wx, wz = 0.6, 0.4 - depth + 0.3 - 0.7
    cos_q3 = (wx * wx + wz * wz - a * a - b * b) / (2 * a * b)
    q3 = math.acos(cos_q3)
    q2 = math.atan2(wx, wz) - math.atan2(b * math.sin(q3), a + b * cos_q3)
    q5 = math.pi - (q2 + q3)
    return np.array([0.0, q2, q3, 0.0, q5, 0.0])


def rtf(step, seconds):
    actuators = "\n    ".join(f'<position joint="q{i}"/>' for i in range(1, 7))
    model = mujoco.MjModel.from_xml_string(MJCF.format(step=step, actuators=actuators))
    data = mujoco.MjData(model)
    data.qpos[:] = pressing_joints(-0.001)
    mujoco.mj_forward(model, data)
    nstep = int(round(seconds / step))
    state = np.zeros(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(model, data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    # Press 3 mm into the table: a force of about 7 N on 2260 N/m.
    control = np.tile(pressing_joints(0.003), (1, nstep, 1))
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        states, _ = rollout.rollout(model, data, state[None, :], control)
        best = min(best, time.perf_counter() - t0)
    assert np.all(np.isfinite(states)), "rollout diverged"
    return seconds / best


def main():
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
    for step, name in [(0.00025, "mujoco_0.25ms"), (0.002, "mujoco_2ms")]:
        print(f"{name} {rtf(step, seconds):.1f}")


if __name__ == "__main__":
    main()

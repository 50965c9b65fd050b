// The peers' C++ kinematics driver (benches/peers/run): the r2 chain of
// fprog's crates/fprog-core/src/robot/manutec.rs built as a pinocchio model, and the same two
// measurements as benches/peers/kinematics.rs: FK + frame Jacobian of the
// tool tip (LOCAL_WORLD_ALIGNED: rows [v; w] in base, as fprog's), and the
// same followed by a 6x6 partial-pivot LU solve for the joint increment.
// Best of 7 loops of 200000 calls over 64 joint vectors, ns per call.
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <Eigen/LU>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

using namespace pinocchio;

static Model r2() {
    Model m;
    auto tz = [](double z) { return SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, z)); };
    JointIndex j = 0;
    j = m.addJoint(j, JointModelRZ(), tz(0.7), "q1");
    j = m.addJoint(j, JointModelRY(), tz(0.0), "q2");
    j = m.addJoint(j, JointModelRY(), tz(0.5), "q3");
    j = m.addJoint(j, JointModelRZ(), tz(0.0), "q4");
    j = m.addJoint(j, JointModelRY(), tz(0.73), "q5");
    j = m.addJoint(j, JointModelRZ(), tz(0.0), "q6");
    m.addFrame(Frame("tip", j, tz(0.3), OP_FRAME));
    return m;
}

template <class F> static double best_ns(int calls, F f) {
    double best = 1e300;
    for (int r = 0; r < 7; ++r) {
        auto t0 = std::chrono::steady_clock::now();
        for (int i = 0; i < calls; ++i) f(i);
        auto t1 = std::chrono::steady_clock::now();
        double ns = std::chrono::duration<double, std::nano>(t1 - t0).count() / calls;
        if (ns < best) best = ns;
    }
    return best;
}

int main() {
    Model model = r2();
    Data data(model);
    FrameIndex tip = model.getFrameId("tip");
    std::vector<Eigen::VectorXd> qs;
    for (int k = 0; k < 64; ++k) {
        double t = k;
        Eigen::VectorXd q(6);
        q << 0.3 * std::sin(0.7 * t), -0.5 + 0.2 * std::cos(1.1 * t), 1.2 + 0.3 * std::sin(0.9 * t),
            0.4 * std::cos(1.3 * t), 0.9 + 0.3 * std::sin(0.5 * t), 0.5 * std::cos(0.8 * t);
        qs.push_back(q);
    }
    Eigen::Matrix<double, 6, 1> twist;
    twist << 1e-4, -2e-4, 3e-4, 2e-3, -1e-3, 5e-4;
    Data::Matrix6x J(6, 6);
    double sink = 0;
    const int calls = 200000;
    double fkj = best_ns(calls, [&](int i) {
        J.setZero();
        computeFrameJacobian(model, data, qs[i % 64], tip, LOCAL_WORLD_ALIGNED, J);
        sink += J(0, 0);
    });
    double solve = best_ns(calls, [&](int i) {
        J.setZero();
        computeFrameJacobian(model, data, qs[i % 64], tip, LOCAL_WORLD_ALIGNED, J);
        Eigen::Matrix<double, 6, 6> Jf = J;
        Eigen::Matrix<double, 6, 1> dq = Jf.partialPivLu().solve(twist);
        sink += dq(0);
    });
    std::printf("fk_jacobian %.1f\njacobian_solve %.1f\n# %g\n", fkj, solve, sink);
    return 0;
}

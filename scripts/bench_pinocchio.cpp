// Pinocchio C++ timings on a URDF chain, for side-by-side comparison with hilo-model's
// criterion bench (model/benches/rbd.rs). Built and run by scripts/bench_pinocchio.sh.
//
// Usage: bench_pinocchio URDF TIP [LOCKED_JOINT ...]
// Prints one JSON object: per algorithm the median over 51 batches of the per-call time
// in nanoseconds (each batch 2000 calls at 64 pre-drawn random states).

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/parsers/urdf.hpp>

using namespace pinocchio;

template <typename F>
double median_ns(F&& f) {
  const int batches = 51, calls = 2000;
  std::vector<double> per_call;
  for (int w = 0; w < 2000; ++w) f(w);  // warm-up
  for (int b = 0; b < batches; ++b) {
    auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < calls; ++i) f(i);
    auto t1 = std::chrono::steady_clock::now();
    per_call.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / calls);
  }
  std::sort(per_call.begin(), per_call.end());
  return per_call[batches / 2];
}

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s URDF TIP [LOCKED_JOINT ...]\n", argv[0]);
    return 2;
  }
  Model full;
  pinocchio::urdf::buildModel(argv[1], full);
  std::vector<JointIndex> lock;
  for (int i = 3; i < argc; ++i) lock.push_back(full.getJointId(argv[i]));
  Model model = lock.empty() ? full : buildReducedModel(full, lock, neutral(full));
  Data data(model);
  const FrameIndex tip = model.getFrameId(argv[2]);
  const int n_states = 64;
  std::vector<Eigen::VectorXd> q, v, a, tau;
  for (int s = 0; s < n_states; ++s) {
    q.push_back(Eigen::VectorXd::Random(model.nq) * 3.0);
    v.push_back(Eigen::VectorXd::Random(model.nv) * 2.0);
    a.push_back(Eigen::VectorXd::Random(model.nv) * 2.0);
    tau.push_back(Eigen::VectorXd::Random(model.nv) * 10.0);
  }
  Data::Matrix6x J(6, model.nv);
  volatile double sink = 0;
  auto k = [&](int i) { return i % n_states; };
  double fkj = median_ns([&](int i) {
    J.setZero();
    computeFrameJacobian(model, data, q[k(i)], tip, LOCAL_WORLD_ALIGNED, J);
    sink = sink + J(0, 0);
  });
  double rnea_ns = median_ns([&](int i) { sink = sink + rnea(model, data, q[k(i)], v[k(i)], a[k(i)])[0]; });
  double crba_ns = median_ns([&](int i) { sink = sink + crba(model, data, q[k(i)])(0, 0); });
  double aba_ns = median_ns([&](int i) { sink = sink + aba(model, data, q[k(i)], v[k(i)], tau[k(i)])[0]; });
  double reg_ns = median_ns([&](int i) {
    sink = sink + computeJointTorqueRegressor(model, data, q[k(i)], v[k(i)], a[k(i)])(0, 0);
  });
  std::printf(
      "{\"tool\":\"pinocchio-cpp\",\"version\":\"%d.%d.%d\",\"urdf\":\"%s\",\"nv\":%d,"
      "\"fk_jacobian_ns\":%.1f,\"rnea_ns\":%.1f,\"crba_ns\":%.1f,\"aba_ns\":%.1f,\"regressor_ns\":%.1f}\n",
      PINOCCHIO_MAJOR_VERSION, PINOCCHIO_MINOR_VERSION, PINOCCHIO_PATCH_VERSION, argv[1], (int)model.nv, fkj,
      rnea_ns, crba_ns, aba_ns, reg_ns);
  return 0;
}

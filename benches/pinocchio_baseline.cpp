// Pinocchio baseline of `seawalk bench model`: crba + rnea + computeJointJacobians
// (+ the two sole-frame Jacobians) per evaluation on the same URDF, with the
// root joint composite(PX, PZ, RY). Reads states (18 numbers each: y, yd in
// seawalk's order) from stdin; prints ns per evaluation (median of repeats)
// and a checksum. Compiled by the benchmark itself with g++.
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <string>
#include <vector>

int main(int argc, char **argv) {
  if (argc < 3) {
    std::cerr << "usage: pinocchio_baseline URDF EVALS_PER_REPEAT < states\n";
    return 2;
  }
  namespace pin = pinocchio;
  pin::JointModelComposite root;
  root.addJoint(pin::JointModelPX());
  root.addJoint(pin::JointModelPZ());
  root.addJoint(pin::JointModelRY());
  pin::Model model;
  pin::urdf::buildModel(argv[1], root, model);
  pin::Data data(model);
  const long evals = std::stol(argv[2]);
  const char *joints[6] = {"l_hip", "l_knee", "l_ankle", "r_hip", "r_knee", "r_ankle"};
  std::vector<Eigen::VectorXd> qs, vs;
  std::vector<double> buf(18);
  while (true) {
    for (auto &b : buf)
      if (!(std::cin >> b)) goto done;
    {
      Eigen::VectorXd q(model.nq), v(model.nv);
      for (int i = 0; i < 3; ++i) { q[i] = buf[i]; v[i] = buf[9 + i]; }
      for (int j = 0; j < 6; ++j) {
        const auto &jm = model.joints[model.getJointId(joints[j])];
        q[jm.idx_q()] = buf[3 + j];
        v[jm.idx_v()] = buf[12 + j];
      }
      qs.push_back(q);
      vs.push_back(v);
    }
  }
done:
  if (qs.empty()) return 2;
  const auto fl = model.getFrameId("l_sole"), fr = model.getFrameId("r_sole");
  Eigen::VectorXd a = Eigen::VectorXd::Zero(model.nv);
  pin::Data::Matrix6x Jl(6, model.nv), Jr(6, model.nv);
  double checksum = 0.0;
  std::vector<double> per_eval;
  for (int rep = 0; rep < 7; ++rep) {
    auto t0 = std::chrono::steady_clock::now();
    for (long k = 0; k < evals; ++k) {
      const auto &q = qs[k % qs.size()];
      const auto &v = vs[k % qs.size()];
      pin::crba(model, data, q);
      pin::rnea(model, data, q, v, a);
      pin::computeJointJacobians(model, data, q);
      pin::updateFramePlacements(model, data);
      Jl.setZero();
      Jr.setZero();
      pin::getFrameJacobian(model, data, fl, pin::LOCAL_WORLD_ALIGNED, Jl);
      pin::getFrameJacobian(model, data, fr, pin::LOCAL_WORLD_ALIGNED, Jr);
      checksum += data.M(3, 3) + data.tau[0] + Jl(0, 3) + Jr(2, 6);
    }
    auto t1 = std::chrono::steady_clock::now();
    per_eval.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / evals);
  }
  std::sort(per_eval.begin(), per_eval.end());
  std::cout << per_eval[per_eval.size() / 2] << " " << checksum << "\n";
  return 0;
}

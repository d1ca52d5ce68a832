// Pinocchio baseline of `seawalk bench model`: crba + rnea + computeJointJacobians
// + the two sole-frame Jacobians per evaluation, on the same URDF, with
// Pinocchio at its best: no updateFramePlacements (getFrameJacobian composes
// the frame placement from the joint's itself), and the faster of two
// root-joint forms of the same planar floating base:
//   composite  one JointModelComposite(PX, PZ, RY) as the URDF root joint;
//   chain      three separate 1-dof joints PX -> PZ -> RY (massless bodies)
//              with the fixed-base URDF model appended (appendModel).
// Reads states (18 numbers each: y, yd in seawalk's order) from stdin; prints
// "<ns of the faster form> <its name> <composite ns> <chain ns> <checksum>
// <max |M_composite - M_chain|>", each time the median of 7 repeats.
// Compiled by the benchmark itself with g++.
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <string>
#include <vector>

namespace pin = pinocchio;

static const char *JOINTS[6] = {"l_hip", "l_knee", "l_ankle", "r_hip", "r_knee", "r_ankle"};

static pin::Model composite_model(const std::string &urdf) {
  pin::JointModelComposite root;
  root.addJoint(pin::JointModelPX());
  root.addJoint(pin::JointModelPZ());
  root.addJoint(pin::JointModelRY());
  pin::Model model;
  pin::urdf::buildModel(urdf, root, model);
  return model;
}

static pin::Model chain_model(const std::string &urdf) {
  pin::Model base;
  auto jx = base.addJoint(0, pin::JointModelPX(), pin::SE3::Identity(), "root_x");
  auto jz = base.addJoint(jx, pin::JointModelPZ(), pin::SE3::Identity(), "root_z");
  auto jr = base.addJoint(jz, pin::JointModelRY(), pin::SE3::Identity(), "root_phi");
  auto f = base.addFrame(pin::Frame("root", jr, 0, pin::SE3::Identity(), pin::OP_FRAME));
  pin::Model fixed;
  pin::urdf::buildModel(urdf, fixed);
  pin::Model model;
  pin::appendModel(base, fixed, f, pin::SE3::Identity(), model);
  return model;
}

struct States {
  std::vector<Eigen::VectorXd> q, v;
};

// seawalk y = [x, z, phi, joints in JOINTS order] -> the model's q (same for v).
static States to_model(const pin::Model &model, const std::vector<std::vector<double>> &rows) {
  States s;
  for (const auto &buf : rows) {
    Eigen::VectorXd q(model.nq), v(model.nv);
    for (int i = 0; i < 3; ++i) {
      q[i] = buf[i];
      v[i] = buf[9 + i];
    }
    for (int j = 0; j < 6; ++j) {
      const auto &jm = model.joints[model.getJointId(JOINTS[j])];
      q[jm.idx_q()] = buf[3 + j];
      v[jm.idx_v()] = buf[12 + j];
    }
    s.q.push_back(q);
    s.v.push_back(v);
  }
  return s;
}

// Median ns per evaluation over 7 repeats of `evals` evaluations.
static double time_model(const pin::Model &model, const States &s, long evals, double &checksum) {
  pin::Data data(model);
  const auto fl = model.getFrameId("l_sole"), fr = model.getFrameId("r_sole");
  Eigen::VectorXd a = Eigen::VectorXd::Zero(model.nv);
  pin::Data::Matrix6x Jl(6, model.nv), Jr(6, model.nv);
  std::vector<double> per_eval;
  for (int rep = 0; rep < 8; ++rep) {  // the first repeat warms up
    auto t0 = std::chrono::steady_clock::now();
    for (long k = 0; k < evals; ++k) {
      const auto &q = s.q[k % s.q.size()];
      const auto &v = s.v[k % s.q.size()];
      pin::crba(model, data, q);
      pin::rnea(model, data, q, v, a);
      pin::computeJointJacobians(model, data, q);
      Jl.setZero();
      Jr.setZero();
      pin::getFrameJacobian(model, data, fl, pin::LOCAL_WORLD_ALIGNED, Jl);
      pin::getFrameJacobian(model, data, fr, pin::LOCAL_WORLD_ALIGNED, Jr);
      checksum += data.M(3, 3) + data.tau[0] + Jl(0, 3) + Jr(2, 6);
    }
    auto t1 = std::chrono::steady_clock::now();
    if (rep > 0) per_eval.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / evals);
  }
  std::sort(per_eval.begin(), per_eval.end());
  return per_eval[per_eval.size() / 2];
}

// Upper triangle of M at the first state (crba fills only that).
static Eigen::MatrixXd mass_matrix(const pin::Model &model, const States &s) {
  pin::Data data(model);
  pin::crba(model, data, s.q[0]);
  return data.M.triangularView<Eigen::Upper>();
}

int main(int argc, char **argv) {
  if (argc < 3) {
    std::cerr << "usage: pinocchio_baseline URDF EVALS_PER_REPEAT < states\n";
    return 2;
  }
  const long evals = std::stol(argv[2]);
  std::vector<std::vector<double>> rows;
  std::vector<double> buf(18);
  while (true) {
    for (auto &b : buf)
      if (!(std::cin >> b)) goto done;
    rows.push_back(buf);
  }
done:
  if (rows.empty()) return 2;
  const pin::Model mc = composite_model(argv[1]), ms = chain_model(argv[1]);
  if (mc.nv != 9 || ms.nv != 9) {
    std::cerr << "expected 9 velocities, got " << mc.nv << " and " << ms.nv << "\n";
    return 2;
  }
  const States sc = to_model(mc, rows), ss = to_model(ms, rows);
  // Both forms are the same model: M agrees (up to the joint order, which
  // both keep as root then URDF order).
  const double m_diff = (mass_matrix(mc, sc) - mass_matrix(ms, ss)).cwiseAbs().maxCoeff();
  double checksum = 0.0;
  const double t_comp = time_model(mc, sc, evals, checksum);
  const double t_chain = time_model(ms, ss, evals, checksum);
  const bool chain_faster = t_chain < t_comp;
  std::cout << (chain_faster ? t_chain : t_comp) << " " << (chain_faster ? "chain" : "composite") << " "
            << t_comp << " " << t_chain << " " << checksum << " " << m_diff << "\n";
  return 0;
}

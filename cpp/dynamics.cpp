#include "dynamics.hpp"

#include <cmath>
#include <stdexcept>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/spatial.hpp>

#include "solve.hpp"

namespace stewart {

namespace {

// The unit axis of joint j if it is a revolute of one coordinate (its motion subspace a pure
// rotation about a unit axis), zero otherwise.
Vec3 revolute_axis(const pinocchio::Model& m, pinocchio::JointIndex j) {
  const pinocchio::JointModel& jm = m.joints[j];
  if (jm.nq() != 1 || jm.nv() != 1) return Vec3::Zero();
  pinocchio::JointData jd = jm.createData();
  jm.calc(jd, VecX::Zero(1));
  const Vec6 S = jd.S().matrix().col(0);
  if (!S.head<3>().isZero(0.0) || S.tail<3>().norm() != 1.0) return Vec3::Zero();
  return S.tail<3>();
}

// Joints j and j + 1 are one universal joint: two revolutes about orthogonal axes, j + 1 the
// only child of j and placed at its origin, j carrying no inertia.
bool universal_pair(const pinocchio::Model& m, pinocchio::JointIndex j) {
  if (j + 1 >= static_cast<pinocchio::JointIndex>(m.njoints) || m.parents[j + 1] != j || m.children[j].size() != 1)
    return false;
  const Vec3 a1 = revolute_axis(m, j), a2 = revolute_axis(m, j + 1);
  const pinocchio::SE3& X = m.jointPlacements[j + 1];
  const pinocchio::Inertia& I = m.inertias[j];
  return !a1.isZero(0.0) && !a2.isZero(0.0) && a1.dot(a2) == 0.0 && X.translation().isZero(0.0)
         && (X.rotation().array() == Mat3::Identity().array()).all() && I.mass() == 0.0
         && I.lever().isZero(0.0) && I.inertia().matrix().isZero(0.0);
}

}  // namespace

std::shared_ptr<const pinocchio::Model> merged_universal_joints(const pinocchio::Model& m) {
  auto out = std::make_shared<pinocchio::Model>();
  out->gravity = m.gravity;
  std::vector<pinocchio::JointIndex> id(m.njoints, 0);
  for (pinocchio::JointIndex j = 1; j < static_cast<pinocchio::JointIndex>(m.njoints); ++j) {
    const pinocchio::JointIndex parent = id[m.parents[j]];
    if (universal_pair(m, j)) {
      const pinocchio::JointModelUniversal u(revolute_axis(m, j), revolute_axis(m, j + 1));
      id[j] = id[j + 1] = out->addJoint(parent, u, m.jointPlacements[j], m.names[j]);
      out->appendBodyToJoint(id[j], m.inertias[j + 1]);
      ++j;
    } else {
      id[j] = out->addJoint(parent, m.joints[j], m.jointPlacements[j], m.names[j]);
      out->appendBodyToJoint(id[j], m.inertias[j]);
    }
  }
  bool same_layout = out->nq == m.nq && out->nv == m.nv;
  for (pinocchio::JointIndex j = 1; same_layout && j < static_cast<pinocchio::JointIndex>(m.njoints); ++j)
    same_layout = m.idx_vs[j] >= out->idx_vs[id[j]] && m.idx_vs[j] < out->idx_vs[id[j]] + out->nvs[id[j]]
                  && m.idx_qs[j] >= out->idx_qs[id[j]] && m.idx_qs[j] < out->idx_qs[id[j]] + out->nqs[id[j]];
  if (!same_layout) throw std::logic_error("merged_universal_joints: the q, v layout changed");
  out->armature = m.armature;
  return out;
}

TaskSpaceDynamics::TaskSpaceDynamics(const KinematicsSpec& spec,
                                     std::shared_ptr<const pinocchio::Model> model, bool merge)
    : kin(spec), model_(merge ? merged_universal_joints(*model) : std::move(model)),
      data_(std::make_unique<pinocchio::Data>(*model_)) {
  // the tree mass matrix is block diagonal if each leg and the free flyer are separate
  // subtrees of the base (stewart_pin.model.loading checks it when it loads a model)
  std::vector<int> block(model_->nv, -1);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 3; ++j) block[spec.iv[i][j]] = i;
  for (int j = 0; j < 6; ++j) block[spec.iv_ff + j] = 6;
  for (pinocchio::JointIndex j = 1; j < static_cast<pinocchio::JointIndex>(model_->njoints); ++j) {
    const auto p = model_->parents[j];
    const int bj = block[model_->idx_vs[j]];
    if (bj < 0 || (p > 0 && block[model_->idx_vs[p]] != bj))
      throw std::invalid_argument("the task-space kernel needs each leg and the platform as separate subtrees");
  }
}

TaskSpaceDynamics::~TaskSpaceDynamics() = default;

// M = G^T M_t G with M_t the tree's (CRBA, upper triangle) block diagonal: the sum over the
// six legs' 3 x 3 blocks B_i and the free flyer's 6 x 6 block, in 3 x 3 blocks.
// Leg i's rows of G are A_i [I, -S_i] (A_i = W_i Ru_i^T, S_i = [c_i - p]x, S^T = -S): its term
// is [N, -N S; S N, -S N S] with N = A^T B_i A. The free flyer's rows are [R^T, R^T T; 0, R^T]
// (T = [R r_tip]x): with its block [B11, B12; B12^T, B22] rotated to world axes
// (K = R B11 R^T, L = R B12 R^T, Q = R B22 R^T), its term is [K, K T + L; ., T^T (K T + L) + L^T T + Q].
Mat6 TaskSpaceDynamics::reduced_mass(const Vec6& x, const Legs& g) const {
  const MatX& Mt = data_->M;
  const KinematicsSpec& k = kin.spec();
  Mat6 M = Mat6::Zero();
  for (int i = 0; i < 6; ++i) {
    Mat3 B;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        const int ia = k.iv[i][a], ib = k.iv[i][b];
        B(a, b) = ia <= ib ? Mt(ia, ib) : Mt(ib, ia);
      }
    const Mat3 A = kin.leg_rate_map(g, i);
    const Mat3 N = A.transpose() * (B * A);
    const Mat3 S = skew(Vec3(g.c.col(i) - x.head<3>()));
    const Mat3 NS = N * S;
    M.topLeftCorner<3, 3>() += N;
    M.topRightCorner<3, 3>() -= NS;
    M.bottomLeftCorner<3, 3>() -= NS.transpose();
    M.bottomRightCorner<3, 3>() -= S * NS;
  }
  const Mat6 Bf = Mt.block<6, 6>(k.iv_ff, k.iv_ff).selfadjointView<Eigen::Upper>();
  const Mat3& R = g.R_j;
  const Mat3 K = R * Bf.topLeftCorner<3, 3>() * R.transpose();
  const Mat3 L = R * Bf.topRightCorner<3, 3>() * R.transpose();
  const Mat3 Q = R * Bf.bottomRightCorner<3, 3>() * R.transpose();
  const Mat3 T = skew(Vec3(R * k.r_tip));
  const Mat3 KTL = K * T + L;
  M.topLeftCorner<3, 3>() += K;
  M.topRightCorner<3, 3>() += KTL;
  M.bottomLeftCorner<3, 3>() += KTL.transpose();
  M.bottomRightCorner<3, 3>() += T.transpose() * KTL + L.transpose() * T + Q;
  return M;
}

Mat6 TaskSpaceDynamics::mass_matrix(const Vec6& x, const Legs& g) {
  pinocchio::crba(*model_, *data_, kin.configuration(x, g));
  return reduced_mass(x, g);
}

Vec6 TaskSpaceDynamics::wrench_for_acceleration(const Vec6& x, const Vec6& xd, const Vec6& xdd,
                                                const Legs& g) {
  const Motion m = kin.motion(x, xd, &xdd, g);
  const VecX& y = pinocchio::rnea(*model_, *data_, m.q, m.v, m.a);
  return kin.velocity_map_transpose(x, g, y);
}

bool TaskSpaceDynamics::leg_forces(const Vec6& x, const Vec6& xd, const Vec6& xdd, const Vec6& Fe,
                                   Vec6& tau) {
  const Legs g = kin.legs(x);
  const Vec6 rhs = wrench_for_acceleration(x, xd, xdd, g) - Fe;
  return solve6(kin.jacobian(x, g).transpose(), rhs, tau);
}

Vec6 TaskSpaceDynamics::tip_acceleration(const Vec6& x, const Vec6& xd, const Vec6& tau,
                                         const Vec6& Fe) {
  // one pass: q, v and gamma (the joint accelerations at x_dd = 0), M = G^T M_t G, C
  const Legs g = kin.legs(x);
  const Vec6 zero = Vec6::Zero();
  Motion& m = motion_;
  kin.motion(x, xd, &zero, g, m);
  pinocchio::crba(*model_, *data_, m.q);
  const Mat6 M = reduced_mass(x, g);
  const Vec6 C = kin.velocity_map_transpose(x, g, pinocchio::rnea(*model_, *data_, m.q, m.v, m.a));
  const Vec6 rhs = kin.jacobian(x, g).transpose() * tau + Fe - C;
  return M.llt().solve(rhs);
}

void TaskSpaceDynamics::static_linearization(const Vec6& x, const Vec6& tau, double h, Mat6& M,
                                             Mat6& Gbar) {
  const Vec6 zero = Vec6::Zero();
  auto residual = [&](const Vec6& y) {
    const Legs g = kin.legs(y);
    return Vec6(wrench_for_acceleration(y, zero, zero, g) - kin.jacobian(y, g).transpose() * tau);
  };
  auto perturbed = [&](const Vec6& d) {
    Vec6 y = x;
    y.head<3>() += d.head<3>();
    y.tail<3>() = pinocchio::log3(Mat3(pinocchio::exp3(Vec3(d.tail<3>())) * pinocchio::exp3(Vec3(x.tail<3>()))));
    return y;
  };
  for (int k = 0; k < 6; ++k) {
    const Vec6 e = Vec6::Unit(k) * h;
    Gbar.col(k) = (residual(perturbed(e)) - residual(perturbed(-e))) / (2.0 * h);
  }
  M = mass_matrix(x, kin.legs(x));
}

bool TaskSpaceDynamics::nominal_linearization(double h, Mat6& M, Mat6& Gbar, Mat6& J, Vec6& tau0) {
  const Vec6& x0 = kin.spec().x0;
  const Vec6 zero = Vec6::Zero();
  if (!leg_forces(x0, zero, zero, zero, tau0)) return false;
  static_linearization(x0, tau0, h, M, Gbar);
  J = kin.jacobian(x0, kin.legs(x0));
  return true;
}

namespace {
class TaskSpacePlant final : public Plant {
 public:
  TaskSpacePlant(const RobotSpec& spec, std::shared_ptr<const pinocchio::Model> model, double dt_,
                 double bound)
      : Plant(spec, model, dt_, bound), dyn_(spec.kin, model) {}
  Vec6 tip_acceleration(const Vec6& x, const Vec6& xd, const Vec6& tau, const Vec6& Fe) override {
    return dyn_.tip_acceleration(x, xd, tau, Fe);
  }

 private:
  TaskSpaceDynamics dyn_;
};
}  // namespace

std::unique_ptr<Plant> make_taskspace_plant(const RobotSpec& spec,
                                            std::shared_ptr<const pinocchio::Model> model,
                                            double dt, double drift_bound) {
  return std::make_unique<TaskSpacePlant>(spec, std::move(model), dt, drift_bound);
}

}  // namespace stewart

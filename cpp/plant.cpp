#include "plant.hpp"

#include <cmath>

#include <pinocchio/algorithm/constrained-dynamics.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/multibody.hpp>

namespace stewart {

Plant::Plant(const RobotSpec& spec, std::shared_ptr<const pinocchio::Model> model, double dt_,
             double drift_bound_)
    : kin(spec.kin), dt(dt_), drift_bound(drift_bound_), model_(std::move(model)),
      fk_data_(std::make_unique<pinocchio::Data>(*model_)),
      frame_leg_(spec.frame_leg), frame_platform_(spec.frame_platform) {}

Plant::~Plant() = default;

Vec12 Plant::derivative(const Vec12& y, const Vec6& tau, const Vec6& Fe) {
  const Vec6 x = y.head<6>(), xd = y.tail<6>();
  Vec12 out;
  out.head<3>() = xd.head<3>();
  out.segment<3>(3) = rotation_vector_rate(x.tail<3>(), xd.tail<3>());
  out.tail<6>() = tip_acceleration(x, xd, tau, Fe);
  return out;
}

Vec12 Plant::step(const Vec12& y, const Vec6& tau, const Environment& env, const Vec12* k1_given) {
  const double h = dt;
  auto f = [&](const Vec12& s) {
    return derivative(s, tau, env.wrench(s.head<6>(), s.tail<6>()));
  };
  const Vec12 k1 = k1_given ? *k1_given : f(y);
  const Vec12 k2 = f(y + 0.5 * h * k1);
  const Vec12 k3 = f(y + 0.5 * h * k2);
  const Vec12 k4 = f(y + h * k3);
  return y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

double Plant::closure_residual(const VecX& q) {
  pinocchio::framesForwardKinematics(*model_, *fk_data_, q);
  double worst = 0.0;
  bool nan = false;
  for (int i = 0; i < 6; ++i) {
    const Vec3 gap = fk_data_->oMf[frame_leg_[i]].translation() - fk_data_->oMf[frame_platform_[i]].translation();
    const double r = std::sqrt(gap[0] * gap[0] + gap[1] * gap[1] + gap[2] * gap[2]);
    if (std::isnan(r)) nan = true;
    else if (r > worst) worst = r;
  }
  if (nan) return std::nan("");
  return worst;
}

bool Plant::check(const Vec12& y, bool closures, Stop& stop) {
  if (!y.allFinite()) {
    stop.code = StopCode::state_not_finite;
    return false;
  }
  const Vec6 x = y.head<6>();
  const Legs g = kin.legs(x);
  VecX& q = q_check_;
  kin.configuration(x, g, q);
  const KinematicsSpec& k = kin.spec();
  bool bad = false;
  for (int i = 0; i < 6; ++i) {
    const double len = q[k.iq[i][2]] + k.s[i];
    const double q1 = q[k.iq[i][0]], q2 = q[k.iq[i][1]];
    stop.lengths[i] = len;
    stop.q1[i] = q1;
    stop.q2[i] = q2;
    bad = bad || len < k.stroke(i, 0) || len > k.stroke(i, 1) || q1 < k.ulim(i, 0) || q1 > k.ulim(i, 1)
          || q2 < k.ulim(i, 2) || q2 > k.ulim(i, 3);
  }
  if (bad) {
    stop.code = StopCode::out_of_reach;
    return false;
  }
  if (!closures) return true;
  const double r = closure_residual(q);
  if (!(r <= drift_bound)) {
    stop.code = StopCode::closure_drift;
    stop.residual = r;
    return false;
  }
  return true;
}

namespace {

using ConstraintModels = std::vector<pinocchio::RigidConstraintModel>;
using ConstraintDatas = std::vector<pinocchio::RigidConstraintData>;

pinocchio::SE3 se3(const Eigen::Matrix4d& T) {
  return pinocchio::SE3(Mat3(T.topLeftCorner<3, 3>()), Vec3(T.topRightCorner<3, 1>()));
}

// constraintDynamics on the tree: M qdd + nle - tau = Jc^T lambda, Jc qdd = -gamma (exact KKT)
class ConstrainedPlant final : public Plant {
 public:
  ConstrainedPlant(const RobotSpec& spec, std::shared_ptr<const pinocchio::Model> model, double dt_,
                   double bound)
      : Plant(spec, std::move(model), dt_, bound), data_(*model_), prox_(kProximalAccuracy, kProximalMu, kProximalMaxIter) {
    for (const ClosureSpec& c : spec.closures)
      cms_.emplace_back(pinocchio::CONTACT_3D, *model_, c.joint1, se3(c.placement1), c.joint2,
                        se3(c.placement2), pinocchio::LOCAL);
    for (const auto& cm : cms_) cds_.emplace_back(cm);
    pinocchio::initConstraintDynamics(*model_, data_, cms_, cds_);
    const KinematicsSpec& k = kin.spec();
    gen_ = VecX::Zero(k.nv);
    S_tip_ = skew(k.r_tip);
    tip_offset_ = k.r_tip.cwiseAbs().maxCoeff() != 0.0;
  }

  Vec6 tip_acceleration(const Vec6& x, const Vec6& xd, const Vec6& tau, const Vec6& Fe) override {
    const KinematicsSpec& k = kin.spec();
    const Legs g = kin.legs(x);
    Motion& m = motion_;
    kin.motion(x, xd, nullptr, g, m);
    const Mat3& R_j = m.R_j;
    gen_.setZero();
    for (int i = 0; i < 6; ++i) gen_[k.iv[i][2]] = tau[i];
    const Vec3 f_l = R_j.transpose() * Fe.head<3>();
    gen_.segment<3>(k.iv_ff) = f_l;
    gen_.segment<3>(k.iv_ff + 3) = S_tip_ * f_l + R_j.transpose() * Fe.tail<3>();
    const VecX& a = pinocchio::constraintDynamics(*model_, data_, m.q, m.v, gen_, cms_, cds_, prox_);
    const Vec3 a_lin = a.segment<3>(k.iv_ff), alpha_l = a.segment<3>(k.iv_ff + 3);
    const Vec3 v_l = m.v.segment<3>(k.iv_ff), w_l = m.v.segment<3>(k.iv_ff + 3);
    Vec3 acc_l = a_lin + skew(w_l) * v_l;
    if (tip_offset_) acc_l = acc_l + skew(alpha_l) * k.r_tip + skew(w_l) * (skew(w_l) * k.r_tip);
    Vec6 out;
    out.head<3>() = R_j * acc_l;
    out.tail<3>() = R_j * alpha_l;
    return out;
  }

 private:
  pinocchio::Data data_;
  ConstraintModels cms_;
  ConstraintDatas cds_;
  pinocchio::ProximalSettings prox_;
  VecX gen_;
  Motion motion_;  // the joint motion of the current evaluation (kept: no allocation per stage)
  Mat3 S_tip_;
  bool tip_offset_ = false;
};

}  // namespace

std::unique_ptr<Plant> make_constrained_plant(const RobotSpec& spec,
                                              std::shared_ptr<const pinocchio::Model> model,
                                              double dt, double drift_bound) {
  return std::make_unique<ConstrainedPlant>(spec, std::move(model), dt, drift_bound);
}

}  // namespace stewart

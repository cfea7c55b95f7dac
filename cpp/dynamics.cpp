#include "dynamics.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>

#include "solve.hpp"

namespace stewart {

TaskSpaceDynamics::TaskSpaceDynamics(const KinematicsSpec& spec,
                                     std::shared_ptr<const pinocchio::Model> model)
    : kin(spec), model_(std::move(model)), data_(std::make_unique<pinocchio::Data>(*model_)) {}

TaskSpaceDynamics::~TaskSpaceDynamics() = default;

Mat6 TaskSpaceDynamics::mass_matrix(const Vec6& x, const Legs& g) {
  const VecX q = kin.configuration(x, g);
  pinocchio::crba(*model_, *data_, q);
  MatX& Mt = data_->M;
  Mt.triangularView<Eigen::StrictlyLower>() = Mt.transpose().triangularView<Eigen::StrictlyLower>();
  const MatX G = kin.velocity_map(x, g);
  return G.transpose().lazyProduct(Mt.lazyProduct(G));
}

Vec6 TaskSpaceDynamics::bias(const Vec6& x, const Vec6& xd, const Legs& g) {
  return wrench_for_acceleration(x, xd, Vec6::Zero(), g);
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
  const Motion m = kin.motion(x, xd, &zero, g);
  pinocchio::crba(*model_, *data_, m.q);
  MatX& Mt = data_->M;
  Mt.triangularView<Eigen::StrictlyLower>() = Mt.transpose().triangularView<Eigen::StrictlyLower>();
  const MatX G = kin.velocity_map(x, g);
  const MatX MtG = Mt.lazyProduct(G);  // small: coefficient-based, no blocking workspace
  const Mat6 M = G.transpose().lazyProduct(MtG);
  const Vec6 C = kin.velocity_map_transpose(x, g, pinocchio::rnea(*model_, *data_, m.q, m.v, m.a));
  const Vec6 rhs = kin.jacobian(x, g).transpose() * tau + Fe - C;
  return M.llt().solve(rhs);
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

// Task-space dynamics of the closed chain (twin of stewart_pin/model/dynamics.py), Eq. 1:
// M(x) x_dd + C(x, x_d) = D(x) tau + Fe with M = G^T M_t G (CRBA), C = G^T rnea(q, v, gamma),
// D = J^T; G = dq/dx from the closed-form kinematics. CRBA and RNEA run on the model of
// merged_universal_joints: the same dynamics with one joint less per leg.
#pragma once

#include <memory>

#include "model.hpp"
#include "plant.hpp"

namespace stewart {

// The same tree with each universal joint written as two revolutes (the first carrying no
// inertia, the second at its origin, about orthogonal axes a1, a2) as one Pinocchio universal
// joint (R = exp(q1 a1) exp(q2 a2)): the same q and v layout, so the same M and RNEA to
// rounding, with six joints fewer for a hexapod (RNEA about a quarter faster). Other joints are
// copied as they are.
std::shared_ptr<const pinocchio::Model> merged_universal_joints(const pinocchio::Model& model);

class TaskSpaceDynamics {
 public:
  // merge: CRBA and RNEA on merged_universal_joints(model) (a plant's many evaluations), or on
  // the model as it is (one linearization: the merge would cost more than it saves)
  TaskSpaceDynamics(const KinematicsSpec& kin, std::shared_ptr<const pinocchio::Model> model,
                    bool merge = true);
  ~TaskSpaceDynamics();
  TaskSpaceDynamics(const TaskSpaceDynamics&) = delete;
  TaskSpaceDynamics& operator=(const TaskSpaceDynamics&) = delete;

  Mat6 mass_matrix(const Vec6& x, const Legs& g);
  // M x_dd + C in one inverse-dynamics pass
  Vec6 wrench_for_acceleration(const Vec6& x, const Vec6& xd, const Vec6& xdd, const Legs& g);
  // tau = D^-1 (M x_dd + C - Fe); false if D has an exactly zero pivot (numpy's LinAlgError)
  bool leg_forces(const Vec6& x, const Vec6& xd, const Vec6& xdd, const Vec6& Fe, Vec6& tau);
  // x_dd = M^-1 (D tau + Fe - C)
  Vec6 tip_acceleration(const Vec6& x, const Vec6& xd, const Vec6& tau, const Vec6& Fe);
  // Eq. 3 at rest at x under tau (twin of dynamics.TaskSpaceDynamics.linearize with
  // velocity=False): M = M(x) and Gbar = d(C(x, 0) - D(x) tau)/dx by central differences of
  // step h, pose perturbations left ones (p + dp, R = exp(dtheta) R)
  void static_linearization(const Vec6& x, const Vec6& tau, double h, Mat6& M, Mat6& Gbar);
  // Eq. 3 at rest at the nominal pose x0 under the holding forces tau0 = D(x0)^-1 C(x0, 0)
  // (what a linear law is built from; twin of dynamics.TaskSpaceDynamics.linearize with
  // velocity=False): M, Gbar as static_linearization, J = J(x0) (D = J^T); false if D has an
  // exactly zero pivot
  bool nominal_linearization(double h, Mat6& M, Mat6& Gbar, Mat6& J, Vec6& tau0);

  const Kinematics kin;

 private:
  Mat6 reduced_mass(const Vec6& x, const Legs& g) const;  // G^T M_t G after crba
  Motion motion_;  // tip_acceleration's joint motion (kept: no allocation per stage)
  std::shared_ptr<const pinocchio::Model> model_;
  std::unique_ptr<pinocchio::Data> data_;
};

// The plant on the task-space reduction (kernel "taskspace").
std::unique_ptr<Plant> make_taskspace_plant(const RobotSpec& spec,
                                            std::shared_ptr<const pinocchio::Model> model,
                                            double dt, double drift_bound);

}  // namespace stewart

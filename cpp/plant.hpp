// The plant: tip acceleration of the closed chain, RK4 with the environment at every stage,
// and the checks that stop a run (twin of stewart_pin/model/plant.py).
#pragma once

#include <memory>

#include "environment.hpp"
#include "model.hpp"

namespace stewart {

// Why a run stopped (bound as _kernel.StopCode; the reason text is written in Python from the
// fields of Stop): the plant's checks, then the sample loop's (simulation.cpp).
enum class StopCode {
  none,
  state_not_finite,
  tau_not_finite,
  out_of_reach,
  closure_drift,
  singular,
  row_not_finite,     // a logged value is not finite
  controller_failed,  // the law could not give leg forces (CaseOutput::failure says why)
};

// pinocchio::ProximalSettings of the exact plant (mu = 0: an exact KKT solve), as plant.py's
constexpr double kProximalAccuracy = 1e-12;
constexpr double kProximalMu = 0.0;
constexpr int kProximalMaxIter = 1;

struct Stop {
  StopCode code = StopCode::none;
  double residual = 0.0;  // closure_drift: the residual (m)
  Vec6 lengths = Vec6::Zero(), q1 = Vec6::Zero(), q2 = Vec6::Zero();  // out_of_reach
};

class Plant {
 public:
  Plant(const RobotSpec& spec, std::shared_ptr<const pinocchio::Model> model, double dt,
        double drift_bound);
  virtual ~Plant();
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;

  // x_dd = [dv/dt; dw/dt] of the tip under leg forces tau and tip wrench Fe (world axes)
  virtual Vec6 tip_acceleration(const Vec6& x, const Vec6& xd, const Vec6& tau, const Vec6& Fe) = 0;
  // y_dot = [v; theta_dot; x_dd]
  Vec12 derivative(const Vec12& y, const Vec6& tau, const Vec6& Fe);
  // one classic RK4 step, tau held, the environment evaluated at every stage; k1 if known
  Vec12 step(const Vec12& y, const Vec6& tau, const Environment& env, const Vec12* k1);
  // false (and stop filled) if y is not finite, out of reach, or (if closures) drifted
  bool check(const Vec12& y, bool closures, Stop& stop);
  double closure_residual(const VecX& q);

  const Kinematics kin;
  const double dt, drift_bound;

 protected:
  std::shared_ptr<const pinocchio::Model> model_;
  std::unique_ptr<pinocchio::Data> fk_data_;
  std::array<int, 6> frame_leg_, frame_platform_;
  VecX q_check_;  // check()'s configuration (kept: no allocation per step)
};

// The exact plant: pinocchio::constraintDynamics (mu = 0) on the tree with the six closures.
std::unique_ptr<Plant> make_constrained_plant(const RobotSpec& spec,
                                              std::shared_ptr<const pinocchio::Model> model,
                                              double dt, double drift_bound);

}  // namespace stewart

// One whole closed-loop case, the sample loop and its log (twin of stewart_pin/simulation/case.py's
// run_case): the law at the control rate (zero-order hold over `per` RK4 steps), the plant's
// checks, the singular check per sample, and one row of the log per sample.
#pragma once

#include <vector>

#include "laws.hpp"
#include "plant.hpp"

namespace stewart {

constexpr int kColumns = 49;  // simulation.COLUMNS
constexpr double kSingularCondition = 1e6;
constexpr int kRowNotFinite = Stop::singular + 1;  // a stop code: a logged value is not finite
constexpr int kControllerFailed = Stop::singular + 2;  // a stop code: the law failed (Law::failure)

struct CaseSpec {
  RobotSpec plant;     // the actual model
  RobotSpec believed;  // the controller's model (Eq. 9 only)
  int kernel = 0;      // 0: constraintDynamics, 1: task-space reduction
  double dt = 1e-3, drift_bound = 1e-9;
  int per = 1, n = 0, closure_check_every = 10;
  Vec12 y0 = Vec12::Zero();
  LawState state0;     // the law's starting state (Eq. 13's integral and filter, Eq. 9 FK's pose)
  LawConstants law;
  Environment env;
  Vec6 Mx = Vec6::Ones(), Bx = Vec6::Zero(), Kx = Vec6::Zero(), Fd = Vec6::Zero();  // Eq. 4
  // measurement noise, one row per sample: l, ld, Fe, x, xd (6 each; empty: none)
  Eigen::Matrix<double, Eigen::Dynamic, 30, Eigen::RowMajor> noise;
};

using Rows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct CaseOutput {
  Rows rows;      // the log, filled rows only
  int k = 0;      // the last sample index reached (the stop's time is k per dt)
  Stop stop;      // stop.code == Stop::none: the run finished
  LawFailure failure;  // stop.code == kControllerFailed: why
};

CaseOutput run_case(const CaseSpec& spec);
// many cases on `threads` threads (each case has its own Model, Data and settings)
std::vector<CaseOutput> run_cases(const std::vector<CaseSpec>& specs, int threads);

}  // namespace stewart

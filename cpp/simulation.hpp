// One whole closed-loop case, the sample loop and its log (twin of stewart_pin/simulation/case.py's
// run_case): the law at the control rate (zero-order hold over `per` RK4 steps), the plant's
// checks, the singular check per sample, and one row of the log per sample.
#pragma once

#include <memory>
#include <vector>

#include "actuation.hpp"
#include "laws.hpp"
#include "plant.hpp"
#include "sensing.hpp"

namespace stewart {

// The log's layout (stewart_pin/columns.py): the first column of each group, and the count
// (bound as _kernel.COLUMNS and _kernel.COLUMN_OFFSETS; kernel.py checks them at import).
namespace column {
constexpr int time = 0, pose = 1, twist = 7, leg_lengths = 13, leg_rates = 19, leg_forces = 25,
              wrench = 31, stiffness = 37, impedance_error = 43;
// appended when CaseSpec.signals: the measured wrench, the applied leg forces
constexpr int measured_wrench = 49, applied_forces = 55;
}  // namespace column
constexpr int kColumns = 49;
constexpr int kSignalColumns = 12;          // columns.py's SIGNAL_COLUMNS
constexpr double kSingularCondition = 1e6;  // case.py's SINGULAR_CONDITION (checked at import)
constexpr int kNoiseColumns = 30;           // the noise rows: l, ld, Fe, x, xd (6 each)

// How the plant's acceleration is computed (bound as _kernel.Kernel; kernel.py's KERNELS).
enum class Kernel { pinocchio, taskspace };

struct CaseSpec {
  RobotSpec plant;     // the actual model
  RobotSpec believed;  // the controller's model (Eq. 9 only)
  Kernel kernel = Kernel::pinocchio;  // constraintDynamics, or the task-space reduction
  double dt = 1e-3, drift_bound = 1e-9;
  int per = 1, n = 0, closure_check_every = 10;
  Vec12 y0 = Vec12::Zero();
  LawState state0;     // the law's starting state (Eq. 13's integral and filter, Eq. 9 FK's pose)
  LawConstants law;
  std::shared_ptr<ExternalStep> python_step;  // LawKind::python: the law's step (a Python callable)
  Environment env;
  Vec6 Mx = Vec6::Ones(), Bx = Vec6::Zero(), Kx = Vec6::Zero(), Fd = Vec6::Zero();  // Eq. 4
  // measurement noise, one row per sample: l, ld, Fe, x, xd (6 each; empty: none)
  Eigen::Matrix<double, Eigen::Dynamic, kNoiseColumns, Eigen::RowMajor> noise;
  // the sensing and actuation models (sensing.hpp, actuation.hpp; off by default) and whether
  // the log has their kSignalColumns
  SensingSpec sensing;
  ActuationSpec actuation;
  bool signals = false;
};

using Rows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct CaseOutput {
  Rows rows;      // the log, filled rows only
  int k = 0;      // the last sample index reached (the stop's time is k per dt)
  Stop stop;      // stop.code == StopCode::none: the run finished
  LawFailure failure;  // stop.code == StopCode::controller_failed: why
  Rows6 force_filter, delay_line, lag;  // the sensing and actuation state before the last sample
};

// std::invalid_argument ("CaseSpec.<field>: ...", Python's ValueError) unless every field of
// the spec is usable: sizes, indices, kinds, finite values (the models are checked on loading;
// the law's gains may overflow, see validate_law)
void validate(const CaseSpec& spec);
// the plant of a kernel (std::invalid_argument for a kernel outside Kernel)
std::unique_ptr<Plant> make_plant(Kernel kernel, const RobotSpec& robot,
                                  std::shared_ptr<const pinocchio::Model> model, double dt,
                                  double drift_bound);

CaseOutput run_case(const CaseSpec& spec);  // validates the spec first
// many cases on `threads` worker threads (each case has its own Model, Data and settings); the
// first exception a worker meets is rethrown here once all have stopped
std::vector<CaseOutput> run_cases(const std::vector<CaseSpec>& specs, int threads);

}  // namespace stewart

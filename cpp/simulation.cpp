#include "simulation.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "dynamics.hpp"

namespace stewart {

namespace {

void require(bool ok, const std::string& field, const std::string& what) {
  if (!ok) throw std::invalid_argument("CaseSpec." + field + ": " + what);
}

template <typename T>
bool finite(const T& a) { return a.allFinite(); }

}  // namespace

void validate(const CaseSpec& cs) {
  const int kernel = static_cast<int>(cs.kernel);
  require(kernel >= static_cast<int>(Kernel::pinocchio) && kernel <= static_cast<int>(Kernel::taskspace),
          "kernel", "not a kernel of Kernel (" + std::to_string(kernel) + ")");
  const int env = static_cast<int>(cs.env.kind);
  require(env >= static_cast<int>(EnvironmentKind::spring_damper)
              && env <= static_cast<int>(EnvironmentKind::python),
          "env.kind", "not an environment of EnvironmentKind (" + std::to_string(env) + ")");
  require(finite(cs.env.Ke), "env.Ke", "not finite");
  require(finite(cs.env.Be), "env.Be", "not finite");
  require(finite(cs.env.xe), "env.xe", "not finite");
  require(cs.env.kind != EnvironmentKind::plane || std::abs(cs.env.normal.norm() - 1.0) < 1e-9, "env.normal",
          "must be a unit vector");
  require(finite(cs.env.point) && finite(cs.env.state) && std::isfinite(cs.env.kn) && std::isfinite(cs.env.bn)
              && std::isfinite(cs.env.mu) && cs.env.mu >= 0.0 && std::isfinite(cs.env.kt) && std::isfinite(cs.env.bt),
          "env", "the plane's point, state and coefficients must be finite (friction >= 0)");
  require(cs.env.kind != EnvironmentKind::python || cs.env.external, "env.python",
          "a Python environment needs its callables");
  require(finite(cs.env.external_state), "env.external_state", "not finite");
  require(std::isfinite(cs.dt) && cs.dt > 0.0, "dt", "the integration step must be positive");
  require(cs.drift_bound > 0.0, "drift_bound", "must be positive");
  require(cs.per >= 1, "per", "steps per sample must be at least 1");
  require(cs.n >= 0, "n", "the number of samples must not be negative");
  require(cs.closure_check_every >= 1, "closure_check_every", "must be at least 1");
  require(finite(cs.y0), "y0", "the start state is not finite");
  require(finite(cs.state0.integral) && finite(cs.state0.ld_prev) && finite(cs.state0.ldd_prev)
              && finite(cs.state0.pose),
          "state0", "the law's start state is not finite");
  validate(cs.law, "CaseSpec.law.");  // the law's settings, per kind (laws.hpp)
  require(cs.law.kind != LawKind::python || cs.python_step, "python_step", "a Python law needs its step");
  require(finite(cs.Mx), "Mx", "Eq. 4's Mx is not finite");
  require(finite(cs.Bx), "Bx", "Eq. 4's Bx is not finite");
  require(finite(cs.Kx), "Kx", "Eq. 4's Kx is not finite");
  require(finite(cs.Fd), "Fd", "the desired wrench is not finite");
  require(cs.noise.rows() == 0 || cs.noise.rows() == static_cast<Eigen::Index>(cs.n) + 1, "noise",
          std::to_string(cs.noise.rows()) + " rows, expected 0 or samples + 1 = " + std::to_string(cs.n + 1));
  require(finite(cs.noise), "noise", "a value is not finite");
  require(finite(cs.sensing.force_bias), "sensing.force_bias", "not finite");
  require(cs.sensing.force_pole >= 0.0 && cs.sensing.force_pole < 1.0, "sensing.force_pole", "must be in [0, 1)");
  require(std::isfinite(cs.sensing.encoder_resolution) && cs.sensing.encoder_resolution >= 0.0,
          "sensing.encoder_resolution", "must be >= 0");
  require(cs.sensing.force_filter0.rows() <= 1 && finite(cs.sensing.force_filter0), "sensing.force_filter0",
          "0 or 1 finite rows");
  require(cs.actuation.delay_samples >= 0, "actuation.delay_samples", "must be >= 0");
  require(!cs.actuation.saturate || (cs.actuation.limits.array() > 0.0).all(), "actuation.limits",
          "must be positive");
  require(cs.actuation.lag_pole >= 0.0 && cs.actuation.lag_pole < 1.0, "actuation.lag_pole", "must be in [0, 1)");
  require((cs.actuation.delay_line0.rows() == 0 || cs.actuation.delay_line0.rows() == cs.actuation.delay_samples)
              && finite(cs.actuation.delay_line0),
          "actuation.delay_line0", "0 or delay_samples finite rows");
  require(cs.actuation.lag0.rows() <= 1 && finite(cs.actuation.lag0), "actuation.lag0", "0 or 1 finite rows");
}

std::unique_ptr<Plant> make_plant(Kernel kernel, const RobotSpec& robot,
                                  std::shared_ptr<const pinocchio::Model> model, double dt,
                                  double drift_bound) {
  switch (kernel) {
    case Kernel::pinocchio: return make_constrained_plant(robot, std::move(model), dt, drift_bound);
    case Kernel::taskspace: return make_taskspace_plant(robot, std::move(model), dt, drift_bound);
  }
  throw std::invalid_argument("kernel: not a kernel of Kernel (" + std::to_string(static_cast<int>(kernel)) + ")");
}

namespace {

// cond_2(J) > 1e6, as numpy's cond. The Frobenius condition number bounds it from above
// (cond_2 <= |J|_F |J^-1|_F): well below the bound, the singular values are not needed.
bool singular(const Mat6& J) {
  const Eigen::PartialPivLU<Mat6> lu(J);
  const double bound = J.norm() * lu.inverse().norm();
  if (std::isfinite(bound) && bound < 0.5 * kSingularCondition) return false;
  const Vec6 sv = Eigen::JacobiSVD<Mat6>(J).singularValues();
  return sv[0] / sv[5] > kSingularCondition;
}

// rows[k] = [t, x, xd, l, ld, tau, Fe, stiffness, Mx x_dd + Bx x_dot + Kx (x - x0) - (Fe - Fd)]
void log_row(Rows& rows, int k, double t, const Vec12& y, const Vec6& l, const Vec6& ld,
             const Vec6& tau, const Vec6& Fe, const Vec6& stiffness, const Vec6& imp_err) {
  auto r = rows.row(k);
  static_assert(column::twist == column::pose + 6 && column::impedance_error + 6 == kColumns,
                "the log's groups are contiguous");
  r[column::time] = t;
  r.segment<12>(column::pose) = y.transpose();  // pose, then twist
  r.segment<6>(column::leg_lengths) = l.transpose();
  r.segment<6>(column::leg_rates) = ld.transpose();
  r.segment<6>(column::leg_forces) = tau.transpose();
  r.segment<6>(column::wrench) = Fe.transpose();
  r.segment<6>(column::stiffness) = stiffness.transpose();
  r.segment<6>(column::impedance_error) = imp_err.transpose();
}

}  // namespace

CaseOutput run_case(const CaseSpec& cs) {
  validate(cs);
  auto model = load_model(cs.plant, "CaseSpec.plant");
  std::unique_ptr<Plant> plant = make_plant(cs.kernel, cs.plant, model, cs.dt, cs.drift_bound);
  std::unique_ptr<TaskSpaceDynamics> believed;
  if (cs.law.kind == LawKind::eq9 || cs.law.kind == LawKind::eq9_fk || cs.law.kind == LawKind::eq9_integral)
    believed = std::make_unique<TaskSpaceDynamics>(cs.believed.kin, load_model(cs.believed, "CaseSpec.believed"));
  Law law(cs.law, std::move(believed), cs.python_step);
  law.start(cs.state0);
  const Kinematics& kin = plant->kin;
  const KinematicsSpec& ks = kin.spec();
  const bool noisy = cs.noise.rows() > 0;
  ForceSensor force_sensor(cs.sensing);  // sensing and actuation (off by default)
  Actuators actuators(cs.actuation);

  CaseOutput out;
  Rows rows(cs.n + 1, kColumns + (cs.signals ? kSignalColumns : 0));
  Vec12 y = cs.y0;
  Vec6 ldd_true = Vec6::Zero();  // the platform starts at rest
  Environment env = cs.env;      // its state (a plane's anchor) advances once per step
  int k = 0;
  for (k = 0; k <= cs.n; ++k) {
    const double t = static_cast<double>(k * cs.per) * cs.dt;
    const Vec6 x = y.head<6>(), xd = y.tail<6>();
    env.now = t;
    const Vec6 Fe = env.wrench(x, xd);
    const Legs g = kin.legs(x);
    const Mat6 J = kin.jacobian(x, g);
    if (singular(J)) {
      out.stop.code = StopCode::singular;
      break;
    }
    const Vec6 l = g.length, ld = J * xd;
    if (cs.signals) {  // the state before this sample (CaseOutput's: before the last one reached)
      out.force_filter = force_sensor.state();
      out.delay_line = actuators.line();
      out.lag = actuators.lag();
    }
    Measurement m{quantize(l, cs.sensing.encoder_resolution), ld, Fe, x, xd, t};
    if (noisy) {
      const auto nz = cs.noise.row(k);
      m.l += nz.segment<6>(0).transpose();
      m.ld += nz.segment<6>(6).transpose();
      m.Fe += nz.segment<6>(12).transpose();
      m.x += nz.segment<6>(18).transpose();
      m.xd += nz.segment<6>(24).transpose();
    }
    m.Fe = force_sensor.read(m.Fe);
    const Vec6 tau_cmd = law(m, ldd_true);
    if (law.failure.code != LawFailureCode::none) {
      out.stop.code = StopCode::controller_failed;
      out.failure = law.failure;
      break;
    }
    if (!tau_cmd.allFinite()) {
      out.stop.code = StopCode::tau_not_finite;
      break;
    }
    const Vec6 tau = actuators.apply(tau_cmd);  // the applied forces
    const Vec12 k1 = plant->derivative(y, tau, Fe);  // its acceleration part is the true x_dd
    const Vec6 imp_err = (cs.Mx.array() * k1.tail<6>().array() + cs.Bx.array() * xd.array()
                          + cs.Kx.array() * (x - ks.x0).array() - (Fe - cs.Fd).array()).matrix();
    log_row(rows, k, t, y, l, ld, tau_cmd, Fe, law.stiffness, imp_err);
    if (cs.signals) {
      rows.row(k).segment<6>(column::measured_wrench) = m.Fe.transpose();
      rows.row(k).segment<6>(column::applied_forces) = tau.transpose();
    }
    if (!rows.row(k).allFinite()) {  // the row is not kept
      out.stop.code = StopCode::row_not_finite;
      break;
    }
    if (k == cs.n) break;
    bool ok = true;
    for (int j = 0; j < cs.per && ok; ++j) {
      env.now = t + j * cs.dt;  // (a Python environment's errors name the step's start)
      y = plant->step(y, tau, env, j == 0 ? &k1 : nullptr);
      ok = plant->check(y, (k * cs.per + j) % cs.closure_check_every == 0, out.stop);
      if (ok) env.advance(y.head<6>(), y.tail<6>());
    }
    if (!ok) break;
    if (cs.law.true_acceleration) {
      const Vec6 xn = y.head<6>(), xdn = y.tail<6>();
      const Vec6 acc = plant->tip_acceleration(xn, xdn, tau, env.wrench(xn, xdn));
      const Motion mn = kin.motion(xn, xdn, &acc, kin.legs(xn));
      for (int i = 0; i < 6; ++i) ldd_true[i] = mn.a[ks.iv[i][2]];
    }
  }
  out.k = k > cs.n ? cs.n : k;
  // a stop before the sample's row was logged keeps rows 0..k-1, a stop in its steps 0..k
  const StopCode code = out.stop.code;
  const bool before_row = code == StopCode::singular || code == StopCode::tau_not_finite
                          || code == StopCode::row_not_finite || code == StopCode::controller_failed;
  const int filled = code == StopCode::none ? cs.n + 1 : (before_row ? k : k + 1);
  out.rows = rows.topRows(filled);
  return out;
}

std::vector<CaseOutput> run_cases(const std::vector<CaseSpec>& specs, int threads) {
  std::vector<CaseOutput> outs(specs.size());
  std::atomic<size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;  // the first exception of a worker, rethrown below
  std::mutex error_mutex;
  auto work = [&]() {
    for (size_t i = next++; i < specs.size() && !failed; i = next++) {
      try {
        outs[i] = run_case(specs[i]);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
    }
  };
  const size_t nt = std::min(static_cast<size_t>(std::max(1, threads)), specs.size());
  std::vector<std::thread> pool;
  for (size_t i = 0; i < nt; ++i) pool.emplace_back(work);
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
  return outs;
}

}  // namespace stewart

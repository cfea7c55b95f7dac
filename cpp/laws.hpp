// The impedance laws, per-sample arithmetic (twin of stewart_pin/control/laws.py, varying_stiffness.py,
// pose_estimation.py and integral.py). The constant matrices are computed in Python
// (stewart_pin.simulation.kernel.law_constants).
#pragma once

#include <limits>
#include <memory>
#include <string>

#include "dynamics.hpp"
#include "types.hpp"

namespace stewart {

// What a controller receives at one sample (Eq. 9 also reads x and xd), at time t (s).
struct Measurement {
  Vec6 l, ld, Fe, x, xd;
  double t = 0.0;
};

// The laws with a twin here (bound as _kernel.LawKind; each Python law's compiled_constants()
// names its kind); python: a law stepped by a Python callable (cpp/python_law.hpp), no twin.
enum class LawKind { eq9, eq10, eq13, eq9_fk, eq10_integral, eq9_integral, python };

// A law's step computed outside this file (LawKind::python: a Python callable, PythonStep of
// cpp/python_law.hpp), called once per control sample: the leg forces tau and the stiffness
// diagonal to log. It may throw: the run stops and the exception leaves run_case as it is.
class ExternalStep {
 public:
  virtual ~ExternalStep() = default;
  virtual void operator()(const Measurement& m, Vec6& tau, Vec6& stiffness) = 0;
};

// Every law's constants (the fields a kind does not read keep their defaults); validate()
// checks those of its kind that are settings.
struct LawConstants {
  LawKind kind = LawKind::eq10;
  Vec6 Mx = Vec6::Ones(), Bx = Vec6::Zero(), Kx = Vec6::Zero(), Fd = Vec6::Zero();
  Vec6 x0 = Vec6::Zero();                   // Eq. 9: the believed nominal pose
  double fk_tol = 1e-13;                    // Eq. 9 on forward kinematics: Newton's stop
  int fk_max_iter = 50;
  // Eq. 10 and Eq. 13 (LinearGains)
  Mat6 Kv = Mat6::Zero(), Kp = Mat6::Zero(), Kf = Mat6::Zero(), P = Mat6::Zero();
  Mat6 Dbar_inv = Mat6::Zero(), J_inv = Mat6::Zero();
  Vec6 tau0 = Vec6::Zero(), l0 = Vec6::Zero();
  // Eq. 13: the error of the reading of Eq. 12, e = Em ldd + Eb ld + Ek dl - Ef dFe (Eq. 11
  // for "leg": Em = Ml, Eb = Bl, Ek = Kl, Ef = J^-T); "projected" has one error, its row first
  // (the other rows zero) and E = diag(U e) with U six ones (scalar_error)
  Mat6 Em = Mat6::Zero(), Eb = Mat6::Zero(), Ek = Mat6::Zero(), Ef = Mat6::Zero();
  bool scalar_error = false;
  Vec6 Gp = Vec6::Zero(), GI = Vec6::Zero();
  double T = 1e-3, b0 = 0.0, b1 = 0.0, a1 = 0.0;  // control period, Tustin filter
  bool true_acceleration = false;
  // Eq. 10 with integral action (eq10_integral): tau = Eq. 10 - KI int e dt, e of Eq. 11
  // (the "leg" reading's Em .. Ef, Gp = GI = 0); Eq. 9 with integral action (eq9_integral):
  // tau = Eq. 9 - KI int e dt, e = Em xdd + Eb xd + Ek (x - x0) - Ef dFe in the measured pose
  // (Em = J^-T Mx, Eb = J^-T Bx, Ek = J^-T Kx, Ef = J^-T), xdd the twist's filtered derivative
  Mat6 KI = Mat6::Zero();
  // Eq. 13 bounded: Kx_hat clipped to [Kx_low, Kx_high] per axis (infinite where off), the
  // integral held where the bound is passed and the error drives further out (anti-windup)
  bool bounded = false;
  Vec6 Kx_low = Vec6::Constant(-std::numeric_limits<double>::infinity());
  Vec6 Kx_high = Vec6::Constant(std::numeric_limits<double>::infinity());
};

// A law's state as the Python twin holds it (a run may start from one).
struct LawState {
  Vec6 integral = Vec6::Zero();  // Eq. 13: the integral of Eq. 12 (projected: [0] only)
  bool has_prev = false;         // Eq. 13: the derivative filter's memory (eq9_integral: of the twist)
  Vec6 ld_prev = Vec6::Zero(), ldd_prev = Vec6::Zero();
  Vec6 pose = Vec6::Zero();      // Eq. 9 on forward kinematics: the last estimate (warm start)
};

// Why a law could not give leg forces (bound as _kernel.LawFailureCode; the Python law raises,
// the texts are kernel.py's).
enum class LawFailureCode { none, fk_singular, fk_not_converged, singular_matrix };

struct LawFailure {
  LawFailureCode code = LawFailureCode::none;
  double residual = 0.0;  // fk_not_converged: the leg-length residual (m)
};

// std::invalid_argument ("<prefix><field>: ...", Python's ValueError) unless the constants'
// settings of c's kind are usable: the kind one of LawKind, Eq. 4's Mx > 0 and finite, Bx, Kx,
// Fd finite, the control period positive, the filter's coefficients, Eq. 12's gains, the
// stiffness bounds and the believed pose of the kinds that read them. The gains are not
// checked: they are results of the controller's own model (an extreme estimate may make them
// overflow; the run then ends as the Python law's does, diverged).
void validate(const LawConstants& c, const std::string& prefix);

class Law {
 public:
  // believed: the controller's own dynamics (Eq. 9 only; may be null for the linear laws);
  // step: the law's step (LawKind::python only)
  Law(const LawConstants& c, std::unique_ptr<TaskSpaceDynamics> believed,
      std::shared_ptr<ExternalStep> step = nullptr);
  // tau for the measurement; ldd_true: the simulator's leg accelerations (Eq. 13 "true").
  // On failure (failure.code not none) the result is NaN and the state unchanged.
  Vec6 operator()(const Measurement& m, const Vec6& ldd_true);
  void start(const LawState& state);
  Vec6 stiffness;  // the stiffness diagonal used at the last sample (Kx, or Eq. 12's Kx_hat)
  LawFailure failure;

 private:
  Vec6 linear(const Measurement& m, const Mat6& Kp) const;  // Eq. 10 with gain Kp
  Vec6 varying_stiffness(const Measurement& m, const Vec6& ldd_true);  // Eq. 11-14
  Vec6 unbounded_stiffness(const Vec6& e, const Vec6& integral) const;  // Eq. 12
  Vec6 held_integral(const Vec6& e, const Vec6& integral_new) const;   // anti-windup
  Vec6 nonlinear(const Vec6& x, const Vec6& xd, const Vec6& Fe);       // Eq. 9
  Vec6 estimated_pose(const Measurement& m);                           // Eq. 9 on FK
  Vec6 integral_action(const Measurement& m, const Vec6& ldd_true);    // Eq. 10 + integral
  Vec6 pose_integral_action(const Measurement& m);                     // Eq. 9 + integral
  Vec6 external(const Measurement& m);                                 // LawKind::python
  LawConstants c_;
  std::unique_ptr<TaskSpaceDynamics> dyn_;
  std::shared_ptr<ExternalStep> step_;
  LawState s_;
};

}  // namespace stewart

// The paper's three impedance laws, per-sample arithmetic (twin of stewart_pin/laws.py).
// The constant matrices are computed in Python (stewart_pin.kernel.law_constants).
#pragma once

#include <memory>

#include "dynamics.hpp"
#include "types.hpp"

namespace stewart {

// What a controller receives at one sample (Eq. 9 also reads x and xd).
struct Measurement {
  Vec6 l, ld, Fe, x, xd;
};

struct LawConstants {
  enum Kind { eq9 = 0, eq10 = 1, eq13 = 2 };
  int kind = eq10;
  Vec6 Mx = Vec6::Ones(), Bx = Vec6::Zero(), Kx = Vec6::Zero(), Fd = Vec6::Zero();
  Vec6 x0 = Vec6::Zero();                   // Eq. 9: the believed nominal pose
  // Eq. 10 and Eq. 13 (LinearGains)
  Mat6 Kv = Mat6::Zero(), Kp = Mat6::Zero(), Kf = Mat6::Zero(), P = Mat6::Zero();
  Mat6 Dbar_inv = Mat6::Zero(), J_inv = Mat6::Zero();
  Vec6 tau0 = Vec6::Zero(), l0 = Vec6::Zero();
  // Eq. 13 (Eq. 8, 11, 12, the Tustin filter)
  Mat6 Ml = Mat6::Zero(), Bl = Mat6::Zero(), Kl = Mat6::Zero(), JinvT = Mat6::Zero();
  Vec6 Gp = Vec6::Zero(), GI = Vec6::Zero();
  double T = 1e-3, b0 = 0.0, b1 = 0.0, a1 = 0.0;
  bool true_acceleration = false;
};

class Law {
 public:
  // believed: the controller's own dynamics (Eq. 9 only; may be null for the linear laws)
  Law(const LawConstants& c, std::unique_ptr<TaskSpaceDynamics> believed);
  // tau for the measurement; ldd_true: the simulator's leg accelerations (Eq. 13 "true")
  Vec6 operator()(const Measurement& m, const Vec6& ldd_true);
  // start from a state of the Python twin (Eq. 13: integral, derivative filter memory)
  void start(const Vec6& integral0, bool has_prev, const Vec6& ld_prev, const Vec6& ldd_prev);
  Vec6 stiffness;  // the stiffness diagonal used at the last sample (Kx, or Eq. 12's Kx_hat)
  Vec6 integral = Vec6::Zero();  // Eq. 12's integral of the impedance error

 private:
  Vec6 linear(const Measurement& m, const Mat6& Kp) const;  // Eq. 10 with gain Kp
  LawConstants c_;
  std::unique_ptr<TaskSpaceDynamics> dyn_;
  bool has_prev_ = false;
  Vec6 ld_prev_ = Vec6::Zero(), ldd_prev_ = Vec6::Zero();
};

}  // namespace stewart

#include "laws.hpp"

namespace stewart {

Law::Law(const LawConstants& c, std::unique_ptr<TaskSpaceDynamics> believed)
    : stiffness(c.Kx), c_(c), dyn_(std::move(believed)) {}

void Law::start(const Vec6& integral0, bool has_prev, const Vec6& ld_prev, const Vec6& ldd_prev) {
  integral = integral0;
  has_prev_ = has_prev;
  ld_prev_ = ld_prev;
  ldd_prev_ = ldd_prev;
}

// Eq. 10: tau = Kv dl_dot + Kp dl + Kf dFe - Dbar^-1 Fe + tau0
Vec6 Law::linear(const Measurement& m, const Mat6& Kp) const {
  return c_.Kv * m.ld + Kp * (m.l - c_.l0) + c_.Kf * (m.Fe - c_.Fd) - c_.Dbar_inv * m.Fe + c_.tau0;
}

Vec6 Law::operator()(const Measurement& m, const Vec6& ldd_true) {
  if (c_.kind == LawConstants::eq9) {
    // Eq. 9: the desired tip acceleration, then one closed-chain inverse dynamics pass
    const Vec6 dx = m.x - c_.x0;
    const Vec6 xdd = ((m.Fe - c_.Fd).array() - c_.Bx.array() * m.xd.array() - c_.Kx.array() * dx.array())
                     / c_.Mx.array();
    return dyn_->leg_forces(m.x, m.xd, xdd, m.Fe);
  }
  if (c_.kind == LawConstants::eq10) return linear(m, c_.Kp);
  // one Tustin step of H(s) = wc s / (s + wc) on the measured leg rates (its memory runs
  // with the simulator's accelerations too, as in the Python law's state)
  const Vec6 prev = has_prev_ ? ld_prev_ : m.ld;
  const Vec6 ldd_filtered = c_.b0 * m.ld + c_.b1 * prev - c_.a1 * ldd_prev_;
  const Vec6 ldd = c_.true_acceleration ? ldd_true : ldd_filtered;
  // Eq. 11: e = Ml dl_dd + Bl dl_d + Kl dl - J^-T dFe
  const Vec6 e = c_.Ml * ldd + c_.Bl * m.ld + c_.Kl * (m.l - c_.l0) - c_.JinvT * (m.Fe - c_.Fd);
  const Vec6 integral_new = integral + e * c_.T;
  // Eq. 12: Kx_hat = Kx (1 + Gp e + GI int e dt); Eq. 14: Kp_hat = P - Kf diag(Kx_hat) J^-1
  const Vec6 Kx_hat = (c_.Kx.array() * (1.0 + c_.Gp.array() * e.array() + c_.GI.array() * integral_new.array()))
                          .matrix();
  const Mat6 Kp_hat = c_.P - c_.Kf * (Kx_hat.asDiagonal() * c_.J_inv);
  const Vec6 tau = linear(m, Kp_hat);
  stiffness = Kx_hat;
  integral = integral_new;
  ld_prev_ = m.ld;
  ldd_prev_ = ldd_filtered;
  has_prev_ = true;
  return tau;
}

}  // namespace stewart

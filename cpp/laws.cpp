#include "laws.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "solve.hpp"

namespace stewart {

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

void require(bool ok, const std::string& prefix, const std::string& field, const std::string& what) {
  if (!ok) throw std::invalid_argument(prefix + field + ": " + what);
}

bool reads_pose(LawKind k) { return k == LawKind::eq9 || k == LawKind::eq9_fk || k == LawKind::eq9_integral; }

bool filters(LawKind k) { return k == LawKind::eq13 || k == LawKind::eq10_integral || k == LawKind::eq9_integral; }

}  // namespace

void validate(const LawConstants& c, const std::string& prefix) {
  const int kind = static_cast<int>(c.kind);
  require(kind >= static_cast<int>(LawKind::eq9) && kind <= static_cast<int>(LawKind::python), prefix, "kind",
          "not a law of LawKind (" + std::to_string(kind) + ")");
  // Eq. 4, which every law reads (Eq. 9 and Eq. 10's gains divide by Mx)
  require(c.Mx.allFinite() && (c.Mx.array() > 0.0).all(), prefix, "Mx",
          "Eq. 4's inertia must be positive and finite on every axis");
  require(c.Bx.allFinite(), prefix, "Bx", "Eq. 4's damping is not finite");
  require(c.Kx.allFinite(), prefix, "Kx", "Eq. 4's stiffness is not finite");
  require(c.Fd.allFinite(), prefix, "Fd", "the desired wrench is not finite");
  require(std::isfinite(c.fk_tol) && c.fk_tol > 0.0, prefix, "fk_tol", "must be positive");
  require(c.fk_max_iter >= 1, prefix, "fk_max_iter", "must be at least 1");
  require(std::isfinite(c.T) && c.T > 0.0, prefix, "T", "the control period must be positive");
  if (reads_pose(c.kind)) require(c.x0.allFinite(), prefix, "x0", "the believed nominal pose is not finite");
  if (filters(c.kind)) {
    require(std::isfinite(c.b0) && std::isfinite(c.b1) && std::isfinite(c.a1), prefix, "b0",
            "the derivative filter's coefficients (b0, b1, a1) are not finite");
    require(c.Gp.allFinite() && c.GI.allFinite(), prefix, "Gp", "Eq. 12's gains (Gp, GI) are not finite");
  }
  require(c.kind != LawKind::eq10_integral || (c.Gp.isZero(0.0) && c.GI.isZero(0.0)), prefix, "Gp",
          "Eq. 10 with integral action keeps Kx: Gp and GI must be zero");
  require(c.kind != LawKind::eq9_integral || !c.true_acceleration, prefix, "true_acceleration",
          "Eq. 9 with integral action takes the filtered derivative of the measured twist");
  require(!c.bounded || (c.Kx_low.array() <= c.Kx_high.array()).all(), prefix, "Kx_low",
          "the stiffness bounds must have Kx_low <= Kx_high");
}

Law::Law(const LawConstants& c, std::unique_ptr<TaskSpaceDynamics> believed, std::shared_ptr<ExternalStep> step)
    : stiffness(c.Kx), c_(c), dyn_(std::move(believed)), step_(std::move(step)) {
  s_.pose = c.x0;
}

void Law::start(const LawState& state) { s_ = state; }

// Eq. 10: tau = Kv dl_dot + Kp dl + Kf dFe - Dbar^-1 Fe + tau0
Vec6 Law::linear(const Measurement& m, const Mat6& Kp) const {
  return c_.Kv * m.ld + Kp * (m.l - c_.l0) + c_.Kf * (m.Fe - c_.Fd) - c_.Dbar_inv * m.Fe + c_.tau0;
}

// Eq. 9: the desired tip acceleration, then one closed-chain inverse dynamics pass
Vec6 Law::nonlinear(const Vec6& x, const Vec6& xd, const Vec6& Fe) {
  const Vec6 dx = x - c_.x0;
  const Vec6 xdd = ((Fe - c_.Fd).array() - c_.Bx.array() * xd.array() - c_.Kx.array() * dx.array())
                   / c_.Mx.array();
  Vec6 tau;
  if (!dyn_->leg_forces(x, xd, xdd, Fe, tau)) {
    failure.code = LawFailureCode::singular_matrix;
    return Vec6::Constant(kNaN);
  }
  return tau;
}

// Eq. 9 on the pose from Newton's forward kinematics (warm-started from the last estimate)
// and the twist J(x_hat)^-1 l_dot, both with the controller's own kinematics
Vec6 Law::estimated_pose(const Measurement& m) {
  Vec6 x = s_.pose;
  const int fk = dyn_->kin.forward(m.l, x, c_.fk_tol, c_.fk_max_iter, failure.residual);
  if (fk != Kinematics::fk_converged) {
    failure.code = fk == Kinematics::fk_singular ? LawFailureCode::fk_singular : LawFailureCode::fk_not_converged;
    return Vec6::Constant(kNaN);
  }
  Vec6 xd;
  if (!solve6(dyn_->kin.jacobian(x, dyn_->kin.legs(x)), m.ld, xd)) {
    failure.code = LawFailureCode::singular_matrix;
    return Vec6::Constant(kNaN);
  }
  const Vec6 tau = nonlinear(x, xd, m.Fe);
  if (failure.code == LawFailureCode::none) s_.pose = x;
  return tau;
}

// Eq. 12 before the bounds: Kx_hat = Kx (1 + Gp U e + GI U int e dt), E = diag(U e) the error
// itself, or (projected) its one component on every axis
Vec6 Law::unbounded_stiffness(const Vec6& e, const Vec6& integral) const {
  const Vec6 Ue = c_.scalar_error ? Vec6::Constant(e[0]) : e;
  const Vec6 Uint = c_.scalar_error ? Vec6::Constant(integral[0]) : integral;
  return (c_.Kx.array() * (1.0 + c_.Gp.array() * Ue.array() + c_.GI.array() * Uint.array())).matrix();
}

// Anti-windup by conditional integration: an integral coordinate keeps its last value where an
// axis it feeds is beyond its bound with integral_new and the error drives it further out
Vec6 Law::held_integral(const Vec6& e, const Vec6& integral_new) const {
  const Vec6 Ue = c_.scalar_error ? Vec6::Constant(e[0]) : e;
  const Vec6 K = unbounded_stiffness(e, integral_new);
  const Vec6 push = (c_.Kx.array() * c_.GI.array() * Ue.array()).matrix();
  Vec6 out = integral_new;
  bool any = false;
  for (int i = 0; i < 6; ++i) {
    const bool held = (K[i] > c_.Kx_high[i] && push[i] > 0.0) || (K[i] < c_.Kx_low[i] && push[i] < 0.0);
    any = any || held;
    if (held && !c_.scalar_error) out[i] = s_.integral[i];
  }
  if (c_.scalar_error && any) out[0] = s_.integral[0];
  return out;
}

// Eq. 11-14 on one sample: the filter (or the simulator's ldd_true), the reading's error, the
// integral (rectangle rule, this sample included), Kx_hat, Kp_hat, Eq. 10
Vec6 Law::varying_stiffness(const Measurement& m, const Vec6& ldd_true) {
  // one Tustin step of H(s) = wc s / (s + wc) on the measured leg rates (its memory runs
  // with the simulator's accelerations too, as in the Python law's state)
  const Vec6 prev = s_.has_prev ? s_.ld_prev : m.ld;
  const Vec6 ldd_filtered = c_.b0 * m.ld + c_.b1 * prev - c_.a1 * s_.ldd_prev;
  const Vec6 ldd = c_.true_acceleration ? ldd_true : ldd_filtered;
  const Vec6 e = c_.Em * ldd + c_.Eb * m.ld + c_.Ek * (m.l - c_.l0) - c_.Ef * (m.Fe - c_.Fd);
  Vec6 integral_new = s_.integral + e * c_.T;
  if (c_.bounded) integral_new = held_integral(e, integral_new);
  Vec6 Kx_hat = unbounded_stiffness(e, integral_new);
  if (c_.bounded) Kx_hat = Kx_hat.cwiseMax(c_.Kx_low).cwiseMin(c_.Kx_high);
  // Eq. 14: Kp_hat = P - Kf diag(Kx_hat) J^-1
  const Mat6 Kp_hat = c_.P - c_.Kf * (Kx_hat.asDiagonal() * c_.J_inv);
  const Vec6 tau = linear(m, Kp_hat);
  stiffness = Kx_hat;
  s_.integral = integral_new;
  s_.ld_prev = m.ld;
  s_.ldd_prev = ldd_filtered;
  s_.has_prev = true;
  return tau;
}

// Eq. 10 with integral action on Eq. 11's error: Eq. 13's sample with Gp = GI = 0 (Kx_hat = Kx,
// so Eq. 10's own gain) gives Eq. 10's tau and the integral of e (rectangle rule, this sample
// included); then tau - KI int e dt
Vec6 Law::integral_action(const Measurement& m, const Vec6& ldd_true) {
  const Vec6 tau = varying_stiffness(m, ldd_true);
  return tau - c_.KI * s_.integral;
}

// Eq. 9 with integral action on the impedance error in the measured pose: one Tustin step of
// the twist's derivative (its memory in ld_prev, ldd_prev), e = J^-T (Mx xdd + Bx xd + Kx dx -
// dFe), its integral (rectangle rule, this sample included); then Eq. 9's tau - KI int e dt
Vec6 Law::pose_integral_action(const Measurement& m) {
  const Vec6 prev = s_.has_prev ? s_.ld_prev : m.xd;
  const Vec6 xdd = c_.b0 * m.xd + c_.b1 * prev - c_.a1 * s_.ldd_prev;
  const Vec6 e = c_.Em * xdd + c_.Eb * m.xd + c_.Ek * (m.x - c_.x0) - c_.Ef * (m.Fe - c_.Fd);
  const Vec6 integral = s_.integral + e * c_.T;
  const Vec6 tau = nonlinear(m.x, m.xd, m.Fe);
  if (failure.code != LawFailureCode::none) return tau;
  s_.integral = integral;
  s_.ld_prev = m.xd;
  s_.ldd_prev = xdd;
  s_.has_prev = true;
  return tau - c_.KI * integral;
}

// A law stepped outside (a Python callable): its leg forces and the stiffness it reports
Vec6 Law::external(const Measurement& m) {
  if (!step_) throw std::invalid_argument("LawConstants.kind python: no step to call");  // validate() rejects it first
  Vec6 tau = Vec6::Constant(kNaN);
  (*step_)(m, tau, stiffness);
  return tau;
}

Vec6 Law::operator()(const Measurement& m, const Vec6& ldd_true) {
  switch (c_.kind) {
    case LawKind::eq9: return nonlinear(m.x, m.xd, m.Fe);
    case LawKind::eq9_fk: return estimated_pose(m);
    case LawKind::eq10: return linear(m, c_.Kp);
    case LawKind::eq13: return varying_stiffness(m, ldd_true);
    case LawKind::eq10_integral: return integral_action(m, ldd_true);
    case LawKind::eq9_integral: return pose_integral_action(m);
    case LawKind::python: return external(m);
  }
  throw std::invalid_argument("LawConstants.kind: not a law of LawKind");  // validate() rejects it first
}

}  // namespace stewart

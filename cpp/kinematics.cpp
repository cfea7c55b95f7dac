#include "kinematics.hpp"

#include <algorithm>
#include <cmath>

#include <pinocchio/spatial.hpp>

#include "solve.hpp"

namespace stewart {

namespace {
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return Vec3(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]);
}

// joint rates (or accelerations) of one leg from the rate of its leg vector (orthogonal columns)
inline Vec3 joint_rates(const Vec3& d, double length, const Vec3& dd) {
  const double h2 = d[1] * d[1] + d[2] * d[2];
  const double h = std::sqrt(h2);
  const double l2 = length * length;
  return Vec3((d[1] * dd[2] - d[2] * dd[1]) / h2,
              (h * dd[0] - d[0] * (d[1] * dd[1] + d[2] * dd[2]) / h) / l2,
              (d[0] * dd[0] + d[1] * dd[1] + d[2] * dd[2]) / length);
}
// max |r_i|, NaN if any r_i is NaN (numpy's max)
inline double max_abs(const Vec6& r) {
  double worst = 0.0;
  for (int i = 0; i < 6; ++i) {
    if (std::isnan(r[i])) return r[i];
    worst = std::max(worst, std::abs(r[i]));
  }
  return worst;
}
}  // namespace

Vec3 rotation_vector_rate(const Vec3& theta, const Vec3& omega) {
  const double angle = std::sqrt(theta.dot(theta));
  const Mat3 k = skew(theta);
  double coef;
  if (angle < 1e-6)
    coef = 1.0 / 12.0;
  else
    coef = 1.0 / (angle * angle) - (1.0 + std::cos(angle)) / (2.0 * angle * std::sin(angle));
  return omega - 0.5 * (k * omega) + coef * (k * (k * omega));
}

Legs Kinematics::legs(const Vec6& x) const {
  Legs g;
  const Vec3 theta = x.tail<3>();
  g.R_j = pinocchio::exp3(theta) * k_.R_ff0;
  g.p_j = x.head<3>() - g.R_j * k_.r_tip;
  for (int i = 0; i < 6; ++i) {
    g.c.col(i) = g.R_j * k_.bT.col(i) + g.p_j;
    g.d.col(i) = k_.Ru[i].transpose() * (g.c.col(i) - k_.aT.col(i));
    const Vec3 di = g.d.col(i);
    g.length[i] = std::sqrt(di[0] * di[0] + di[1] * di[1] + di[2] * di[2]);
  }
  return g;
}

VecX Kinematics::configuration(const Vec6& x, const Legs& g) const {
  VecX q;
  configuration(x, g, q);
  return q;
}

void Kinematics::configuration(const Vec6& x, const Legs& g, VecX& q) const {
  q.setZero(k_.nq);
  for (int i = 0; i < 6; ++i) {
    const Vec3 d = g.d.col(i);
    q[k_.iq[i][0]] = std::atan2(-d[1], d[2]);
    q[k_.iq[i][1]] = std::atan2(d[0], std::sqrt(d[1] * d[1] + d[2] * d[2]));
    q[k_.iq[i][2]] = g.length[i] - k_.s[i];
  }
  q.segment<3>(k_.iq_ff) = k_.R_ff0.transpose() * (g.p_j - k_.t_ff0);
  const Vec3 phi = k_.R_ff0.transpose() * Vec3(x.tail<3>());
  const double angle = std::sqrt(phi.dot(phi));
  const double half = angle > 1e-8 ? std::sin(0.5 * angle) / angle : 0.5 - angle * angle / 48.0;
  q.segment<3>(k_.iq_ff + 3) = half * phi;
  q[k_.iq_ff + 6] = std::cos(0.5 * angle);
}

Mat6 Kinematics::jacobian(const Vec6& x, const Legs& g) const {
  Mat6 J;
  const Vec3 p = x.head<3>();
  for (int i = 0; i < 6; ++i) {
    const Vec3 u = (g.c.col(i) - k_.aT.col(i)) / g.length[i];
    J.row(i).head<3>() = u.transpose();
    J.row(i).tail<3>() = cross(g.c.col(i) - p, u).transpose();
  }
  return J;
}

void Kinematics::velocities(const Vec6& x, const Vec6& xd, const Legs& g, VecX& v,
                            std::array<Vec3, 6>* qd_out) const {
  const Vec3 p = x.head<3>(), vt = xd.head<3>(), w = xd.tail<3>();
  const Mat3 Sw = skew(w);
  v.setZero(k_.nv);
  for (int i = 0; i < 6; ++i) {
    const Vec3 r = g.c.col(i) - p;
    const Vec3 ddot = k_.Ru[i].transpose() * (vt + Sw * r);
    const Vec3 qd = joint_rates(g.d.col(i), g.length[i], ddot);
    for (int j = 0; j < 3; ++j) v[k_.iv[i][j]] = qd[j];
    if (qd_out) (*qd_out)[i] = qd;
  }
  const Vec3 r_tw = g.R_j * k_.r_tip;
  v.segment<3>(k_.iv_ff) = g.R_j.transpose() * (vt - Sw * r_tw);
  v.segment<3>(k_.iv_ff + 3) = g.R_j.transpose() * w;
}

Motion Kinematics::motion(const Vec6& x, const Vec6& xd, const Vec6* xdd, const Legs& g) const {
  Motion m;
  motion(x, xd, xdd, g, m);
  return m;
}

void Kinematics::motion(const Vec6& x, const Vec6& xd, const Vec6* xdd, const Legs& g, Motion& m) const {
  configuration(x, g, m.q);
  m.R_j = g.R_j;
  std::array<Vec3, 6> qd;
  velocities(x, xd, g, m.v, &qd);
  if (xdd == nullptr) return;

  const Vec3 p = x.head<3>(), w = xd.tail<3>();
  const Mat3 Sw = skew(w);
  const Vec3 r_tw = g.R_j * k_.r_tip;
  const Vec3 v_l = m.v.segment<3>(k_.iv_ff), w_l = m.v.segment<3>(k_.iv_ff + 3);
  const Vec3 acc_lin = xdd->head<3>(), alpha = xdd->tail<3>();
  const Mat3 Sa = skew(alpha);
  const Mat3 A = Sa + Sw * Sw;
  m.a.setZero(k_.nv);
  for (int i = 0; i < 6; ++i) {
    const Vec3 d = g.d.col(i);
    const Vec3 r = g.c.col(i) - p;
    const Vec3 dddot = k_.Ru[i].transpose() * (acc_lin + A * r);
    const double h = std::sqrt(d[1] * d[1] + d[2] * d[2]);
    const double cq1 = d[2] / h, sq1 = -d[1] / h;
    const Vec3 w_leg(qd[i][0], qd[i][1] * cq1, qd[i][1] * sq1);
    const Vec3 wxd = cross(w_leg, d);
    const Vec3 bias = cross(qd[i][0] * qd[i][1] * Vec3(0.0, -sq1, cq1), d) + cross(w_leg, wxd)
                      + (2.0 * qd[i][2] / g.length[i]) * wxd;
    const Vec3 qdd = joint_rates(d, g.length[i], dddot - bias);
    for (int j = 0; j < 3; ++j) m.a[k_.iv[i][j]] = qdd[j];
  }
  const Vec3 a_j = acc_lin - A * r_tw;
  m.a.segment<3>(k_.iv_ff) = g.R_j.transpose() * a_j - skew(w_l) * v_l;
  m.a.segment<3>(k_.iv_ff + 3) = g.R_j.transpose() * alpha;
}

Mat3 Kinematics::leg_rate_map(const Legs& g, int i) const {
  const Vec3 d = g.d.col(i);
  const double h2 = d[1] * d[1] + d[2] * d[2];
  const double h = std::sqrt(h2);
  const double l2 = g.length[i] * g.length[i];
  Mat3 W;  // joint rates = W d_dot (joint_rates above)
  W << 0.0, -d[2] / h2, d[1] / h2,
       h / l2, -d[0] * d[1] / (h * l2), -d[0] * d[2] / (h * l2),
       d[0] / g.length[i], d[1] / g.length[i], d[2] / g.length[i];
  return W * k_.Ru[i].transpose();
}

Vec6 Kinematics::velocity_map_transpose(const Vec6& x, const Legs& g, const VecX& y) const {
  const Vec3 p = x.head<3>();
  Vec3 force = Vec3::Zero(), moment = Vec3::Zero();
  for (int i = 0; i < 6; ++i) {
    const Vec3 d = g.d.col(i);
    const double h2 = d[1] * d[1] + d[2] * d[2];
    const double h = std::sqrt(h2);
    const double l2 = g.length[i] * g.length[i];
    const double len = g.length[i];
    const double y1 = y[k_.iv[i][0]], y2 = y[k_.iv[i][1]], y3 = y[k_.iv[i][2]];
    const Vec3 gi(y2 * h / l2 + y3 * d[0] / len,
                  -y1 * d[2] / h2 - y2 * d[0] * d[1] / (h * l2) + y3 * d[1] / len,
                  y1 * d[1] / h2 - y2 * d[0] * d[2] / (h * l2) + y3 * d[2] / len);
    const Vec3 f = k_.Ru[i] * gi;
    force += f;
    moment += cross(g.c.col(i) - p, f);
  }
  const Vec3 f_ff = g.R_j * y.segment<3>(k_.iv_ff);
  const Vec3 r_tw = g.R_j * k_.r_tip;
  Vec6 out;
  out.head<3>() = force + f_ff;
  out.tail<3>() = moment + g.R_j * y.segment<3>(k_.iv_ff + 3) - skew(r_tw) * f_ff;
  return out;
}

int Kinematics::forward(const Vec6& lengths, Vec6& x, double tol, int max_iter, double& residual) const {
  for (int it = 0; it < max_iter; ++it) {
    const Legs g = legs(x);
    const Vec6 r = lengths - g.length;
    if (max_abs(r) <= tol) return fk_converged;
    Vec6 step;
    if (!solve6(jacobian(x, g), r, step)) return fk_singular;
    x.head<3>() += step.head<3>();
    const Vec3 w = step.tail<3>(), theta = x.tail<3>();
    x.tail<3>() = pinocchio::log3(Mat3(pinocchio::exp3(w) * pinocchio::exp3(theta)));
    if (!x.allFinite()) break;
  }
  residual = max_abs(lengths - legs(x).length);
  return fk_not_converged;
}

}  // namespace stewart

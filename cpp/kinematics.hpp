// Closed-form kinematics of the 6-UPS chain (twin of stewart_pin/model/kinematics.py).
//
// Tip pose x = [p; theta] (world axes, rotation vector from the nominal orientation), twist
// xd = [v; w], acceleration xdd. Leg k: base anchor a_k, universal frame Ru_k, platform anchor
// b_k (platform joint frame), leg vector in universal axes d = Ru^T (c - a) with
// c = p_j + R_j b; q1 = atan2(-d_y, d_z), q2 = atan2(d_x, |d_yz|), q3 = |d| - s.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "types.hpp"

namespace stewart {

// The constant arrays of stewart_pin.model.kinematics.Kinematics, as they cross from Python.
struct KinematicsSpec {
  int nq = 0, nv = 0;
  Mat36 aT = Mat36::Zero();    // base anchors (world)
  std::array<Mat3, 6> Ru{};    // universal joint frame rotations
  Vec6 s = Vec6::Zero();       // prismatic offsets (nominal leg lengths)
  Mat36 bT = Mat36::Zero();    // platform anchors (platform joint frame)
  std::array<std::array<int, 3>, 6> iq{}, iv{};  // q / v indices of (u1, u2, prismatic)
  int iq_ff = 0, iv_ff = 0;    // free-flyer q / v index
  Mat3 R_ff0 = Mat3::Identity();
  Vec3 t_ff0 = Vec3::Zero();
  Vec3 r_tip = Vec3::Zero();   // tip frame origin in the platform joint frame
  Vec6 x0 = Vec6::Zero();      // nominal tip pose
  Eigen::Matrix<double, 6, 2> stroke = Eigen::Matrix<double, 6, 2>::Zero();  // leg length lo, hi
  Eigen::Matrix<double, 6, 4> ulim = Eigen::Matrix<double, 6, 4>::Zero();    // q1 lo, q1 hi, q2 lo, q2 hi
};

// Leg quantities at one pose (computed once, used by every function of that pose).
struct Legs {
  Vec3 p_j;        // platform joint origin (world)
  Mat3 R_j;        // platform joint rotation (world)
  Mat36 c;         // platform anchors (world)
  Mat36 d;         // leg vectors (universal axes)
  Vec6 length;     // leg lengths
};

// Every tree joint's motion (Pinocchio's q, v, a).
struct Motion {
  VecX q, v, a;
  Mat3 R_j;
};

class Kinematics {
 public:
  explicit Kinematics(const KinematicsSpec& spec) : k_(spec) {}
  const KinematicsSpec& spec() const { return k_; }

  Legs legs(const Vec6& x) const;
  VecX configuration(const Vec6& x, const Legs& g) const;
  void configuration(const Vec6& x, const Legs& g, VecX& q) const;  // into q (no allocation once sized)
  Mat6 jacobian(const Vec6& x, const Legs& g) const;  // l_dot = J x_dot
  // every joint velocity v for the tip twist xd (and the legs' joint rates if qd is given)
  void velocities(const Vec6& x, const Vec6& xd, const Legs& g, VecX& v,
                  std::array<Vec3, 6>* qd) const;
  // positions and velocities; accelerations too if xdd is given
  Motion motion(const Vec6& x, const Vec6& xd, const Vec6* xdd, const Legs& g) const;
  void motion(const Vec6& x, const Vec6& xd, const Vec6* xdd, const Legs& g, Motion& m) const;  // into m
  // A_i = W_i Ru_i^T, W_i the joint-rate map of leg i's vector (the orthogonal columns of
  // dd/dq): the rows of G of its joints (u1, u2, prismatic) are A_i [I, -[c_i - p]x]
  Mat3 leg_rate_map(const Legs& g, int i) const;
  // G^T y: the tip wrench equivalent to the tree generalized force y
  Vec6 velocity_map_transpose(const Vec6& x, const Legs& g, const VecX& y) const;

  // Newton's method on l(x) = lengths from x (Kinematics.forward): each iteration solves
  // J dx = lengths - l(x), p += dv, R = exp(dw) R; x is the result. fk_singular: a pivot of J
  // exactly zero; fk_not_converged: the residual (returned) not below tol after max_iter.
  enum ForwardStatus { fk_converged = 0, fk_singular = 1, fk_not_converged = 2 };
  int forward(const Vec6& lengths, Vec6& x, double tol, int max_iter, double& residual) const;

 private:
  KinematicsSpec k_;
};

// d theta / dt for the world angular velocity omega when R = exp(theta) R0.
Vec3 rotation_vector_rate(const Vec3& theta, const Vec3& omega);

}  // namespace stewart

// The environment's wrench on the tip (twin of stewart_pin/simulation/environment.py).
#pragma once

#include <algorithm>
#include <cmath>
#include <memory>

#include "types.hpp"

namespace stewart {

// The contact models (bound as _kernel.EnvironmentKind; environment.py's classes); python: an
// environment of one's own, evaluated by Python callables (cpp/python_environment.hpp), no twin.
enum class EnvironmentKind { spring_damper, unilateral, plane, python };

using Vec4 = Eigen::Matrix<double, 4, 1>;

// An environment computed outside this file (EnvironmentKind::python: PythonEnvironment of
// cpp/python_environment.hpp): its wrench at (x, xd) with the state held over the step, and the
// state after a step ending at (x, xd); t is the time the loop is at (its errors name it). Either
// may throw: the run stops and the exception leaves run_case as it is.
class ExternalEnvironment {
 public:
  virtual ~ExternalEnvironment() = default;
  virtual Vec6 wrench(double t, const Vec6& x, const Vec6& xd, const VecX& state) = 0;
  virtual VecX advance(double t, const VecX& state, const Vec6& x, const Vec6& xd) = 0;
};

struct Environment {
  EnvironmentKind kind = EnvironmentKind::spring_damper;
  Vec6 Ke = Vec6::Zero();  // spring-damper: per axis; unilateral: only [2] is used
  Vec6 Be = Vec6::Zero();
  Vec6 xe = Vec6::Zero();
  bool above = true;  // unilateral surface above the tip (pushes down only)
  // plane (environment.py's Plane): unit normal (its force's direction), a point of it, the
  // normal spring-damper, Coulomb's coefficient, the stick spring-damper
  Vec3 normal = Vec3(0.0, 0.0, -1.0), point = Vec3::Zero();
  double kn = 0.0, bn = 0.0, mu = 0.0, kt = 0.0, bt = 0.0;
  // the plane's state [stuck, anchor (3)]: set by the loop, once per integrator step (advance)
  Vec4 state = Vec4::Zero();
  // python: the callables (shared by the copies), its state (a value: each run its own copy),
  // and the time the loop is at (set by the loop before each evaluation)
  std::shared_ptr<ExternalEnvironment> external;
  VecX external_state;
  double now = 0.0;

  // Fn = max(0, kn n.(point - p) - bn n.pd) (Plane.normal_force)
  double normal_force(const Vec6& x, const Vec6& xd) const {
    return std::max(0.0, kn * normal.dot(point - x.head<3>()) - bn * normal.dot(xd.head<3>()));
  }

  // Fe = -Ke (x - xe) - Be xd; the unilateral surface keeps only its clipped z component; the
  // plane Fn n plus the stick spring's force clipped at mu Fn (Plane.wrench)
  Vec6 wrench(const Vec6& x, const Vec6& xd) const {
    if (kind == EnvironmentKind::python) return external->wrench(now, x, xd, external_state);
    if (kind == EnvironmentKind::spring_damper) return (-Ke.array() * (x - xe).array() - Be.array() * xd.array()).matrix();
    Vec6 f = Vec6::Zero();
    if (kind == EnvironmentKind::plane) {
      const double fn = normal_force(x, xd);
      Vec3 force = fn * normal;
      if (fn > 0.0 && mu > 0.0 && state[0] > 0.0) {
        const Vec3 e = x.head<3>() - state.tail<3>();
        const Vec3 v = xd.head<3>();
        const Vec3 spring = kt * (e - normal * normal.dot(e)) + bt * (v - normal * normal.dot(v));
        const double size = spring.norm(), limit = mu * fn;
        force -= size <= limit ? spring : Vec3(spring * (limit / size));
      }
      f.head<3>() = force;
      return f;
    }
    double fz = -Ke[2] * (x[2] - xe[2]) - Be[2] * xd[2];
    fz = above ? std::min(0.0, fz) : std::max(0.0, fz);
    f[2] = fz;
    return f;
  }

  // the plane's state after an integrator step ending at (x, xd) (Plane.advance); the others
  // have none (python: its advance, if it has a state)
  void advance(const Vec6& x, const Vec6& xd) {
    if (kind == EnvironmentKind::python && external_state.size() > 0)
      external_state = external->advance(now, external_state, x, xd);
    if (kind != EnvironmentKind::plane) return;
    const double fn = normal_force(x, xd);
    const Vec3 p = x.head<3>();
    if (fn <= 0.0) {
      state.setZero();
      return;
    }
    if (state[0] <= 0.0) {
      state << 1.0, p;
      return;
    }
    Vec3 e = p - state.tail<3>();
    e -= normal * normal.dot(e);
    const double size = kt * e.norm(), limit = mu * fn;
    if (size > limit) state.tail<3>() = p - e * (limit / size);
  }
};

}  // namespace stewart

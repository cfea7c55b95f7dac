// The environment's wrench on the tip (twin of stewart_pin/simulation/environment.py).
#pragma once

#include <algorithm>

#include "types.hpp"

namespace stewart {

// The contact models (bound as _kernel.EnvironmentKind; environment.py's classes).
enum class EnvironmentKind { spring_damper, unilateral };

struct Environment {
  EnvironmentKind kind = EnvironmentKind::spring_damper;
  Vec6 Ke = Vec6::Zero();  // spring-damper: per axis; unilateral: only [2] is used
  Vec6 Be = Vec6::Zero();
  Vec6 xe = Vec6::Zero();
  bool above = true;  // unilateral surface above the tip (pushes down only)

  // Fe = -Ke (x - xe) - Be xd; the unilateral surface keeps only its clipped z component.
  Vec6 wrench(const Vec6& x, const Vec6& xd) const {
    if (kind == EnvironmentKind::spring_damper) return (-Ke.array() * (x - xe).array() - Be.array() * xd.array()).matrix();
    double fz = -Ke[2] * (x[2] - xe[2]) - Be[2] * xd[2];
    fz = above ? std::min(0.0, fz) : std::max(0.0, fz);
    Vec6 f = Vec6::Zero();
    f[2] = fz;
    return f;
  }
};

}  // namespace stewart

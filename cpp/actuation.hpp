// What the legs apply: the commanded forces delayed, saturated and lagged (twin of
// stewart_pin/simulation/actuation.py's Actuators).
#pragma once

#include <limits>

#include "sensing.hpp"
#include "types.hpp"

namespace stewart {

struct ActuationSpec {
  int delay_samples = 0;     // N: the forces computed at k act from k + N
  bool saturate = false;     // clip at +-limits
  Vec6 limits = Vec6::Constant(std::numeric_limits<double>::infinity());  // N
  double lag_pole = 0.0;     // a = exp(-T / T_a) of the lag
  bool lagged = false;       // a lag (lag_pole may be 0 for a very short one)
  Rows6 delay_line0;         // N rows (oldest first) or 0: start at the first command
  Rows6 lag0;                // 1 row or 0: start at rest at the first input
};

class Actuators {
 public:
  explicit Actuators(const ActuationSpec& spec);
  Vec6 apply(const Vec6& u);  // the forces applied over this sample from its command u
  Rows6 line() const { return line_; }
  Rows6 lag() const;

 private:
  const ActuationSpec& spec_;
  Rows6 line_;
  bool lag_started_;
  Vec6 last_;
};

}  // namespace stewart

#include "actuation.hpp"

namespace stewart {

Actuators::Actuators(const ActuationSpec& spec)
    : spec_(spec), line_(spec.delay_line0), lag_started_(spec.lag0.rows() == 1) {
  last_ = lag_started_ ? Vec6(spec.lag0.row(0).transpose()) : Vec6::Zero();
}

Vec6 Actuators::apply(const Vec6& u) {
  Vec6 v = u;
  const int N = spec_.delay_samples;
  if (N > 0) {
    if (line_.rows() != N) line_ = u.transpose().replicate(N, 1);
    v = line_.row(0).transpose();
    for (int j = 0; j + 1 < N; ++j) line_.row(j) = line_.row(j + 1);
    line_.row(N - 1) = u.transpose();
  }
  if (spec_.saturate) v = v.cwiseMax(-spec_.limits).cwiseMin(spec_.limits);
  if (!spec_.lagged) return v;
  const Vec6 prev = lag_started_ ? last_ : v;
  last_ = spec_.lag_pole * prev + (1.0 - spec_.lag_pole) * v;
  lag_started_ = true;
  return last_;
}

Rows6 Actuators::lag() const {
  if (!lag_started_ || !spec_.lagged) return Rows6(0, 6);
  return last_.transpose();
}

}  // namespace stewart

#include "sensing.hpp"

#include <cmath>

namespace stewart {

Vec6 quantize(const Vec6& l, double resolution) {
  if (!(resolution > 0.0)) return l;
  Vec6 q;
  for (int i = 0; i < 6; ++i) q[i] = resolution * std::nearbyint(l[i] / resolution);
  return q;
}

ForceSensor::ForceSensor(const SensingSpec& spec)
    : spec_(spec), biased_(!spec.force_bias.isZero(0.0)), started_(spec.force_filter0.rows() == 1) {
  last_ = started_ ? Vec6(spec.force_filter0.row(0).transpose()) : Vec6::Zero();
}

Vec6 ForceSensor::read(const Vec6& reading) {
  Vec6 r = reading;
  if (biased_) r += spec_.force_bias;
  if (spec_.force_pole == 0.0) return r;
  const Vec6 prev = started_ ? last_ : r;
  last_ = spec_.force_pole * prev + (1.0 - spec_.force_pole) * r;
  started_ = true;
  return last_;
}

Rows6 ForceSensor::state() const {
  if (!started_ || spec_.force_pole == 0.0) return Rows6(0, 6);
  return last_.transpose();
}

}  // namespace stewart

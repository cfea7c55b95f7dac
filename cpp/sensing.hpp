// The force sensor's bias and low-pass and the encoders' quantization (twin of
// stewart_pin/control/sensing.py's Sensors; the noise rides in CaseSpec.noise).
#pragma once

#include <Eigen/Core>

#include "types.hpp"

namespace stewart {

// rows of 6: 0 rows, none (a model off or a run from its first sample), or the state's rows
using Rows6 = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;

struct SensingSpec {
  Vec6 force_bias = Vec6::Zero();  // added to the measured wrench (N, N m)
  double force_pole = 0.0;         // a = exp(-2 pi f_c T) of the low-pass; 0: no filter
  double encoder_resolution = 0.0; // m; 0: exact leg lengths
  Rows6 force_filter0;             // 1 row: the filter's output before the first sample
};

// leg lengths read by an encoder of `resolution` (m): resolution * rint(l / resolution)
Vec6 quantize(const Vec6& l, double resolution);

// the wrench the law receives from the reading r (true plus noise): plus the bias, then
// f_k = a f_{k-1} + (1 - a) r_k (f_{-1} = r_0 unless a start state is given)
class ForceSensor {
 public:
  explicit ForceSensor(const SensingSpec& spec);
  Vec6 read(const Vec6& r);
  Rows6 state() const;  // 0 rows before the first filtered sample or without a filter

 private:
  const SensingSpec& spec_;
  bool biased_, started_;
  Vec6 last_;
};

}  // namespace stewart

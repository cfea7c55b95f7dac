// A law written in Python on the compiled plant (LawKind::python): the callable the Python side
// gives (stewart_pin/simulation/kernel.py: the law's compiled_step), called once per control
// sample as f(t, l, ld, Fe, x, xd) -> 12 float64 values (six leg forces, then the stiffness
// diagonal to log). The plant is integrated with the GIL released; the GIL is taken for the
// call only, and for the release of the callable.
#pragma once

#include <nanobind/nanobind.h>

#include "laws.hpp"

namespace stewart {

class PythonStep final : public ExternalStep {
 public:
  // f: a Python callable (made with the GIL held)
  explicit PythonStep(nanobind::object f);
  ~PythonStep() override;  // releases f with the GIL held
  PythonStep(const PythonStep&) = delete;
  PythonStep& operator=(const PythonStep&) = delete;

  // One call of f on copies of the measured signals (float64 arrays of shape (6,)); an
  // exception f raises leaves as nanobind::python_error (the same Python exception), a result
  // that is not a float64 array of 12 values as nanobind::type_error (Python's TypeError)
  void operator()(const Measurement& m, Vec6& tau, Vec6& stiffness) override;
  const nanobind::object& callable() const { return f_; }

 private:
  nanobind::object f_;
};

}  // namespace stewart

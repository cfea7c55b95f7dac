// An environment of one's own on the compiled plant (EnvironmentKind::python): the callables the
// Python side gives (stewart_pin/simulation/environment_plugin.py: compiled_callables), called at
// every Runge-Kutta stage as wrench(t, x, xd, state) -> 6 float64 values (its wrench on the tip,
// world axes), and once per integrator step as advance(t, state, x, xd) -> the state after it
// (an environment with state only). The plant is integrated with the GIL released; the GIL is
// taken for each call only, and for the release of the callables.
#pragma once

#include <nanobind/nanobind.h>

#include "environment.hpp"

namespace stewart {

class PythonEnvironment final : public ExternalEnvironment {
 public:
  // wrench, advance: Python callables (made with the GIL held; advance may be None)
  PythonEnvironment(nanobind::object wrench, nanobind::object advance);
  ~PythonEnvironment() override;  // releases the callables with the GIL held
  PythonEnvironment(const PythonEnvironment&) = delete;
  PythonEnvironment& operator=(const PythonEnvironment&) = delete;

  // One call on copies of the signals (float64 arrays); an exception the callable raises leaves
  // as nanobind::python_error (the same Python exception), a result that is not a float64 array
  // of 6 values (advance: of the state's size) as nanobind::type_error (Python's TypeError)
  Vec6 wrench(double t, const Vec6& x, const Vec6& xd, const VecX& state) override;
  VecX advance(double t, const VecX& state, const Vec6& x, const Vec6& xd) override;
  const nanobind::object& wrench_callable() const { return wrench_; }
  const nanobind::object& advance_callable() const { return advance_; }

 private:
  nanobind::object wrench_, advance_;
};

}  // namespace stewart

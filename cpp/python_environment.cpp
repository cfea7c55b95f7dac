#include "python_environment.hpp"

#include <nanobind/ndarray.h>

#include <algorithm>
#include <string>

namespace nb = nanobind;

namespace stewart {

namespace {

using Signal = nb::ndarray<nb::numpy, double, nb::ndim<1>>;
using Result = nb::ndarray<const double, nb::ndim<1>, nb::device::cpu>;

// x, xd and state as three float64 arrays sharing one block of doubles (a capsule owns it)
void arrays(const Vec6& x, const Vec6& xd, const VecX& state, nb::object out[3]) {
  const std::size_t n = static_cast<std::size_t>(state.size());
  double* block = new double[12 + n];
  nb::capsule owner(block, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  std::copy(x.data(), x.data() + 6, block);
  std::copy(xd.data(), xd.data() + 6, block + 6);
  std::copy(state.data(), state.data() + n, block + 12);
  const std::size_t sizes[3] = {6, 6, n};
  const std::size_t offsets[3] = {0, 6, 12};
  for (int j = 0; j < 3; ++j) out[j] = Signal(block + offsets[j], {sizes[j]}, owner).cast();
}

// the callable's result as n doubles, or nb::type_error naming what it was
Result checked(const nb::object& out, std::size_t n, const char* what) {
  Result r;
  if (!nb::try_cast(out, r, false) || r.shape(0) != n) {
    const nb::str got = nb::hasattr(out, "shape")
        ? nb::str("an array of shape {} and dtype {}").format(out.attr("shape"), nb::getattr(out, "dtype", nb::none()))
        : nb::str("{}").format(out.type());
    throw nb::type_error(("the Python environment's " + std::string(what) + " returned " + std::string(got.c_str())
                          + ", not a float64 array of " + std::to_string(n) + " values").c_str());
  }
  return r;
}

}  // namespace

PythonEnvironment::PythonEnvironment(nb::object wrench, nb::object advance)
    : wrench_(std::move(wrench)), advance_(std::move(advance)) {}

PythonEnvironment::~PythonEnvironment() {
  if (!Py_IsInitialized()) return;  // (at exit the interpreter is gone)
  nb::gil_scoped_acquire gil;
  wrench_.reset();
  advance_.reset();
}

Vec6 PythonEnvironment::wrench(double t, const Vec6& x, const Vec6& xd, const VecX& state) {
  nb::gil_scoped_acquire gil;
  nb::object a[3];
  arrays(x, xd, state, a);
  const nb::object out = wrench_(t, a[0], a[1], a[2]);
  const Result r = checked(out, 6, "wrench");
  Vec6 f;
  for (int i = 0; i < 6; ++i) f[i] = r(i);
  return f;
}

VecX PythonEnvironment::advance(double t, const VecX& state, const Vec6& x, const Vec6& xd) {
  if (!advance_.is_valid() || advance_.is_none()) return state;
  nb::gil_scoped_acquire gil;
  nb::object a[3];
  arrays(x, xd, state, a);
  const std::size_t n = static_cast<std::size_t>(state.size());
  const nb::object out = advance_(t, a[2], a[0], a[1]);
  const Result r = checked(out, n, "advance");
  VecX s(state.size());
  for (std::size_t i = 0; i < n; ++i) s[static_cast<Eigen::Index>(i)] = r(i);
  return s;
}

}  // namespace stewart

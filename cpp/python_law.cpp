#include "python_law.hpp"

#include <nanobind/ndarray.h>

#include <algorithm>
#include <string>

namespace nb = nanobind;

namespace stewart {

PythonStep::PythonStep(nb::object f) : f_(std::move(f)) {}

PythonStep::~PythonStep() {
  if (!f_.is_valid() || !Py_IsInitialized()) return;  // (at exit the interpreter is gone)
  nb::gil_scoped_acquire gil;
  f_.reset();
}

void PythonStep::operator()(const Measurement& m, Vec6& tau, Vec6& stiffness) {
  using Signal = nb::ndarray<nb::numpy, double, nb::shape<6>>;
  using Result = nb::ndarray<const double, nb::ndim<1>, nb::device::cpu>;
  nb::gil_scoped_acquire gil;
  // the five signals in one block of 30 doubles, which the five arrays share (a capsule owns it)
  double* block = new double[30];
  nb::capsule owner(block, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  const Vec6* signals[5] = {&m.l, &m.ld, &m.Fe, &m.x, &m.xd};
  nb::object arrays[5];
  for (int j = 0; j < 5; ++j) {
    std::copy(signals[j]->data(), signals[j]->data() + 6, block + 6 * j);
    arrays[j] = Signal(block + 6 * j, {6}, owner).cast();
  }
  const nb::object out = f_(m.t, arrays[0], arrays[1], arrays[2], arrays[3], arrays[4]);
  Result r;
  if (!nb::try_cast(out, r, false) || r.shape(0) != 12) {
    const nb::str got = nb::hasattr(out, "shape")
        ? nb::str("an array of shape {} and dtype {}").format(out.attr("shape"), nb::getattr(out, "dtype", nb::none()))
        : nb::str("{}").format(out.type());
    throw nb::type_error(("the Python law's step returned " + std::string(got.c_str())
                          + ", not a float64 array of 12 values (six leg forces, six stiffnesses)").c_str());
  }
  for (int i = 0; i < 6; ++i) {
    tau[i] = r(i);
    stiffness[i] = r(6 + i);
  }
}

}  // namespace stewart

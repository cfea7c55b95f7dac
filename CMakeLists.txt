# The compiled closed loop stewart_pin._kernel, built by scikit-build-core.
# Linked against the `pin` wheel's own libpinocchio_default (exact version pinned in
# pyproject.toml); Eigen headers from cmeel-eigen. The extension does NOT carry an RPATH to
# the wheel's library folder: stewart_pin/simulation/kernel.py imports pinocchio first, which loads
# libpinocchio_default.so (and its Boost) into the process, and the loader then resolves this
# module's dependency by its soname -- so the extension always uses the very library the
# Python side uses, wherever pinocchio is installed.
cmake_minimum_required(VERSION 3.18)
project(stewart_pin_kernel LANGUAGES NONE)

include(CheckLanguage)
check_language(CXX)
if(NOT CMAKE_CXX_COMPILER)
  # (the leading space keeps CMake from wrapping the message: it stays one line)
  message(FATAL_ERROR " stewart-pin: no C++ compiler found: install a C++17 compiler (e.g. `apt-get install g++`) to build the compiled kernel")
endif()
enable_language(CXX)
# -Werror on top of the warnings below (.ci/run turns it on: SKBUILD_CMAKE_DEFINE)
option(STEWART_PIN_WERROR "Treat the kernel's compiler warnings as errors" OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
# The Pinocchio the interpreter imports (its headers and library: the very one the Python side
# loads), and Eigen's headers from the first cmeel prefix that has them: that one, else one on
# sys.path. (In pip's isolated build into a venv that already holds `pin`, the venv's copy is
# imported first, and cmeel-eigen, a build requirement only, is in the build environment.)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
          "import pathlib, sys, pinocchio
pin = pathlib.Path(pinocchio.__file__).resolve().parents[4]
prefixes = [pin] + [pathlib.Path(p) / 'cmeel.prefix' for p in sys.path]
eigen = next((d / 'include' / 'eigen3' for d in prefixes if (d / 'include' / 'eigen3').is_dir()), 'none')
print(f'{pin};{eigen}')"
  OUTPUT_VARIABLE _found OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _pin_rc)
if(NOT _pin_rc EQUAL 0)
  message(FATAL_ERROR " stewart-pin: the build needs the `pin` wheel (pip install pin==4.1.0)")
endif()
# pinocchio/__init__.py lives in site-packages/cmeel.prefix/lib/pythonX.Y/site-packages/pinocchio
list(GET _found 0 CMEEL_PREFIX)
list(GET _found 1 EIGEN_INCLUDE_DIR)
if(NOT EXISTS "${CMEEL_PREFIX}/include/pinocchio" OR NOT EXISTS "${EIGEN_INCLUDE_DIR}/Eigen")
  message(FATAL_ERROR " stewart-pin: Pinocchio or Eigen headers not found (Pinocchio under ${CMEEL_PREFIX}; pip install pin==4.1.0 cmeel-eigen)")
endif()
message(STATUS "Eigen headers: ${EIGEN_INCLUDE_DIR}")
message(STATUS "cmeel prefix: ${CMEEL_PREFIX}")

execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE)
find_package(nanobind CONFIG REQUIRED)

# Release (pyproject.toml): CMake's -O3; no -march=native (Eigen's alignment ABI must match
# libpinocchio_default's); NOMINSIZE: nanobind would otherwise build at -Os, which makes
# Pinocchio code 3-8x slower.
nanobind_add_module(_kernel NOMINSIZE NB_DOMAIN stewart_pin
  cpp/module.cpp cpp/kinematics.cpp cpp/model.cpp cpp/plant.cpp cpp/dynamics.cpp
  cpp/laws.cpp cpp/python_law.cpp cpp/python_environment.cpp cpp/simulation.cpp cpp/export.cpp cpp/sensing.cpp cpp/actuation.cpp)
target_include_directories(_kernel SYSTEM PRIVATE
  "${CMEEL_PREFIX}/include" "${EIGEN_INCLUDE_DIR}")
target_compile_definitions(_kernel PRIVATE
  BOOST_MPL_LIMIT_LIST_SIZE=30 BOOST_MPL_LIMIT_VECTOR_SIZE=30
  BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS BOOST_FUSION_INVOKE_MAX_ARITY=12
  PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION)
# our sources warning-clean at -Wall -Wextra -Wpedantic (Pinocchio's, Eigen's and Boost's headers
# are system includes above: their warnings are not ours)
target_compile_options(_kernel PRIVATE -Wall -Wextra -Wpedantic -Wno-deprecated-declarations)
if(STEWART_PIN_WERROR)
  target_compile_options(_kernel PRIVATE -Werror)
endif()
file(GLOB _boost_ser "${CMEEL_PREFIX}/lib/libboost_serialization.so.*")
target_link_libraries(_kernel PRIVATE "${CMEEL_PREFIX}/lib/libpinocchio_default.so" ${_boost_ser})
set_target_properties(_kernel PROPERTIES SKIP_BUILD_RPATH ON INSTALL_RPATH "")
install(TARGETS _kernel LIBRARY DESTINATION stewart_pin)

// Python bindings of the compiled closed loop (stewart_pin._kernel); no logic here.
// stewart_pin/simulation/kernel.py fills the spec objects from the Python model and laws.
#include <nanobind/nanobind.h>
#include <nanobind/eigen/dense.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/map.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <map>
#include <stdexcept>
#include <string>

#include "dynamics.hpp"
#include "export.hpp"
#include "python_environment.hpp"
#include "python_law.hpp"
#include "simulation.hpp"

namespace nb = nanobind;
using namespace stewart;

namespace {
nb::tuple to_python(CaseOutput&& o) {
  const double residual = o.failure.code != LawFailureCode::none ? o.failure.residual : o.stop.residual;
  return nb::make_tuple(std::move(o.rows), o.k, o.stop.code, residual, o.stop.lengths,
                        o.stop.q1, o.stop.q2, o.failure.code,
                        nb::make_tuple(std::move(o.force_filter), std::move(o.delay_line), std::move(o.lag)));
}
}  // namespace

NB_MODULE(_kernel, m) {
  m.doc() = "The compiled closed loop of stewart-pin; use stewart_pin.simulation.kernel.";

  // the contract with the Python side: the enums both sides use, and the shared constants
  // (stewart_pin.simulation.kernel checks them once, when it loads this module)
  nb::enum_<LawKind>(m, "LawKind")
      .value("eq9", LawKind::eq9).value("eq10", LawKind::eq10).value("eq13", LawKind::eq13)
      .value("eq9_fk", LawKind::eq9_fk).value("eq10_integral", LawKind::eq10_integral)
      .value("eq9_integral", LawKind::eq9_integral).value("python", LawKind::python);
  nb::enum_<Kernel>(m, "Kernel").value("pinocchio", Kernel::pinocchio).value("taskspace", Kernel::taskspace);
  nb::enum_<EnvironmentKind>(m, "EnvironmentKind")
      .value("spring_damper", EnvironmentKind::spring_damper).value("unilateral", EnvironmentKind::unilateral)
      .value("plane", EnvironmentKind::plane).value("python", EnvironmentKind::python);
  nb::enum_<StopCode>(m, "StopCode")
      .value("none", StopCode::none).value("state_not_finite", StopCode::state_not_finite)
      .value("tau_not_finite", StopCode::tau_not_finite).value("out_of_reach", StopCode::out_of_reach)
      .value("closure_drift", StopCode::closure_drift).value("singular", StopCode::singular)
      .value("row_not_finite", StopCode::row_not_finite).value("controller_failed", StopCode::controller_failed);
  nb::enum_<LawFailureCode>(m, "LawFailureCode")
      .value("none", LawFailureCode::none).value("fk_singular", LawFailureCode::fk_singular)
      .value("fk_not_converged", LawFailureCode::fk_not_converged)
      .value("singular_matrix", LawFailureCode::singular_matrix);
  m.attr("COLUMNS") = kColumns;
  m.attr("COLUMN_OFFSETS") = nb::cast(std::map<std::string, int>{
      {"time", column::time}, {"pose", column::pose}, {"twist", column::twist},
      {"leg_lengths", column::leg_lengths}, {"leg_rates", column::leg_rates},
      {"leg_forces", column::leg_forces}, {"wrench", column::wrench}, {"stiffness", column::stiffness},
      {"impedance_error", column::impedance_error}, {"measured_wrench", column::measured_wrench},
      {"applied_forces", column::applied_forces}});
  m.attr("SIGNAL_COLUMNS") = kSignalColumns;
  m.attr("NOISE_COLUMNS") = kNoiseColumns;
  m.attr("SINGULAR_CONDITION") = kSingularCondition;
  m.attr("PROXIMAL_SETTINGS") = nb::make_tuple(kProximalAccuracy, kProximalMu, kProximalMaxIter);

  nb::class_<KinematicsSpec>(m, "KinematicsSpec")
      .def(nb::init<>())
      .def_rw("nq", &KinematicsSpec::nq).def_rw("nv", &KinematicsSpec::nv)
      .def_rw("aT", &KinematicsSpec::aT).def_rw("Ru", &KinematicsSpec::Ru)
      .def_rw("s", &KinematicsSpec::s).def_rw("bT", &KinematicsSpec::bT)
      .def_rw("iq", &KinematicsSpec::iq).def_rw("iv", &KinematicsSpec::iv)
      .def_rw("iq_ff", &KinematicsSpec::iq_ff).def_rw("iv_ff", &KinematicsSpec::iv_ff)
      .def_rw("R_ff0", &KinematicsSpec::R_ff0).def_rw("t_ff0", &KinematicsSpec::t_ff0)
      .def_rw("r_tip", &KinematicsSpec::r_tip).def_rw("x0", &KinematicsSpec::x0)
      .def_rw("stroke", &KinematicsSpec::stroke).def_rw("ulim", &KinematicsSpec::ulim);

  nb::class_<ClosureSpec>(m, "ClosureSpec")
      .def(nb::init<>())
      .def_rw("joint1", &ClosureSpec::joint1).def_rw("joint2", &ClosureSpec::joint2)
      .def_rw("placement1", &ClosureSpec::placement1).def_rw("placement2", &ClosureSpec::placement2);

  nb::class_<RobotSpec>(m, "RobotSpec")
      .def(nb::init<>())
      .def_prop_rw("model_binary",
                   [](const RobotSpec& r) { return nb::bytes(r.model_binary.data(), r.model_binary.size()); },
                   [](RobotSpec& r, nb::bytes b) { r.model_binary.assign(b.c_str(), b.size()); })
      .def_rw("closures", &RobotSpec::closures)
      .def_rw("frame_leg", &RobotSpec::frame_leg).def_rw("frame_platform", &RobotSpec::frame_platform)
      .def_rw("kin", &RobotSpec::kin);

  nb::class_<LawConstants>(m, "LawConstants")
      .def(nb::init<>())
      .def_rw("kind", &LawConstants::kind)
      .def_rw("Mx", &LawConstants::Mx).def_rw("Bx", &LawConstants::Bx).def_rw("Kx", &LawConstants::Kx)
      .def_rw("Fd", &LawConstants::Fd).def_rw("x0", &LawConstants::x0)
      .def_rw("fk_tol", &LawConstants::fk_tol).def_rw("fk_max_iter", &LawConstants::fk_max_iter)
      .def_rw("Kv", &LawConstants::Kv).def_rw("Kp", &LawConstants::Kp).def_rw("Kf", &LawConstants::Kf)
      .def_rw("P", &LawConstants::P).def_rw("Dbar_inv", &LawConstants::Dbar_inv)
      .def_rw("J_inv", &LawConstants::J_inv).def_rw("tau0", &LawConstants::tau0)
      .def_rw("l0", &LawConstants::l0).def_rw("Em", &LawConstants::Em).def_rw("Eb", &LawConstants::Eb)
      .def_rw("Ek", &LawConstants::Ek).def_rw("Ef", &LawConstants::Ef)
      .def_rw("scalar_error", &LawConstants::scalar_error)
      .def_rw("Gp", &LawConstants::Gp).def_rw("GI", &LawConstants::GI).def_rw("T", &LawConstants::T)
      .def_rw("b0", &LawConstants::b0).def_rw("b1", &LawConstants::b1).def_rw("a1", &LawConstants::a1)
      .def_rw("true_acceleration", &LawConstants::true_acceleration)
      .def_rw("KI", &LawConstants::KI)

      .def_rw("bounded", &LawConstants::bounded).def_rw("Kx_low", &LawConstants::Kx_low)
      .def_rw("Kx_high", &LawConstants::Kx_high);

  nb::class_<LawState>(m, "LawState")
      .def(nb::init<>())
      .def_rw("integral", &LawState::integral).def_rw("has_prev", &LawState::has_prev)
      .def_rw("ld_prev", &LawState::ld_prev).def_rw("ldd_prev", &LawState::ldd_prev)
      .def_rw("pose", &LawState::pose);

  nb::class_<Environment>(m, "Environment")
      .def(nb::init<>())
      .def_rw("kind", &Environment::kind).def_rw("Ke", &Environment::Ke).def_rw("Be", &Environment::Be)
      .def_rw("xe", &Environment::xe).def_rw("above", &Environment::above)
      .def_rw("normal", &Environment::normal).def_rw("point", &Environment::point)
      .def_rw("kn", &Environment::kn).def_rw("bn", &Environment::bn).def_rw("mu", &Environment::mu)
      .def_rw("kt", &Environment::kt).def_rw("bt", &Environment::bt).def_rw("state", &Environment::state)
      .def_rw("external_state", &Environment::external_state)
      .def_prop_rw("python",
                   [](const Environment& e) -> nb::object {
                     auto* p = dynamic_cast<const PythonEnvironment*>(e.external.get());
                     return p ? nb::object(nb::make_tuple(p->wrench_callable(), p->advance_callable())) : nb::none();
                   },
                   [](Environment& e, nb::object f) {
                     if (f.is_none()) {
                       e.external.reset();
                       return;
                     }
                     nb::tuple pair;
                     if (!nb::try_cast(f, pair) || pair.size() != 2 || !PyCallable_Check(pair[0].ptr())
                         || !(pair[1].is_none() || PyCallable_Check(pair[1].ptr())))
                       throw nb::type_error("Environment.python: not a pair (wrench, advance or None) of callables");
                     e.external = std::make_shared<PythonEnvironment>(nb::borrow(pair[0]), nb::borrow(pair[1]));
                   }, nb::for_setter(nb::arg("f").none()),
                   "EnvironmentKind.python: (wrench(t, x, xd, state) -> 6 floats, "
                   "advance(t, state, x, xd) -> state or None) (None: none).");

  nb::class_<SensingSpec>(m, "SensingSpec")
      .def(nb::init<>())
      .def_rw("force_bias", &SensingSpec::force_bias).def_rw("force_pole", &SensingSpec::force_pole)
      .def_rw("encoder_resolution", &SensingSpec::encoder_resolution)
      .def_rw("force_filter0", &SensingSpec::force_filter0);
  nb::class_<ActuationSpec>(m, "ActuationSpec")
      .def(nb::init<>())
      .def_rw("delay_samples", &ActuationSpec::delay_samples).def_rw("saturate", &ActuationSpec::saturate)
      .def_rw("limits", &ActuationSpec::limits).def_rw("lag_pole", &ActuationSpec::lag_pole)
      .def_rw("lagged", &ActuationSpec::lagged).def_rw("delay_line0", &ActuationSpec::delay_line0)
      .def_rw("lag0", &ActuationSpec::lag0);

  nb::class_<CaseSpec>(m, "CaseSpec")
      .def(nb::init<>())
      .def_rw("plant", &CaseSpec::plant).def_rw("believed", &CaseSpec::believed)
      .def_rw("kernel", &CaseSpec::kernel).def_rw("dt", &CaseSpec::dt)
      .def_rw("drift_bound", &CaseSpec::drift_bound).def_rw("per", &CaseSpec::per)
      .def_rw("n", &CaseSpec::n).def_rw("closure_check_every", &CaseSpec::closure_check_every)
      .def_rw("y0", &CaseSpec::y0).def_rw("state0", &CaseSpec::state0)
      .def_rw("law", &CaseSpec::law).def_rw("env", &CaseSpec::env)
      .def_prop_rw("python_step",
                   [](const CaseSpec& s) -> nb::object {
                     auto* p = dynamic_cast<const PythonStep*>(s.python_step.get());
                     return p ? p->callable() : nb::none();
                   },
                   [](CaseSpec& s, nb::object f) {
                     if (f.is_none()) {
                       s.python_step.reset();
                       return;
                     }
                     if (!PyCallable_Check(f.ptr())) throw nb::type_error("CaseSpec.python_step: not callable");
                     s.python_step = std::make_shared<PythonStep>(std::move(f));
                   }, nb::for_setter(nb::arg("f").none()),
                   "LawKind.python: f(t, l, ld, Fe, x, xd) -> 12 floats (None: none).")
      .def_rw("Mx", &CaseSpec::Mx).def_rw("Bx", &CaseSpec::Bx).def_rw("Kx", &CaseSpec::Kx)
      .def_rw("Fd", &CaseSpec::Fd).def_rw("noise", &CaseSpec::noise)
      .def_rw("sensing", &CaseSpec::sensing).def_rw("actuation", &CaseSpec::actuation)
      .def_rw("signals", &CaseSpec::signals);

  m.def("run_case", [](const CaseSpec& spec) {
    CaseOutput o;
    {
      nb::gil_scoped_release release;
      o = run_case(spec);
    }
    return to_python(std::move(o));
  }, nb::arg("spec"), "Run one case; returns (rows, k, stop code, residual, lengths, q1, q2, law failure).");

  m.def("run_cases", [](const std::vector<CaseSpec>& specs, int threads) {
    std::vector<CaseOutput> outs;
    {
      nb::gil_scoped_release release;
      outs = run_cases(specs, threads);
    }
    nb::list result;
    for (auto& o : outs) result.append(to_python(std::move(o)));
    return result;
  }, nb::arg("specs"), nb::arg("threads"), "Run many cases on threads, the GIL released.");

  // the task-space dynamics of one model, loaded once (the Monte Carlo verdicts' plant terms)
  nb::class_<TaskSpaceDynamics>(m, "TaskSpaceDynamics")
      .def("__init__", [](TaskSpaceDynamics* self, const RobotSpec& robot) {
        new (self) TaskSpaceDynamics(robot.kin, load_model(robot, "robot"));
      }, nb::arg("robot"))
      .def("static_linearization", [](TaskSpaceDynamics& d, const Vec6& x, const Vec6& tau, double h) {
        Mat6 M, Gbar;
        d.static_linearization(x, tau, h, M, Gbar);
        return nb::make_tuple(M, Gbar);
      }, nb::arg("x"), nb::arg("tau"), nb::arg("h"), "(M, Gbar) of Eq. 3 at rest at x under tau.")

      .def("mass_matrix", [](TaskSpaceDynamics& d, const Vec6& x) { return Mat6(d.mass_matrix(x, d.kin.legs(x))); },
           nb::arg("x"), "M(x) = G^T M_t G.")
      .def("leg_forces", [](TaskSpaceDynamics& d, const Vec6& x, const Vec6& xd, const Vec6& xdd, const Vec6& Fe) {
        Vec6 tau;
        if (!d.leg_forces(x, xd, xdd, Fe, tau)) throw std::domain_error("D(x) is singular");
        return tau;
      }, nb::arg("x"), nb::arg("xd"), nb::arg("xdd"), nb::arg("Fe"),
         "tau = D^-1 (M x_dd + C - Fe): the closed chain's inverse dynamics.")
      .def("tip_acceleration", [](TaskSpaceDynamics& d, const Vec6& x, const Vec6& xd, const Vec6& tau,
                                  const Vec6& Fe) { return Vec6(d.tip_acceleration(x, xd, tau, Fe)); },
           nb::arg("x"), nb::arg("xd"), nb::arg("tau"), nb::arg("Fe"),
           "x_dd = M^-1 (D tau + Fe - C) at (x, x_dot) under leg forces tau and tip wrench Fe.");

  // Eq. 3 of a model at its nominal pose (a law's build: one use, so no kept object, no merge)
  m.def("nominal_linearization", [](const RobotSpec& robot, double h) {
    TaskSpaceDynamics d(robot.kin, load_model(robot, "robot"), false);
    Mat6 M, Gbar, J;
    Vec6 tau0;
    if (!d.nominal_linearization(h, M, Gbar, J, tau0))
      throw std::domain_error("D(x0) is singular at the nominal pose");
    return nb::make_tuple(M, Gbar, J, tau0);
  }, nb::arg("robot"), nb::arg("h"),
     "(M, Gbar, J, tau0) of Eq. 3 at rest at the nominal pose under the holding forces.");

  // a long table of numbers as CSV (stewart_pin/outputs/export.py: write_csv), the GIL released
  m.def("write_csv", [](const std::string& path, const std::vector<std::string>& names,
                        nb::list columns, std::size_t rows, const std::string& eol) {
    using Floats = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
    if (columns.size() != names.size()) throw std::invalid_argument("one name per column");
    std::vector<Floats> floats;
    std::vector<std::vector<std::string>> texts;
    floats.reserve(columns.size());
    texts.reserve(columns.size());
    std::vector<CsvColumn> cols;
    for (nb::handle c : columns) {
      CsvColumn col;
      if (nb::isinstance<nb::list>(c)) {
        texts.push_back(nb::cast<std::vector<std::string>>(c));
        if (texts.back().size() != rows) throw std::invalid_argument("a text column's length is not rows");
        col.texts = &texts.back();
      } else {
        floats.push_back(nb::cast<Floats>(c));
        if (floats.back().shape(0) != rows) throw std::invalid_argument("a float column's length is not rows");
        col.values = floats.back().data();
      }
      cols.push_back(col);
    }
    nb::gil_scoped_release release;
    write_csv(path, names, cols, rows, eol);
  }, nb::arg("path"), nb::arg("names"), nb::arg("columns"), nb::arg("rows"), nb::arg("eol"),
     "Write a table of float64 arrays and lists of texts as CSV, floats as Python's repr, NaN empty.");

  m.def("float_repr", [](double v) { std::string s; append_float_repr(s, v); return s; }, nb::arg("value"),
        "A float as Python's repr writes it (NaN: empty).");

  // tip acceleration of one kernel at a state (for the tests: task space vs constraintDynamics)
  // (dt and the drift bound do not enter the acceleration)
  m.def("tip_acceleration", [](const RobotSpec& robot, Kernel kernel, const Vec6& x, const Vec6& xd,
                               const Vec6& tau, const Vec6& Fe) {
    auto plant = make_plant(kernel, robot, load_model(robot, "robot"), 1e-3, 1e-9);
    return Vec6(plant->tip_acceleration(x, xd, tau, Fe));
  });
}

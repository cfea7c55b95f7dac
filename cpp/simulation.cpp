#include "simulation.hpp"

#include <atomic>
#include <thread>

#include <cmath>

#include <Eigen/LU>
#include <Eigen/SVD>

namespace stewart {

namespace {

// cond_2(J) > 1e6, as numpy's cond. The Frobenius condition number bounds it from above
// (cond_2 <= |J|_F |J^-1|_F): well below the bound, the singular values are not needed.
bool singular(const Mat6& J) {
  const Eigen::PartialPivLU<Mat6> lu(J);
  const double bound = J.norm() * lu.inverse().norm();
  if (std::isfinite(bound) && bound < 0.5 * kSingularCondition) return false;
  const Vec6 sv = Eigen::JacobiSVD<Mat6>(J).singularValues();
  return sv[0] / sv[5] > kSingularCondition;
}

// rows[k] = [t, x, xd, l, ld, tau, Fe, stiffness, Mx x_dd + Bx x_dot + Kx (x - x0) - (Fe - Fd)]
void log_row(Rows& rows, int k, double t, const Vec12& y, const Vec6& l, const Vec6& ld,
             const Vec6& tau, const Vec6& Fe, const Vec6& stiffness, const Vec6& imp_err) {
  auto r = rows.row(k);
  r[0] = t;
  r.segment<12>(1) = y.transpose();
  r.segment<6>(13) = l.transpose();
  r.segment<6>(19) = ld.transpose();
  r.segment<6>(25) = tau.transpose();
  r.segment<6>(31) = Fe.transpose();
  r.segment<6>(37) = stiffness.transpose();
  r.segment<6>(43) = imp_err.transpose();
}

}  // namespace

CaseOutput run_case(const CaseSpec& cs) {
  auto model = load_model(cs.plant.model_text);
  std::unique_ptr<Plant> plant = cs.kernel == 0
      ? make_constrained_plant(cs.plant, model, cs.dt, cs.drift_bound)
      : make_taskspace_plant(cs.plant, model, cs.dt, cs.drift_bound);
  std::unique_ptr<TaskSpaceDynamics> believed;
  if (cs.law.kind == LawConstants::eq9 || cs.law.kind == LawConstants::eq9_fk)
    believed = std::make_unique<TaskSpaceDynamics>(cs.believed.kin, load_model(cs.believed.model_text));
  Law law(cs.law, std::move(believed));
  law.start(cs.state0);
  const Kinematics& kin = plant->kin;
  const KinematicsSpec& ks = kin.spec();
  const bool noisy = cs.noise.rows() > 0;

  CaseOutput out;
  Rows rows(cs.n + 1, kColumns);
  Vec12 y = cs.y0;
  Vec6 ldd_true = Vec6::Zero();  // the platform starts at rest
  int k = 0;
  for (k = 0; k <= cs.n; ++k) {
    const double t = static_cast<double>(k * cs.per) * cs.dt;
    const Vec6 x = y.head<6>(), xd = y.tail<6>();
    const Vec6 Fe = cs.env.wrench(x, xd);
    const Legs g = kin.legs(x);
    const Mat6 J = kin.jacobian(x, g);
    if (singular(J)) {
      out.stop.code = Stop::singular;
      break;
    }
    const Vec6 l = g.length, ld = J * xd;
    Measurement m{l, ld, Fe, x, xd};
    if (noisy) {
      const auto nz = cs.noise.row(k);
      m.l += nz.segment<6>(0).transpose();
      m.ld += nz.segment<6>(6).transpose();
      m.Fe += nz.segment<6>(12).transpose();
      m.x += nz.segment<6>(18).transpose();
      m.xd += nz.segment<6>(24).transpose();
    }
    const Vec6 tau = law(m, ldd_true);
    if (law.failure.code) {
      out.stop.code = kControllerFailed;
      out.failure = law.failure;
      break;
    }
    if (!tau.allFinite()) {
      out.stop.code = Stop::tau_not_finite;
      break;
    }
    const Vec12 k1 = plant->derivative(y, tau, Fe);  // its acceleration part is the true x_dd
    const Vec6 imp_err = (cs.Mx.array() * k1.tail<6>().array() + cs.Bx.array() * xd.array()
                          + cs.Kx.array() * (x - ks.x0).array() - (Fe - cs.Fd).array()).matrix();
    log_row(rows, k, t, y, l, ld, tau, Fe, law.stiffness, imp_err);
    if (!rows.row(k).allFinite()) {  // the row is not kept
      out.stop.code = kRowNotFinite;
      break;
    }
    if (k == cs.n) break;
    bool ok = true;
    for (int j = 0; j < cs.per && ok; ++j) {
      y = plant->step(y, tau, cs.env, j == 0 ? &k1 : nullptr);
      ok = plant->check(y, (k * cs.per + j) % cs.closure_check_every == 0, out.stop);
    }
    if (!ok) break;
    if (cs.law.true_acceleration) {
      const Vec6 xn = y.head<6>(), xdn = y.tail<6>();
      const Vec6 acc = plant->tip_acceleration(xn, xdn, tau, cs.env.wrench(xn, xdn));
      const Motion mn = kin.motion(xn, xdn, &acc, kin.legs(xn));
      for (int i = 0; i < 6; ++i) ldd_true[i] = mn.a[ks.iv[i][2]];
    }
  }
  out.k = k > cs.n ? cs.n : k;
  // a stop before the sample's row was logged keeps rows 0..k-1, a stop in its steps 0..k
  const int code = out.stop.code;
  const bool before_row = code == Stop::singular || code == Stop::tau_not_finite || code == kRowNotFinite
                          || code == kControllerFailed;
  const int filled = code == Stop::none ? cs.n + 1 : (before_row ? k : k + 1);
  out.rows = rows.topRows(filled);
  return out;
}

std::vector<CaseOutput> run_cases(const std::vector<CaseSpec>& specs, int threads) {
  std::vector<CaseOutput> outs(specs.size());
  std::atomic<size_t> next{0};
  auto work = [&]() {
    for (size_t i = next++; i < specs.size(); i = next++) outs[i] = run_case(specs[i]);
  };
  const int nt = std::max(1, std::min<int>(threads, static_cast<int>(specs.size())));
  std::vector<std::thread> pool;
  for (int i = 1; i < nt; ++i) pool.emplace_back(work);
  work();
  for (auto& th : pool) th.join();
  return outs;
}

}  // namespace stewart

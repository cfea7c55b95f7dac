#include "model.hpp"

#include <list>
#include <mutex>
#include <stdexcept>
#include <utility>

#include <ostream>

#include <boost/asio/streambuf.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>

namespace stewart {

namespace {

void require(bool ok, const std::string& field, const std::string& what) {
  if (!ok) throw std::invalid_argument(field + ": " + what);
}

bool in_range(int i, int size) { return i >= 0 && i < size; }

// the kinematics' sizes and indices against the model, its arrays finite
void check_kinematics(const KinematicsSpec& k, const pinocchio::Model& model, const std::string& field) {
  require(k.nq == model.nq && k.nv == model.nv, field + ".nq",
          "nq, nv = " + std::to_string(k.nq) + ", " + std::to_string(k.nv) + " but the model has "
              + std::to_string(model.nq) + ", " + std::to_string(model.nv));
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 3; ++j) {
      require(in_range(k.iq[i][j], k.nq), field + ".iq", "an index outside 0.." + std::to_string(k.nq - 1));
      require(in_range(k.iv[i][j], k.nv), field + ".iv", "an index outside 0.." + std::to_string(k.nv - 1));
    }
  require(k.iq_ff >= 0 && k.iq_ff + 7 <= k.nq, field + ".iq_ff", "the free flyer's 7 coordinates outside q");
  require(k.iv_ff >= 0 && k.iv_ff + 6 <= k.nv, field + ".iv_ff", "the free flyer's 6 velocities outside v");
  bool finite = k.aT.allFinite() && k.s.allFinite() && k.bT.allFinite() && k.R_ff0.allFinite()
                && k.t_ff0.allFinite() && k.r_tip.allFinite() && k.x0.allFinite() && !k.stroke.hasNaN()
                && !k.ulim.hasNaN();
  for (const Mat3& R : k.Ru) finite = finite && R.allFinite();
  require(finite, field, "a value is not finite (or a limit is NaN)");
}

// The model of a serialized model's bytes, read once for the last kKept (compared whole): the
// cases of a study share their plant, a Monte Carlo trial its controllers' believed model.
// Pinocchio's binary archive stores every double's bits (a read costs some 30 us, its text
// archive some 0.5 ms). A loaded
// model is never modified (each run has its own Data), so threads share it.
std::shared_ptr<const pinocchio::Model> parsed(const std::string& bytes, const std::string& field) {
  constexpr std::size_t kKept = 4;
  static std::mutex mutex;
  static std::list<std::pair<std::string, std::shared_ptr<const pinocchio::Model>>> recent;  // newest first
  {
    const std::lock_guard<std::mutex> lock(mutex);
    for (auto it = recent.begin(); it != recent.end(); ++it)
      if (it->first == bytes) {
        recent.splice(recent.begin(), recent, it);
        return it->second;
      }
  }
  auto model = std::make_shared<pinocchio::Model>();
  try {
    boost::asio::streambuf buffer;
    std::ostream(&buffer).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    model->loadFromBinary(buffer);
  } catch (const std::exception& err) {
    throw std::invalid_argument(field + ".model_binary: not a serialized pinocchio model (" + err.what() + ")");
  }
  const std::lock_guard<std::mutex> lock(mutex);
  recent.emplace_front(bytes, model);
  if (recent.size() > kKept) recent.pop_back();
  return model;
}

}  // namespace

std::shared_ptr<const pinocchio::Model> load_model(const RobotSpec& robot, const std::string& field) {
  require(!robot.model_binary.empty(), field + ".model_binary", "empty (pin.Model.saveToBinary's bytes expected)");
  const std::shared_ptr<const pinocchio::Model> model = parsed(robot.model_binary, field);
  const int njoints = static_cast<int>(model->njoints), nframes = static_cast<int>(model->nframes);
  for (const ClosureSpec& c : robot.closures) {
    require(in_range(c.joint1, njoints) && in_range(c.joint2, njoints), field + ".closures",
            "a joint index outside 0.." + std::to_string(njoints - 1));
    require(c.placement1.allFinite() && c.placement2.allFinite(), field + ".closures",
            "a placement is not finite");
  }
  for (int i = 0; i < 6; ++i) {
    require(in_range(robot.frame_leg[i], nframes), field + ".frame_leg",
            "a frame index outside 0.." + std::to_string(nframes - 1));
    require(in_range(robot.frame_platform[i], nframes), field + ".frame_platform",
            "a frame index outside 0.." + std::to_string(nframes - 1));
  }
  check_kinematics(robot.kin, *model, field + ".kin");
  return model;
}

}  // namespace stewart

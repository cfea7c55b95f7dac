// A loaded model as it crosses from Python (twin of stewart_pin/model/loading.py's StewartModel):
// the Pinocchio model (serialized text), the loop closures, the leg frames, the kinematics.
#pragma once

#include <array>
#include <memory>
#include <string>

#include <pinocchio/multibody/fwd.hpp>

#include "kinematics.hpp"

namespace stewart {

// One spherical loop closure (CONTACT_3D, LOCAL) between two joints' placements.
struct ClosureSpec {
  int joint1 = 0, joint2 = 0;
  Eigen::Matrix4d placement1 = Eigen::Matrix4d::Identity();
  Eigen::Matrix4d placement2 = Eigen::Matrix4d::Identity();
};

struct RobotSpec {
  std::string model_text;                  // pin.Model.saveToString()
  std::array<ClosureSpec, 6> closures{};
  std::array<int, 6> frame_leg{}, frame_platform{};  // closure frames (residual check)
  KinematicsSpec kin;
};

// pinocchio::Model::loadFromString (the only translation unit with Boost serialization).
std::shared_ptr<const pinocchio::Model> load_model(const std::string& text);

}  // namespace stewart

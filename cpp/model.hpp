// A loaded model as it crosses from Python (twin of stewart_pin/model/loading.py's StewartModel):
// the Pinocchio model (serialized, binary), the loop closures, the leg frames, the kinematics.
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
  std::string model_binary;                // pin.Model.saveToBinary(StreamBuffer): its bytes
  std::array<ClosureSpec, 6> closures{};
  std::array<int, 6> frame_leg{}, frame_platform{};  // closure frames (residual check)
  KinematicsSpec kin;
};

// pinocchio::Model::loadFromBinary (the only translation unit with Boost serialization), once
// for each of the last few serialized models (the model is shared, read-only); std::invalid_argument naming `field` if the bytes are not a model or the robot's indices
// (closure joints, frames, the kinematics' q / v indices and sizes) do not fit it, or its
// arrays are not finite.
std::shared_ptr<const pinocchio::Model> load_model(const RobotSpec& robot, const std::string& field);

}  // namespace stewart

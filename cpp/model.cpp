#include "model.hpp"

#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>

namespace stewart {

std::shared_ptr<const pinocchio::Model> load_model(const std::string& text) {
  auto model = std::make_shared<pinocchio::Model>();
  model->loadFromString(text);
  return model;
}

}  // namespace stewart

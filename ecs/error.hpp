// The one exception type of the ECS core. Misuse that would otherwise be undefined
// behaviour (a stale handle, a missing component, a missing resource, a scheduling
// cycle) throws ecs::Error with a message naming what was wrong.
#pragma once
#include <stdexcept>
#include <string>

namespace simhuman::ecs {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace simhuman::ecs

// The Clifford torus of core/clifford_torus.h on an n x n grid, shared as the core tests
// hold their surfaces.
#pragma once

#include <memory>

#include <core/clifford_torus.h>

namespace sb::core {

inline std::shared_ptr<const Surface> clifford_torus(int n) {
  return std::make_shared<const Surface>(clifford_torus(uint32_t(n), uint32_t(n)));
}

}  // namespace sb::core

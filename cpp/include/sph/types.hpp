// The one place that chooses precision and vector types for the core.
//
// The course works in single precision (`typedef float Real`); Eigen's
// fixed-size vectors of 2 or 3 floats are packed (8 or 12 bytes, no padding),
// so a std::vector<Vec<D>> is an N x D float32 array that numpy can view.
#pragma once

#include <Eigen/Core>

#include <cstdint>

namespace sph {

using Real = float;
using Index = std::int32_t;

template <int D>
using Vec = Eigen::Matrix<Real, D, 1>;

template <int D>
using Mat = Eigen::Matrix<Real, D, D>;

using Vec2f = Vec<2>;
using Vec3f = Vec<3>;

// What a particle is. Stored per particle as one byte so that the kind array
// is cheap to copy to numpy and to the renderer.
enum class Kind : std::uint8_t { Fluid = 0, Boundary = 1 };

}  // namespace sph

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

// Inline everything a hot loop calls: Eigen's packet expressions are many
// small functions, and GCC's inliner leaves some of them out of a loop body
// as large as the cell-block loops' (measured: half the speed).
#if defined(__GNUC__) || defined(__clang__)
#define SPH_FLATTEN __attribute__((flatten))
#else
#define SPH_FLATTEN
#endif

// As many Reals as one SIMD register holds, the lanes of the cell-block
// loops: 4 with SSE or NEON (the portable build), 8 with AVX (-march=native,
// the SPHPY_NATIVE build option).
constexpr int kLanes = Eigen::internal::packet_traits<Real>::size;
using Packet = Eigen::Array<Real, kLanes, 1>;

using Vec2f = Vec<2>;
using Vec3f = Vec<3>;

// What a particle is. Stored per particle as one byte so that the kind array
// is cheap to copy to numpy and to the renderer.
enum class Kind : std::uint8_t { Fluid = 0, Boundary = 1 };

}  // namespace sph

// SIMD lanes for the cell-block loops (sph/neighbors/cell_block.hpp): a
// Packet holds as many Reals as one register, and a pair term written over
// a Packet sums kLanes candidates at once, without a branch per pair.
#pragma once

#include "sph/types.hpp"

namespace sph {

// Inline everything a hot loop calls: Eigen's packet expressions are many
// small functions, and GCC's inliner leaves some of them out of a loop body
// as large as the cell-block loops' (which then run at half the speed).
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

// kLanes consecutive Reals from p (unaligned).
inline Packet loadPacket(const Real* p)
{
    return Eigen::Map<const Packet>(p);
}

// 1 in the lanes below `left` (the candidates left in a range), 0 in the
// others: past a range's end lie the next cell's particles (or padding),
// which may be within the support where a periodic seam splits a block
// into single cells.
inline Packet laneMask(Index left)
{
    const Packet lane = Packet::LinSpaced(kLanes, 0, Real(kLanes - 1));
    return (Real(left) - lane).max(Real(0)).min(Real(1));
}

}  // namespace sph

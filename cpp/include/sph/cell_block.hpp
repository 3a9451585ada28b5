// The fluid candidates around one cell, gathered once for all the particles
// of the cell into arrays by coordinate (structure of arrays), so that
// WCSPH's density and force loops run over every candidate in SIMD lanes of
// four (sph::Packet) without a branch per pair: a candidate beyond the
// support weighs zero (CubicSpline::fPacket).
//
// Why: walking each particle's own neighbours costs, per pair, a branch on
// the spline's piece and on the end of each run of cells, which a lattice
// predicts and a mixed flow does not (a developed dam break ran at 0.6 of
// the lattice's speed that way). The candidates of a cell's 3^D block are
// the same for every particle in it, about 36 in 2D at rest density against
// about 12 neighbours: three times the pairs, in lanes of four, with nothing
// left to mispredict.
//
// Positions are stored relative to the cell's centre, taken to the nearest
// periodic image, so the seams need nothing in the loops. A block holding
// more than kCapacity candidates (a flow compressed far beyond rest) is
// gathered in pieces of kCapacity, each visited in turn.
#pragma once

#include "sph/cell_lists.hpp"
#include "sph/grid.hpp"
#include "sph/types.hpp"

#include <array>
#include <vector>

namespace sph {

template <int D, int Fields>
struct CellBlock {
    static constexpr int kLanes = 4;
    // Candidates per piece: about 3.5 times those at rest density (36 in 2D, 216 in 3D).
    static constexpr int kCapacity = D == 2 ? 128 : 768;
    // Where padding lanes sit: beyond any support, yet its square stays finite.
    static constexpr Real kFar = Real(1e18);

    alignas(16) Real x[D][kCapacity];           // x_j - centre
    alignas(16) Real field[Fields > 0 ? Fields : 1][kCapacity];  // what fill(j, k, field) wrote; 0 in the padding
    int count = 0;                               // candidates in this piece, padded to kLanes
    Vec<D> centre = Vec<D>::Zero();

    static Packet load(const Real* p) { return Eigen::Map<const Packet, Eigen::Aligned16>(p); }
    Packet x_(int a, int k) const { return load(&x[a][k]); }
    Packet f_(int f, int k) const { return load(&field[f][k]); }

    // Gathers candidates [skip, skip + kCapacity) of the 3^D block around
    // cell `cell`: positions relative to its centre, image(d) taking each to
    // its nearest periodic image, and fill(j, k, field) for the other fields.
    // Returns the number of candidates of the whole block.
    template <class Image, class Fill>
    Index gather(const Grid<D>& grid, const CellLists& cells, const std::vector<Vec<D>>& pos, Index cell, Index skip,
                 Image&& image, Fill&& fill)
    {
        const std::array<int, D> c = grid.coordsOf(cell);
        centre = grid.cellCentre(c);
        Index seen = 0;
        int n = 0;
        grid.forEachRunAround(c, [&](Index c0, Index c1) {
            for (const Index j : cells.run(c0, c1)) {
                if (seen >= skip && n < kCapacity) {
                    const Vec<D> d = image(Vec<D>(pos[std::size_t(j)] - centre));
                    for (int a = 0; a < D; ++a) x[a][n] = d[a];
                    fill(j, n, field);
                    ++n;
                }
                ++seen;
            }
        });
        for (; n % kLanes; ++n) {
            for (int a = 0; a < D; ++a) x[a][n] = kFar;
            for (int f = 0; f < Fields; ++f) field[f][n] = 0;
        }
        count = n;
        return seen;
    }
};

}  // namespace sph

// WCSPH's fluid loops run by cell block: for a particle, every fluid
// particle of the 3^D cells around its own (its candidates) is summed, four
// or eight at a time in SIMD lanes (sph::Packet), without a branch per pair: a
// candidate beyond the support weighs zero (CubicSpline::fPacket).
//
// Why: walking each particle's own neighbours costs, per pair, a branch on
// the spline's piece and on the end of the neighbour list, which a lattice
// predicts and a mixed flow does not (a developed dam break ran at 0.6 of
// the lattice's speed that way). In 2D a block holds about 36 candidates at
// rest density against about 12 neighbours: three times the pairs, in lanes
// of four (eight with AVX), with nothing left to mispredict.
//
// The fields the loops read are copied, once per pass, in cell order into
// arrays by coordinate (SortedFields), so that the candidates of a block are
// 3^(D-1) contiguous ranges of them (one per row of cells; one per cell
// where a periodic seam cuts the block, each with the image shift that
// brings its particles next to the block's centre).
#pragma once

#include "sph/neighbors/cell_lists.hpp"
#include "sph/neighbors/grid.hpp"
#include "sph/simd.hpp"
#include "sph/types.hpp"

#include <algorithm>
#include <array>
#include <cstddef>
#include <vector>

namespace sph {

// The ranges of cell-ordered rows that make up the block around one cell.
template <int D>
struct BlockRuns {
    struct Run {
        Index first, last;  // [first, last) in cell order
        Vec<D> image;       // add to these particles' positions (periodic seams), else 0
    };
    static constexpr int kMax = D == 2 ? 9 : 27;
    std::array<Run, kMax> runs;
    int count = 0;

    void gather(const Grid<D>& grid, const CellLists& cells, Index cell)
    {
        count = 0;
        grid.forEachRunAroundWithImage(grid.coordsOf(cell), [&](Index c0, Index c1, const Vec<D>& image) {
            const auto run = cells.run(c0, c1);
            const Index first = Index(run.begin() - cells.entries().data());
            if (!run.empty()) runs[std::size_t(count++)] = {first, first + Index(run.size()), image};
        });
    }
    const Run* begin() const { return runs.data(); }
    const Run* end() const { return runs.data() + count; }
};

// Per fluid particle, in cell order, `fields` arrays of Reals, each padded
// by a packet's width of zeros so that a packet read at a range's end stays
// inside (the lanes past the end are masked, see laneMask).
class SortedFields {
public:
    void allocate(Index rows, int fields)
    {
        _stride = std::size_t(rows) + Packet::SizeAtCompileTime;
        _data.assign(_stride * std::size_t(fields), Real(0));
    }
    Real* field(int f) { return _data.data() + std::size_t(f) * _stride; }
    const Real* field(int f) const { return _data.data() + std::size_t(f) * _stride; }

    static Packet load(const Real* p) { return loadPacket(p); }
    static Packet laneMask(Index left) { return sph::laneMask(left); }

private:
    std::vector<Real> _data;
    std::size_t _stride = 0;
};

}  // namespace sph

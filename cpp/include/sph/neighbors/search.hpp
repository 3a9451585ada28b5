// The neighbour search over the course's grid (section 2.1): which fluid and
// which boundary particles sit in which cell, and the loops over the
// neighbours of a point. It does not own the positions: every loop is handed
// the particle state's position array (rows [0, nFluid) the fluid, the
// boundary after them).
//
// Two ways to visit the neighbours, one per kind of loop:
//   forEachFluid / forEachBoundary(pos, x, fn)  fn(j, x - x_j, r) for every
//        particle j within the support of x, one at a time (the scalar loops:
//        the boundary terms, DFSPH's pair lists, the bodies);
//   forEachRowByCell(...)  every fluid row with the cell block around it,
//        kLanes candidates at a time (sph/neighbors/cell_block.hpp: WCSPH's
//        density and force loops).
// DFSPH keeps the pairs the first found for its sweeps (pair_lists.hpp).
#pragma once

#include "sph/neighbors/cell_block.hpp"
#include "sph/neighbors/cell_lists.hpp"
#include "sph/neighbors/grid.hpp"
#include "sph/neighbors/periodic.hpp"
#include "sph/parallel.hpp"
#include "sph/types.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace sph {

template <int D>
class NeighborSearch {
public:
    using VecD = Vec<D>;

    NeighborSearch() = default;
    NeighborSearch(const Grid<D>& grid, const PeriodicBox<D>& box, Real supportRadius2)
        : _grid(grid), _box(box), _sr2(supportRadius2)
    {
        _fluid.resize(_grid.cellCount());
        _boundary.resize(_grid.cellCount());
    }

    const Grid<D>& grid() const { return _grid; }
    const PeriodicBox<D>& box() const { return _box; }
    // Fluid particle indices in each cell, as of the last binFluid (the course's _pidxInGrid).
    const CellLists& fluidCells() const { return _fluid; }
    const std::vector<Index>& cellOfFluid() const { return _cellOfFluid; }

    // Sizes the per-particle arrays; boundary particles are reported from
    // index nFluid on.
    void resize(Index nFluid, Index nBoundary)
    {
        _boundary.setOffset(nFluid);
        _cellOfBoundary.assign(std::size_t(nBoundary), 0);
        _cellOfFluid.assign(std::size_t(nFluid), 0);
        _fluid.build(_cellOfFluid.data(), 0);  // (no fluid binned until binFluid)
    }

    // Bins the fluid rows [0, nFluid) of pos.
    void binFluid(const std::vector<VecD>& pos, Index nFluid, int threads)
    {
        parallelForLight(nFluid, threads, [&](Index i) { _cellOfFluid[i] = _grid.cellIndex(pos[i]); });
        _fluid.build(_cellOfFluid.data(), nFluid);
    }
    // After the fluid rows were put in cell order (their cells permuted with
    // them, see cellOfFluidRows): rows 0..N-1 are now in order.
    std::vector<Index>& cellOfFluidRows() { return _cellOfFluid; }
    void rebinFluidRows(Index nFluid) { _fluid.build(_cellOfFluid.data(), nFluid); }

    // Bins the boundary rows [nFluid, nFluid + nBoundary) of pos.
    void binBoundary(const std::vector<VecD>& pos, Index nFluid, Index nBoundary, int threads)
    {
        parallelFor(nBoundary, threads,
                    [&](Index b) { _cellOfBoundary[b] = _grid.cellIndex(pos[nFluid + b]); });
        _boundary.build(_cellOfBoundary.data(), nBoundary);
    }

    // fn(j, xij, r) for every fluid particle j with r = |x - x_j| < 2h,
    // xij = x - x_j (the nearest image across a periodic seam); includes the
    // particle at x itself (r = 0).
    template <class Fn>
    void forEachFluid(const std::vector<VecD>& pos, const VecD& x, Fn&& fn) const
    {
        forEachIn(_fluid, pos, x, fn);
    }
    // The same over the boundary particles; j is a row (>= nFluid).
    template <class Fn>
    void forEachBoundary(const std::vector<VecD>& pos, const VecD& x, Fn&& fn) const
    {
        forEachIn(_boundary, pos, x, fn);
    }

    // WCSPH's fluid loops (sph/neighbors/cell_block.hpp): copies the fluid
    // positions and fill(j, k, fields)'s fields of each row j into `sorted`
    // in cell order (k), then calls row(i, k, runs) for every fluid row i, k
    // its place in cell order and runs the block around the cell it was
    // binned in at the last binFluid. Rows are taken in cell order, in chunks
    // shared among the threads; a row's result does not depend on which
    // thread or chunk took it.
    template <int Fields, class Fill, class Row>
    void forEachRowByCell(const std::vector<VecD>& pos, Index nFluid, int threads, SortedFields& sorted,
                          Fill&& fill, Row&& row) const
    {
        const std::vector<Index>& order = _fluid.entries();
        if (order.size() != std::size_t(nFluid))
            throw std::logic_error(
                "the neighbour grid does not hold the particles; call buildNeighbor() first");
        std::array<Real*, D + Fields> f;
        for (int a = 0; a < D + Fields; ++a) f[std::size_t(a)] = sorted.field(a);
        parallelForLight(nFluid, threads, [&](Index k) {
            const Index j = order[std::size_t(k)];
            for (int a = 0; a < D; ++a) f[std::size_t(a)][k] = pos[std::size_t(j)][a];
            fill(j, k, f.data() + D);
        });
        constexpr Index kChunk = 256;
        parallelFor((nFluid + kChunk - 1) / kChunk, threads, [&](Index chunk) {
            BlockRuns<D> runs;
            Index gathered = -1;
            const Index end = std::min(nFluid, (chunk + 1) * kChunk);
            for (Index k = chunk * kChunk; k < end; ++k) {
                const Index i = order[std::size_t(k)], cell = _cellOfFluid[std::size_t(i)];
                if (cell != gathered) {
                    runs.gather(_grid, _fluid, cell);
                    gathered = cell;
                }
                row(i, k, static_cast<const BlockRuns<D>&>(runs));
            }
        });
    }

private:
    template <class Fn>
    void forEachIn(const CellLists& cells, const std::vector<VecD>& pos, const VecD& x, Fn&& fn) const
    {
        // One well-predicted branch per particle, none per pair.
        if (_box.any())
            forEachInT<true>(cells, pos, x, fn);
        else
            forEachInT<false>(cells, pos, x, fn);
    }

    template <bool Periodic, class Fn>
    void forEachInT(const CellLists& cells, const std::vector<VecD>& pos, const VecD& x, Fn&& fn) const
    {
        // The candidates of a run of cells are filtered into a small buffer
        // without a branch (the count advances by r2 < sr2), then handed to
        // fn in their order: a branch per candidate is taken about half the
        // time in a disordered flow and mispredicted as often, and a real
        // flow is disordered after its first moments. Same pairs, same order
        // as a plain loop: the same sums bit for bit.
        constexpr int kBuffer = 32;
        const Real sr2 = _sr2;
        _grid.forEachRunAround(_grid.cellOf(x), [&](Index c0, Index c1) {
            const auto run = cells.run(c0, c1);
            for (const Index* it = run.begin(); it != run.end();) {
                Index js[kBuffer];
                Real r2s[kBuffer];
                VecD xs[kBuffer];
                int m = 0;
                for (const Index* stop = it + std::min<std::ptrdiff_t>(kBuffer, run.end() - it); it != stop;
                     ++it) {
                    const Index j = *it;
                    VecD xij = x - pos[j];
                    if constexpr (Periodic) xij = _box.nearestImage(xij);
                    const Real r2 = xij.squaredNorm();
                    js[m] = j;
                    r2s[m] = r2;
                    xs[m] = xij;
                    m += r2 < sr2;
                }
                for (int k = 0; k < m; ++k) fn(js[k], xs[k], std::sqrt(r2s[k]));
            }
        });
    }

    Grid<D> _grid;
    PeriodicBox<D> _box;
    Real _sr2 = 0;
    CellLists _fluid;                    // fluid particles per cell
    CellLists _boundary;                 // boundary particles per cell (re-binned only when bodies move)
    std::vector<Index> _cellOfFluid;     // cell of each fluid particle at the last binFluid
    std::vector<Index> _cellOfBoundary;  // cell of each boundary particle
};

}  // namespace sph

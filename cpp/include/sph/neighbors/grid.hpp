// The background grid of the course's neighbour search (section 2.1).
//
// Cells are as wide as the kernel's support radius (2h), so every neighbour
// of a particle lies in the 3^D cells around its own. The grid only knows its
// geometry; which particles sit in which cell is the solver's _pidxInGrid.
//
// Along a periodic axis the cells tile the domain exactly (res = floor(L / 2h)
// cells of width L / res >= 2h), and the cells around one at an edge wrap to
// the other edge, so neighbours across the seam are found like any others.
#pragma once

#include "sph/types.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace sph {

template <int D>
class Grid {
public:
    // Upper bound on the number of cells: a grid finer than this is almost
    // always a typo in h or in the domain, and would exhaust memory.
    static constexpr long long kMaxCells = 1LL << 24;

    Grid() = default;

    Grid(const Vec<D>& lo, const Vec<D>& hi, Real cellSize, const std::array<bool, D>& periodic = {})
        : _lo(lo), _cell(cellSize), _periodic(periodic)
    {
        long long total = 1;
        for (int a = 0; a < D; ++a) {
            const double length = double(hi[a] - lo[a]);
            const double cells =
                periodic[a] ? std::floor(length / double(cellSize)) : std::ceil(length / double(cellSize));
            if (periodic[a] && cells < 3) {
                std::ostringstream s;
                s << "periodic: axis " << a << " is " << length
                  << " m long, less than three cells of 2h = " << cellSize
                  << " m; a periodic axis needs L >= 6h";
                throw std::invalid_argument(s.str());
            }
            _res[a] = cells < 1 ? 1 : static_cast<int>(std::min(cells, double(kMaxCells) + 1));
            _length[a] = hi[a] - lo[a];
            _inv[a] = static_cast<Real>(periodic[a] ? cells / length : 1.0 / double(cellSize));
            total *= _res[a];
            if (total > kMaxCells) {
                std::ostringstream s;
                s << "h = " << cellSize / 2 << ": the neighbour grid would need more than " << kMaxCells
                  << " cells of size 2h over the domain; increase h or shrink the domain";
                throw std::invalid_argument(s.str());
            }
        }
        _count = static_cast<Index>(total);
    }

    int resX() const { return _res[0]; }
    int resY() const { return _res[1]; }
    template <int E = D, std::enable_if_t<E == 3, int> = 0>
    int resZ() const
    {
        return _res[2];
    }
    int res(int axis) const { return _res[axis]; }
    Index cellCount() const { return _count; }
    Real cellSize() const { return _cell; }
    const Vec<D>& origin() const { return _lo; }

    Index idx1d(int i, int j) const { return i + j * _res[0]; }
    Index idx1d(int i, int j, int k) const { return i + _res[0] * (j + k * _res[1]); }

    // Cell coordinates of a point. Points outside the grid (or NaN) go to the
    // nearest edge cell: clamping moves two points that are within one cell
    // of each other to cells that are still within one of each other, so the
    // 3^D search stays exact, and no input can index outside the grid.
    std::array<int, D> cellOf(const Vec<D>& x) const
    {
        std::array<int, D> c;
        for (int a = 0; a < D; ++a) {
            const Real t = (x[a] - _lo[a]) * _inv[a];
            c[a] = (t >= 0) ? (t < Real(_res[a]) ? static_cast<int>(t) : _res[a] - 1) : 0;
        }
        return c;
    }

    Index linear(const std::array<int, D>& c) const
    {
        if constexpr (D == 2)
            return idx1d(c[0], c[1]);
        else
            return idx1d(c[0], c[1], c[2]);
    }

    Index cellIndex(const Vec<D>& x) const { return linear(cellOf(x)); }

    // Cell coordinates of cell index `cell`.
    std::array<int, D> coordsOf(Index cell) const
    {
        std::array<int, D> c;
        for (int a = 0; a < D; ++a) {
            c[a] = cell % _res[a];
            cell /= _res[a];
        }
        return c;
    }

    bool periodic(int axis) const { return _periodic[axis]; }
    bool anyPeriodic() const
    {
        for (int a = 0; a < D; ++a)
            if (_periodic[a]) return true;
        return false;
    }

    // Calls fn(cell) for each cell of the 3^D block around cell c; at a
    // periodic edge the block wraps (res >= 3, so no cell comes twice).
    template <class Fn>
    void forEachCellAround(const std::array<int, D>& c, Fn&& fn) const
    {
        if (anyPeriodic()) {
            forEachCellAroundWrapped(c, [&](Index cell, const std::array<int, D>&) { fn(cell); });
            return;
        }
        const int i0 = std::max(c[0] - 1, 0), i1 = std::min(c[0] + 1, _res[0] - 1);
        const int j0 = std::max(c[1] - 1, 0), j1 = std::min(c[1] + 1, _res[1] - 1);
        if constexpr (D == 2) {
            for (int j = j0; j <= j1; ++j)
                for (int i = i0; i <= i1; ++i) fn(idx1d(i, j));
        } else {
            const int k0 = std::max(c[2] - 1, 0), k1 = std::min(c[2] + 1, _res[2] - 1);
            for (int k = k0; k <= k1; ++k)
                for (int j = j0; j <= j1; ++j)
                    for (int i = i0; i <= i1; ++i) fn(idx1d(i, j, k));
        }
    }

    // Calls fn(firstCell, lastCell) for runs of consecutive cells that
    // together cover the 3^D block around cell c: one run per row of the
    // block (3^(D-1) runs) away from periodic seams, one run per cell with
    // periodic axes.
    template <class Fn>
    void forEachRunAround(const std::array<int, D>& c, Fn&& fn) const
    {
        if (anyPeriodic()) {
            forEachCellAroundWrapped(c, [&](Index cell, const std::array<int, D>&) { fn(cell, cell); });
            return;
        }
        const int i0 = std::max(c[0] - 1, 0), i1 = std::min(c[0] + 1, _res[0] - 1);
        const int j0 = std::max(c[1] - 1, 0), j1 = std::min(c[1] + 1, _res[1] - 1);
        if constexpr (D == 2) {
            for (int j = j0; j <= j1; ++j) fn(idx1d(i0, j), idx1d(i1, j));
        } else {
            const int k0 = std::max(c[2] - 1, 0), k1 = std::min(c[2] + 1, _res[2] - 1);
            for (int k = k0; k <= k1; ++k)
                for (int j = j0; j <= j1; ++j) fn(idx1d(i0, j, k), idx1d(i1, j, k));
        }
    }

    // As forEachRunAround, with what to add to the positions of each run's
    // particles to bring them next to cell c: fn(firstCell, lastCell, image),
    // image = 0 away from periodic seams, +-L along an axis the run was
    // reached across (the particles' nearest images, as the cells are >= 2h).
    template <class Fn>
    void forEachRunAroundWithImage(const std::array<int, D>& c, Fn&& fn) const
    {
        if (!anyPeriodic()) {
            forEachRunAround(c, [&](Index c0, Index c1) { fn(c0, c1, Vec<D>::Zero()); });
            return;
        }
        forEachCellAroundWrapped(c, [&](Index cell, const std::array<int, D>& crossed) {
            Vec<D> image;
            for (int a = 0; a < D; ++a) image[a] = Real(crossed[a]) * _length[a];
            fn(cell, cell, image);
        });
    }

private:
    template <class Fn>
    void forEachCellAroundWrapped(const std::array<int, D>& c, Fn&& fn) const
    {
        int lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
        for (int a = 0; a < D; ++a) {
            lo[a] = _periodic[a] ? c[a] - 1 : std::max(c[a] - 1, 0);
            hi[a] = _periodic[a] ? c[a] + 1 : std::min(c[a] + 1, _res[a] - 1);
        }
        // fn(cell, crossed), crossed[a]: -1 where the cell was reached below 0
        // (it lies at the top edge: its particles' images next to c are L
        // lower), +1 above res - 1, else 0.
        auto wrap = [this](int i, int a) { return i < 0 ? i + _res[a] : (i >= _res[a] ? i - _res[a] : i); };
        auto crossed = [this](int i, int a) { return i < 0 ? -1 : (i >= _res[a] ? 1 : 0); };
        if constexpr (D == 2) {
            for (int j = lo[1]; j <= hi[1]; ++j)
                for (int i = lo[0]; i <= hi[0]; ++i)
                    fn(idx1d(wrap(i, 0), wrap(j, 1)), std::array<int, D>{crossed(i, 0), crossed(j, 1)});
        } else {
            for (int k = lo[2]; k <= hi[2]; ++k)
                for (int j = lo[1]; j <= hi[1]; ++j)
                    for (int i = lo[0]; i <= hi[0]; ++i)
                        fn(idx1d(wrap(i, 0), wrap(j, 1), wrap(k, 2)),
                           std::array<int, D>{crossed(i, 0), crossed(j, 1), crossed(k, 2)});
        }
    }

    Vec<D> _lo = Vec<D>::Zero();
    Vec<D> _length = Vec<D>::Zero();
    Real _cell = 1;
    std::array<Real, D> _inv{};
    std::array<bool, D> _periodic{};
    std::array<int, D> _res{};
    Index _count = 0;
};

}  // namespace sph

// Which particles lie in which cell, stored compactly: the indices of all
// particles sorted by cell (a counting sort, stable in particle order), and
// for each cell the offset where its run starts. cells[c] is the run of cell
// c, iterable like the course's std::vector per cell. Storage is reused
// between builds, so a steady-state step does not allocate.
#pragma once

#include "sph/types.hpp"

#include <algorithm>
#include <cstddef>
#include <vector>

namespace sph {

class CellLists {
public:
    struct Run {
        const Index* first;
        const Index* last;
        const Index* begin() const { return first; }
        const Index* end() const { return last; }
        std::size_t size() const { return static_cast<std::size_t>(last - first); }
        bool empty() const { return first == last; }
        Index operator[](std::size_t k) const { return first[k]; }
    };

    void resize(Index cellCount) { _start.assign(std::size_t(cellCount) + 1, 0); }

    // Bins items 0..n-1 by cellOf[item]; within a cell, items stay in order.
    void build(const Index* cellOf, Index n)
    {
        const std::size_t cells = _start.size() - 1;
        std::fill(_start.begin(), _start.end(), 0);
        for (Index i = 0; i < n; ++i) ++_start[std::size_t(cellOf[i]) + 1];
        for (std::size_t c = 0; c < cells; ++c) _start[c + 1] += _start[c];
        _entries.resize(std::size_t(n));
        _fill.assign(_start.begin(), _start.end() - 1);
        for (Index i = 0; i < n; ++i) _entries[std::size_t(_fill[std::size_t(cellOf[i])]++)] = i + _offset;
    }

    // Items are reported as item + offset (boundary particles follow the fluid).
    void setOffset(Index offset) { _offset = offset; }

    Run operator[](Index cell) const { return run(cell, cell); }
    // The items of cells first..last (consecutive linear indices) as one run.
    Run run(Index firstCell, Index lastCell) const
    {
        const Index* base = _entries.data();
        return {base + _start[std::size_t(firstCell)], base + _start[std::size_t(lastCell) + 1]};
    }
    std::size_t size() const { return _start.size() - 1; }
    // All items, sorted by cell.
    const std::vector<Index>& entries() const { return _entries; }

private:
    std::vector<Index> _start, _fill, _entries;
    Index _offset = 0;
};

}  // namespace sph

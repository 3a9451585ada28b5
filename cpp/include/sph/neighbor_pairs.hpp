// The fluid neighbours the density pass found, kept for the force pass of
// the same step (the particles do not move in between), so that the force
// pass visits its pairs without searching the cells again.
//
// Rows are kept in chunks of kChunk consecutive fluid rows, each chunk in a
// fixed region of one buffer allocated with the particles: threads fill
// their chunks without sharing anything, the layout does not depend on the
// thread count, and a step never allocates. A chunk whose pairs do not fit
// its region (a flow compressed far beyond rest) is marked, and the force
// pass searches the cells again for its rows. A row's own index is not kept:
// its pair terms are zero.
#pragma once

#include "sph/types.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace sph {

class NeighborPairs {
public:
    static constexpr Index kChunk = 256;

    // For `rows` fluid rows with room for `perRow` neighbours each on average
    // over a chunk. The buffer is left uninitialised, so that memory pages
    // are only touched as far as the pairs fill them.
    void allocate(Index rows, Index perRow)
    {
        _rows = rows;
        _perChunk = std::size_t(kChunk) * std::size_t(perRow);
        const std::size_t chunks = std::size_t(chunkCount());
        _j.reset(new Index[chunks * _perChunk]);
        _end.assign(std::size_t(rows), 0);
        _full.assign(chunks, 1);  // nothing kept yet: search
    }

    Index chunkCount() const { return (_rows + kChunk - 1) / kChunk; }
    Index firstRow(Index chunk) const { return chunk * kChunk; }
    Index lastRow(Index chunk) const { return std::min(_rows, (chunk + 1) * kChunk); }

    // Fills one chunk: add(i, j) for each neighbour j of row i in the order
    // they are visited, endRow(i) after each row, finish() at the end.
    class Writer {
    public:
        Writer(NeighborPairs& pairs, Index chunk)
            : _pairs(pairs), _chunk(chunk), _base(pairs._j.get() + std::size_t(chunk) * pairs._perChunk)
        {
        }
        void add(Index i, Index j)
        {
            if (_n < _pairs._perChunk) {
                _base[_n] = j;
                _n += (j != i);
            } else {
                _full = true;
            }
        }
        void endRow(Index i) { _pairs._end[std::size_t(i)] = static_cast<std::uint32_t>(_n); }
        void finish() { _pairs._full[std::size_t(_chunk)] = _full; }

    private:
        NeighborPairs& _pairs;
        Index _chunk;
        Index* _base;
        std::size_t _n = 0;
        bool _full = false;
    };

    // Whether row i's neighbours were kept (else: search).
    bool kept(Index i) const { return !_full[std::size_t(i / kChunk)]; }
    const Index* begin(Index i) const
    {
        const Index* base = _j.get() + std::size_t(i / kChunk) * _perChunk;
        return i % kChunk == 0 ? base : base + _end[std::size_t(i) - 1];
    }
    const Index* end(Index i) const { return _j.get() + std::size_t(i / kChunk) * _perChunk + _end[std::size_t(i)]; }
    // Whether every chunk was kept (for the tests).
    bool allKept() const
    {
        for (auto f : _full)
            if (f) return false;
        return true;
    }

private:
    Index _rows = 0;
    std::size_t _perChunk = 0;
    std::unique_ptr<Index[]> _j;
    std::vector<std::uint32_t> _end;  // per row: the end of its neighbours in its chunk's region
    std::vector<std::uint8_t> _full;  // per chunk: 1 if its pairs did not fit (or were never filled)
};

}  // namespace sph

// The neighbour pairs of one step, kept for the sweeps that revisit them
// (DFSPH's solves): per fluid row i its fluid neighbours j, then its
// boundary neighbours b, each with a vector (V_j grad W_ij) and, when asked
// for, a number (eq. 5's F(r)). A CSR layout: rows [start(i), start(i + 1)),
// the fluid ones before split(i).
#pragma once

#include "sph/types.hpp"

#include <cstddef>
#include <vector>

namespace sph {

template <int D>
class PairLists {
public:
    // Before counting: n fluid rows, no pairs.
    void resize(Index n)
    {
        _start.assign(std::size_t(n) + 1, 0);
        _split.assign(std::size_t(n), 0);
        _counted = _ready = -1;
    }

    // Counting, one row at a time (any thread): row i has `fluid` fluid
    // pairs and `total` in all.
    void setCount(Index i, Index fluid, Index total)
    {
        _start[std::size_t(i) + 1] = total;
        _split[std::size_t(i)] = fluid;
    }
    // The counts and pairs hold for the particles of one generation (a
    // number the caller bumps whenever positions or bins change): pairs found
    // for another would not match the counts or the rows.
    void markCounted(long long generation) { _counted = generation, _ready = -1; }
    bool countedAt(long long generation) const { return _counted == generation; }

    // From the counts to the rows: sizes the storage (which only grows, so
    // that a steady state reuses it); each row's pairs are then written by
    // set() from start(i) on, in order.
    void allocate(bool withNumber)
    {
        const std::size_t n = _split.size();
        _start[0] = 0;
        for (std::size_t i = 0; i < n; ++i) _start[i + 1] += _start[i];
        const std::size_t pairs = std::size_t(_start[n]);
        if (pairs > _row.capacity()) {  // (a denser state than any before: room for a quarter more)
            _row.reserve(pairs + pairs / 4);
            _vec.reserve(pairs + pairs / 4);
            if (withNumber) _num.reserve(pairs + pairs / 4);
        }
        _row.resize(pairs);
        _vec.resize(pairs);
        if (withNumber) _num.resize(pairs);
        _withNumber = withNumber;
        _counted = -1;
    }
    // (from a count to the row of i's first boundary pair)
    void closeFluid(Index i) { _split[std::size_t(i)] += _start[std::size_t(i)]; }
    void markReady(long long generation) { _ready = generation; }
    bool readyAt(long long generation) const { return _ready == generation; }
    bool hasNumbers() const { return _withNumber; }

    // fn(k, j) for each fluid pair of row i, then for each boundary pair: k
    // the pair (for vec(k), number(k)), j the neighbour's row. The same
    // names as NeighborSearch's loops, over the pairs it found.
    template <class Fn>
    void forEachFluid(Index i, Fn&& fn) const
    {
        for (Index k = start(i), e = split(i); k < e; ++k) fn(k, _row[std::size_t(k)]);
    }
    template <class Fn>
    void forEachBoundary(Index i, Fn&& fn) const
    {
        for (Index k = split(i), e = end(i); k < e; ++k) fn(k, _row[std::size_t(k)]);
    }
    // Row i's pairs, fluid and boundary.
    Index count(Index i) const { return end(i) - start(i); }

    Index start(Index i) const { return _start[std::size_t(i)]; }
    Index split(Index i) const { return _split[std::size_t(i)]; }
    Index end(Index i) const { return _start[std::size_t(i) + 1]; }
    Index row(Index k) const { return _row[std::size_t(k)]; }
    const Vec<D>& vec(Index k) const { return _vec[std::size_t(k)]; }
    Real number(Index k) const { return _num[std::size_t(k)]; }
    void set(Index k, Index row, const Vec<D>& v)
    {
        _row[std::size_t(k)] = row;
        _vec[std::size_t(k)] = v;
    }
    void setNumber(Index k, Real x) { _num[std::size_t(k)] = x; }

private:
    std::vector<Index> _start, _split, _row;
    std::vector<Vec<D>> _vec;
    std::vector<Real> _num;
    long long _counted = -1, _ready = -1;
    bool _withNumber = false;
};

}  // namespace sph

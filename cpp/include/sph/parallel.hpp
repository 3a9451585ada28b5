// The one place that spreads a loop over threads.
//
// Every pass writes only to the particle it visits (gather form: particle i
// sums over its neighbours and writes to i), so the result of a pass does not
// depend on how particles are split between threads: one and two threads
// give the same numbers bit for bit.
#pragma once

#include "sph/types.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace sph {

// Threads a parallel loop uses when asked for `requested` (0: the OpenMP
// default, which follows OMP_NUM_THREADS).
inline int resolveThreads(int requested)
{
#ifdef _OPENMP
    return requested > 0 ? requested : omp_get_max_threads();
#else
    (void)requested;
    return 1;
#endif
}

inline bool haveOpenMP()
{
#ifdef _OPENMP
    return true;
#else
    return false;
#endif
}

template <class Fn>
void parallelFor(Index n, int threads, Fn&& fn)
{
#ifdef _OPENMP
#pragma omp parallel for schedule(static) num_threads(threads)
#endif
    for (Index i = 0; i < n; ++i) fn(i);
    (void)threads;
}

// For the passes that do a few operations per particle (the equation of
// state, gravity, the integration, the push-back, binning): bound by memory
// and by waking the waiting threads rather than by arithmetic, so that for
// small runs one thread is faster; the line sits between the sizes where
// one thread and where two win (docs/performance.md). Each writes only to
// the particle it visits: the result is the same either way.
constexpr Index kLightParallelMin = Index(1) << 15;

template <class Fn>
void parallelForLight(Index n, int threads, Fn&& fn)
{
    if (n < kLightParallelMin || threads <= 1) {
        for (Index i = 0; i < n; ++i) fn(i);
        return;
    }
    parallelFor(n, threads, fn);
}

}  // namespace sph

namespace sph {

// Reduces over [0, n): each thread folds its share into a private copy of
// `init` with body(i, acc), then the copies are merged with merge(acc, part).
// Only for exact, order-free merges (min, max, first index): floating-point
// sums would change with the thread count.
template <class T, class Body, class Merge>
T parallelReduce(Index n, int threads, T init, Body&& body, Merge&& merge)
{
    T result = init;
#ifdef _OPENMP
#pragma omp parallel num_threads(threads)
    {
        T local = init;
#pragma omp for schedule(static) nowait
        for (Index i = 0; i < n; ++i) body(i, local);
#pragma omp critical(sph_parallel_reduce)
        merge(result, local);
    }
#else
    (void)threads;
    for (Index i = 0; i < n; ++i) body(i, result);
#endif
    return result;
}

}  // namespace sph

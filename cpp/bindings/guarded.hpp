// The solver as Python holds it: with a lock that serialises the calls of
// several Python threads into one simulation. Stepping releases the GIL, so
// without it two threads stepping one solver write the same arrays at once
// (a crash, or a corrupted heap).
//
// Every bound call into the solver takes the lock (`locked(&S::f)`, or a
// `Lock` at the top of a lambda). The numpy views of the state arrays do
// not: they are raw memory, sized once, so reading one while another thread
// steps sees a step in progress but never freed memory.
#pragma once

#include "sph/solver.hpp"

#include <pybind11/pybind11.h>

#include <mutex>
#include <utility>

namespace sphpy_bindings {

template <int D>
class Guarded : public sph::SphSolver<D> {
public:
    using sph::SphSolver<D>::SphSolver;
    // Recursive: a body's Python path, called while the solver steps, may
    // read the simulation it moves.
    mutable std::recursive_mutex mutex;
};

// Takes a solver's lock. A caller holding the GIL lets it go while it waits,
// so that the thread holding the lock can take the GIL (a Python path) and
// finish.
class Lock {
public:
    explicit Lock(std::recursive_mutex& m) : _lock(m, std::try_to_lock)
    {
        if (_lock.owns_lock()) return;
        if (PyGILState_Check()) {
            pybind11::gil_scoped_release nogil;
            _lock.lock();
        } else {
            _lock.lock();
        }
    }
    template <int D>
    explicit Lock(const Guarded<D>& s) : Lock(s.mutex)
    {
    }

private:
    std::unique_lock<std::recursive_mutex> _lock;
};

// A member function of the solver as a bound call that holds the lock.
template <int D, class R, class C, class... A>
auto locked(R (C::*f)(A...))
{
    return [f](Guarded<D>& s, A... a) -> R {
        Lock lock(s);
        return (s.*f)(std::forward<A>(a)...);
    };
}
template <int D, class R, class C, class... A>
auto locked(R (C::*f)(A...) const)
{
    return [f](const Guarded<D>& s, A... a) -> R {
        Lock lock(s);
        return (s.*f)(std::forward<A>(a)...);
    };
}

}  // namespace sphpy_bindings

// The periodic axes of the domain (Parameters::periodic): the nearest image
// of a pair across a seam, and particles or frames put back inside.
#pragma once

#include "sph/types.hpp"

#include <array>
#include <cmath>

namespace sph {

template <int D>
class PeriodicBox {
public:
    using VecD = Vec<D>;

    PeriodicBox() = default;
    PeriodicBox(const VecD& lo, const VecD& hi, const std::array<bool, D>& periodic)
        : _lo(lo), _hi(hi), _periodic(periodic)
    {
        for (int a = 0; a < D; ++a) {
            if (!periodic[a]) continue;
            _any = true;
            _period[a] = hi[a] - lo[a];
            _invPeriod[a] = 1 / _period[a];
        }
    }

    bool any() const { return _any; }
    bool periodic(int axis) const { return _periodic[std::size_t(axis)]; }

    // x_ij across a periodic seam to the nearest image (the axes that are not
    // periodic have L = 1 / L = 0 and keep x_ij as it is).
    VecD nearestImage(const VecD& xij) const
    {
        return xij - _period.cwiseProduct((xij.cwiseProduct(_invPeriod)).array().round().matrix());
    }

    // A point anywhere (a body particle or a body's frame, placed from a
    // pose) moved by whole periods into [lo, hi) along the periodic axes.
    VecD wrapped(VecD x) const
    {
        for (int a = 0; a < D; ++a) {
            if (!_periodic[std::size_t(a)]) continue;
            x[a] -= _period[a] * std::floor((x[a] - _lo[a]) * _invPeriod[a]);
        }
        return x;
    }

    // A fluid particle that crossed a periodic side in one step (less than a
    // period) re-enters at the other one.
    void wrapStep(VecD& x) const
    {
        for (int a = 0; a < D; ++a) {
            if (!_periodic[std::size_t(a)]) continue;
            Real& xa = x[a];
            if (xa < _lo[a])
                xa += _period[a];
            else if (xa >= _hi[a])
                xa -= _period[a];
        }
    }

private:
    VecD _lo = VecD::Zero(), _hi = VecD::Zero();
    VecD _period = VecD::Zero(), _invPeriod = VecD::Zero();  // L and 1/L along periodic axes, 0 elsewhere
    std::array<bool, D> _periodic{};
    bool _any = false;
};

}  // namespace sph

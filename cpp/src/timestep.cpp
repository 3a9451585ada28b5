// Time-step control (sph/timestep.hpp).
#include "sph/timestep.hpp"

#include <cmath>
#include <limits>

namespace sph {

template <int D>
TimeStepLimits TimeStepControl<D>::limits(const Parameters<D>& p, Real c, Real vmax, Real amax)
{
    const Real inf = std::numeric_limits<Real>::infinity();
    const Real h = p.h;
    TimeStepLimits l;
    // DFSPH's pressure is implicit: its CFL condition is on the flow speed alone, cfl h / |v|max.
    const bool dfsph = p.solver == Solver::DFSPH;
    const Real speed = dfsph ? vmax : c + vmax;
    l.acoustic = speed > 0 ? p.cfl * h / speed : inf;
    l.viscous = p.nu > 0 ? p.viscousFactor * h * h / p.nu : inf;
    l.force = amax > 0 && !dfsph ? p.forceFactor * std::sqrt(h / amax) : inf;
    return l;
}

template <int D>
void TimeStepControl<D>::choose(const TimeStepLimits& l, const Parameters<D>& p, double time)
{
    // max is exact, so the choice does not depend on the thread count.
    Real dt = l.acoustic;
    _reason = p.solver == Solver::DFSPH ? "cfl" : "acoustic";
    if (l.viscous < dt) dt = l.viscous, _reason = "viscous";
    if (l.force < dt) dt = l.force, _reason = "force";
    if (dt > p.dtMax) dt = p.dtMax, _reason = "dt_max";
    if (dt < p.dtMin) dt = p.dtMin, _reason = "dt_min", ++_minHits;
    if (_landing) {
        // Land on the output time: the last step ends there, and a last
        // stretch shorter than two steps is split in two equal ones rather
        // than leaving a sliver.
        const double left = _landAt - time;
        if (left <= dt)
            dt = static_cast<Real>(left), _reason = "output";
        else if (left < 2.0 * dt)
            dt = static_cast<Real>(left / 2), _reason = "output";
    }
    _dt = dt;
}

template class TimeStepControl<2>;
template class TimeStepControl<3>;

}  // namespace sph

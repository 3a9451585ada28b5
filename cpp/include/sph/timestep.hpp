// Time-step control: the stability conditions and the choice of an adaptive
// dt within them, landing on the output times.
//
//   acoustic  dt <= cfl h / (c0 + |v|max)   (DFSPH, implicit pressure: cfl h / |v|max)
//   viscous   dt <= viscousFactor h^2 / nu
//   force     dt <= forceFactor sqrt(h / |a|max)   (WCSPH only)
// clamped to [dtMin, dtMax].
#pragma once

#include "sph/parameters.hpp"
#include "sph/types.hpp"

#include <algorithm>

namespace sph {

struct TimeStepLimits {
    // [s]; +inf where a condition does not apply. Under DFSPH acoustic is the
    // CFL condition on the flow speed alone, cfl h / |v|max, and force is +inf.
    Real acoustic, viscous, force;
    Real stable() const { return std::min(acoustic, std::min(viscous, force)); }
};

template <int D>
class TimeStepControl {
public:
    // The three conditions for the largest speed and acceleration, c the speed of sound.
    static TimeStepLimits limits(const Parameters<D>& p, Real c, Real vmax, Real amax);

    void reset(const Parameters<D>& p)
    {
        _dt = p.dt;
        _reason = p.adaptive ? "adaptive" : "fixed";
    }
    // The dt of the next step from the conditions (after the forces, before
    // the integration: the force condition sees this step's accelerations);
    // the last step toward an output time lands on it.
    void choose(const TimeStepLimits& l, const Parameters<D>& p, double time);

    Real dt() const { return _dt; }
    void setDt(Real dt) { _dt = dt; }
    const char* reason() const { return _reason; }
    void setReason(const char* r) { _reason = r; }
    long long minHits() const { return _minHits; }
    void clearMinHits() { _minHits = 0; }
    // Adaptive steps shorten so as to land on `until` while landing (advanceTo).
    void landOn(double until) { _landAt = until, _landing = true; }
    void stopLanding() { _landing = false; }

private:
    Real _dt = 0;
    const char* _reason = "fixed";
    long long _minHits = 0;
    double _landAt = 0;
    bool _landing = false;
};

}  // namespace sph

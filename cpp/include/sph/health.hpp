// The health checks: what a failed one reports, the exception that carries
// it, and the check of a state.
//
// Checks, on the fluid particles, first offender of the first failing one:
//   non-finite      a position, velocity (density, pressure) that is not finite
//                   (also a dynamic body's particles: its pose comes from the fluid)
//   outside-domain  a position outside [domainMin, domainMax]
//   compression     rho > rho0 (1 + maxDensityError)   (with densities)
//   speed           |v| > c0
#pragma once

#include "sph/parameters.hpp"
#include "sph/state.hpp"
#include "sph/types.hpp"

#include <cstdio>
#include <stdexcept>
#include <string>

namespace sph {

struct Failure {
    std::string check;       // "non-finite", "outside-domain", "compression", "speed"
    long long step = 0;      // the step whose result failed the check
    double time = 0;         // simulated time at the end of that step [s]
    Index particle = -1;     // the first offending particle
    std::string values;      // its position, velocity, density and pressure
    double dtAllowed = 0;    // the largest dt the stability conditions allowed at the last good step [s]
    long long goodStep = 0;  // the step the solver went back to
    double goodTime = 0;
};

// Thrown by SphSolver::update() when a health check fails. The solver has
// already gone back to its last good state, so it can be inspected, given a
// smaller dt, and stepped on.
class SimulationUnstable : public std::runtime_error {
public:
    explicit SimulationUnstable(Failure f) : std::runtime_error(describe(f)), _failure(std::move(f)) {}
    const Failure& failure() const { return _failure; }

    static std::string describe(const Failure& f)
    {
        return "unstable: check '" + f.check + "' failed at step " + std::to_string(f.step) +
               " (t = " + num(f.time) + " s): particle " + std::to_string(f.particle) + " " + f.values +
               "; the largest stable dt at the last good step (" + std::to_string(f.goodStep) +
               ", t = " + num(f.goodTime) + " s) was " + num(f.dtAllowed) + " s";
    }

private:
    static std::string num(double v)
    {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.6g", v);
        return buf;
    }
    Failure _failure;
};

// Thrown inside a step when its state fails a check, caught by the solver,
// which rolls back and throws SimulationUnstable.
struct HealthCheckFailed {
    Failure failure;
};

// Checks the state (the densities and pressures too when withDensity); the
// particles of dynamic bodies from row bodyRows on (-1: none). Returns false
// and fills check, step, time, particle and values of `f` at a failure.
template <int D>
bool findFailure(const ParticleState<D>& s, const Parameters<D>& p, Real c, bool withDensity, Index bodyRows,
                 long long step, double time, int threads, Failure& f);

}  // namespace sph

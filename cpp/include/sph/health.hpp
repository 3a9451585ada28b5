// What a failed health check reports, and the exception that carries it.
#pragma once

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

}  // namespace sph

// Physical and numerical parameters of a weakly compressible SPH run, with the
// course's symbols and defaults (h = 0.5, rho0 = 1000, g = (0, -9.8),
// nu = 0.08, eta = 0.01, gamma = 7, dt = 0.0005).
//
// Units are SI throughout: lengths in metres, time in seconds, density in
// kg/m^D (the course's 2D "density" is a mass per area).
#pragma once

#include "sph/types.hpp"

#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace sph {

enum class Solver : std::uint8_t { WCSPH = 0, DFSPH = 1 };

inline const char* solverName(Solver s)
{
    return s == Solver::DFSPH ? "dfsph" : "wcsph";
}

template <int D>
struct Parameters {
    Real h = Real(0.5);           // smoothing length = particle spacing [m]; support 2h
    Real rho0 = Real(1000);       // rest density [kg/m^D]
    Vec<D> g = defaultGravity();  // body acceleration [m/s^2]
    // Gravity ramped in over the first gravityRamp seconds (0: at full
    // strength from the start): g(t) = g (sin((t / t_d - 1/2) pi) + 1) / 2
    // for t < t_d. Fluid sampled at rest density and let go under full
    // gravity rings with acoustic waves as it takes up its weight; a ramp
    // much longer than the acoustic period 4 H / c0 lets it settle without
    // them (validation.md, "common practice").
    Real gravityRamp = 0;
    Real nu = Real(0.08);  // kinematic viscosity of eq. 5 [m^2/s]; 0 removes the pass
    Real wallFriction =
        1;  // viscosity against boundary particles, as a fraction of nu: 1 no-slip, 0 free-slip
    // Eq. 5 weighs the pair (i, j) by m_j / rho_j in the force on i and by
    // m_i / rho_i in the force on j, so where densities differ (near a free
    // surface or a body) the two do not cancel and momentum drifts (2.5 % in
    // 0.5 s at nu = 0.08 for bodies thrown through a periodic box, test
    // "fluid-and-bodies-conserve-momentum"). symmetricViscosity weighs both by
    // m_j (1/rho_i + 1/rho_j) / 2 (Morris et al. 1997), the same where
    // densities agree, and exactly antisymmetric.
    bool symmetricViscosity = false;
    Real eta = Real(0.01);   // compressibility: speed of sound c0 = |g| / eta
    Real k = 0;              // EOS stiffness [Pa]; 0 means derive it as rho0 c0^2 / gamma
    Real gamma = Real(7);    // Tait exponent of eq. 3
    Real dt = Real(0.0005);  // time step [s] when not adaptive
    // Clamp eq. 3 at p >= 0. At the course's stiffness (k = 1.4e8 Pa) the
    // free surface's density deficit gives p ~ -k, whose pull (the tensile
    // instability) throws particles faster than sound within 50 steps of the
    // course scene; clamped, the scene runs with under 1 % compression
    // (test "solver/unclamped-tait-pressure-breaks-the-course-scene").
    bool clampPressure = true;

    // Adaptive time stepping: dt = min of the acoustic (CFL) condition
    // cfl h / (c0 + |v|max), the viscous condition viscousFactor h^2 / nu and
    // the force condition forceFactor sqrt(h / |a|max), within [dtMin, dtMax]
    // (Monaghan 1992; Morris et al. 1997).
    bool adaptive = false;
    Real cfl = Real(0.4);
    Real viscousFactor = Real(0.125);
    Real forceFactor = Real(0.25);
    Real dtMin = Real(1e-7);
    Real dtMax = Real(0.01);

    // Health checks, every checkEvery steps: non-finite state, fluid outside
    // the domain, compression rho/rho0 - 1 above maxDensityError, speed above
    // c0. (Density below rho0 is the free surface, not an error.)
    Real maxDensityError = Real(0.3);
    int checkEvery = 1;

    // Fluid rows are reordered by cell every sortEvery steps, so that
    // neighbours sit close in memory (0: never; rows keep their order).
    int sortEvery = 25;

    // The pressure solver: the course's weakly compressible Tait EOS, or
    // divergence-free SPH (Bender & Koschier 2015, 2017; sph/dfsph.hpp),
    // whose two Jacobi-style solves stop once the average density error
    // max(rho*/rho0 - 1, 0) is under densityTolerance (its largest under
    // peakDensityTolerance) and the average divergence error
    // max(D rho / Dt, 0) dt / rho0 (the density change over one step) under
    // divergenceTolerance, or after maxIterations / maxDivergenceIterations sweeps. With
    // dfsph, adaptive dt is the CFL condition on the flow speed,
    // cfl h / |v|max (with the viscous condition), not on the sound speed.
    Solver solver = Solver::WCSPH;
    Real densityTolerance = Real(0.001);
    Real peakDensityTolerance = Real(0.01);  // the largest max(rho*/rho0 - 1, 0) allowed (sph/dfsph.hpp)
    Real divergenceTolerance = Real(0.001);
    int maxIterations = 100;
    int maxDivergenceIterations = 100;

    Vec<D> domainMin = Vec<D>::Zero();      // lower corner of the domain [m]
    Vec<D> domainMax = defaultDomainMax();  // upper corner of the domain [m]
    bool walls = true;                      // the course's push-back walls (resolveCollision)
    // Periodic axes: particles leaving one side enter at the other, and
    // neighbours are found across the seam. The push-back walls act only
    // along axes that are not periodic.
    std::array<bool, D> periodic{};

    static Vec<D> defaultGravity()
    {
        Vec<D> v = Vec<D>::Zero();
        v[1] = Real(-9.8);
        return v;
    }
    static Vec<D> defaultDomainMax()
    {
        Vec<D> v = Vec<D>::Constant(32);
        v[0] = 48;  // the course's 48 x 32 grid of unit cells
        return v;
    }

    // Tait stiffness k of eq. 3: given, or from c0 = |g| / eta as in the course.
    Real stiffness() const
    {
        if (k > 0) return k;
        const Real c = g.norm() / eta;
        return rho0 * c * c / gamma;
    }
    // Gravity at time t [s], ramped in over the first gravityRamp seconds.
    Vec<D> gravityAt(double t) const
    {
        if (!(t < double(gravityRamp))) return g;
        const double s = 0.5 * (std::sin((t / double(gravityRamp) - 0.5) * 3.14159265358979323846) + 1);
        return Real(s) * g;
    }
    // Speed of sound c0 = sqrt(gamma k / rho0).
    Real soundSpeed() const { return std::sqrt(gamma * stiffness() / rho0); }
    // Particle mass m0 = rho0 h^D: the fluid is sampled at spacing h.
    Real particleMass() const { return rho0 * static_cast<Real>(std::pow(h, D)); }
    // The push-back walls sit half a spacing inside the domain edges.
    Vec<D> wallMin() const { return domainMin + Vec<D>::Constant(Real(0.5) * h); }
    Vec<D> wallMax() const { return domainMax - Vec<D>::Constant(Real(0.5) * h); }

    // Throws std::invalid_argument naming the first bad parameter and its value.
    void validate() const
    {
        positive("h", h);
        positive("rho0", rho0);
        positive("gamma", gamma);
        positive("dt", dt);
        positive("cfl", cfl);
        positive("viscous_factor", viscousFactor);
        positive("force_factor", forceFactor);
        positive("dt_min", dtMin);
        positive("dt_max", dtMax);
        if (dtMin > dtMax) fail("dt_min", dtMin, "must not exceed dt_max");
        positive("max_density_error", maxDensityError);
        if (sortEvery < 0) fail("sort_every", Real(sortEvery), "must be >= 0 (0: never reorder)");
        if (checkEvery < 0)
            fail("check_every", Real(checkEvery), "must be >= 0 (0 turns the health checks off)");
        positive("density_tolerance", densityTolerance);
        positive("peak_density_tolerance", peakDensityTolerance);
        positive("divergence_tolerance", divergenceTolerance);
        if (maxIterations < 1) fail("max_iterations", Real(maxIterations), "must be >= 1");
        if (maxDivergenceIterations < 0)
            fail("max_divergence_iterations", Real(maxDivergenceIterations),
                 "must be >= 0 (0: no divergence solve)");
        if (!(nu >= 0) || !std::isfinite(nu)) fail("nu", nu, "must be >= 0 and finite");
        if (!(wallFriction >= 0) || !std::isfinite(wallFriction))
            fail("wall_friction", wallFriction, "must be >= 0 and finite (1: no-slip, 0: free-slip)");
        if (!(k >= 0) || !std::isfinite(k)) fail("k", k, "must be >= 0 and finite (0 derives it from eta)");
        if (!(gravityRamp >= 0) || !std::isfinite(gravityRamp))
            fail("gravity_ramp", gravityRamp, "must be >= 0 and finite (0: full gravity from the start)");
        for (int a = 0; a < D; ++a)
            if (!std::isfinite(g[a])) fail("g", g[a], "must be finite");
        if (k == 0) {
            if (!(eta > 0) || !std::isfinite(eta))
                fail("eta", eta, "must be positive and finite when k is not given");
            if (!(g.norm() > 0))
                fail("eta", eta, "derives c0 = |g|/eta, but |g| = 0: give the stiffness k instead");
        }
        for (int a = 0; a < D; ++a) {
            if (!std::isfinite(domainMin[a])) fail("domain", domainMin[a], "lower corner must be finite");
            if (!std::isfinite(domainMax[a])) fail("domain", domainMax[a], "upper corner must be finite");
            if (!(domainMax[a] - domainMin[a] > h))
                fail("domain", domainMax[a] - domainMin[a], "extent must exceed h along every axis");
        }
    }

private:
    static void positive(const char* name, Real v)
    {
        if (!(v > 0) || !std::isfinite(v)) fail(name, v, "must be positive and finite");
    }
    [[noreturn]] static void fail(const char* name, Real v, const char* why)
    {
        std::ostringstream s;
        s << name << " = " << v << ": " << why;
        throw std::invalid_argument(s.str());
    }
};

}  // namespace sph

// Health checks, rollback to the last good state, adaptive time steps,
// restarts, and awkward inputs.
#include "check.hpp"
#include "helpers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

using sph::Index;
using sph::Real;
using Vec2 = sph::Vec<2>;

namespace {

std::vector<Vec2> courseBlock()
{
    return testing::lattice<2>(Vec2(0, 0), Vec2(16, 16), 0.5f);
}

bool allFinite(const sph::SphSolver<2>& s)
{
    for (Index i = 0; i < s.particleCount(); ++i)
        if (!s.positions()[i].allFinite() || !s.velocities()[i].allFinite() ||
            !std::isfinite(s.densities()[i]))
            return false;
    return true;
}

}  // namespace

TEST("stability/too-large-dt-fails-loudly-and-rolls-back")
{
    // dt = 1e-2 is 50x the acoustic limit of the course scene (0.4 h / c0 = 2e-4 s).
    sph::Parameters<2> p;
    p.dt = 1e-2f;
    sph::SphSolver<2> s(p);
    s.setParticles(courseBlock());
    bool thrown = false;
    try {
        s.step(1000);
    } catch (const sph::SimulationUnstable& e) {
        thrown = true;
        const sph::Failure& f = e.failure();
        CHECK(f.step > f.goodStep);
        CHECK(f.particle >= 0 && f.particle < s.fluidCount());
        CHECK(f.dtAllowed > 0 && f.dtAllowed < 1e-2);
        CHECK(std::string(e.what()).find("check '" + f.check + "' failed at step") != std::string::npos);
        CHECK(std::string(e.what()).find("largest stable dt") != std::string::npos);
        // Back at the last good state: finite, and the clock says where.
        CHECK(s.steps() == f.goodStep);
        CHECK_NEAR(s.time(), f.goodTime, 0);
        CHECK(allFinite(s));
        CHECK(s.lastFailure() != nullptr && s.lastFailure()->check == f.check);
    }
    CHECK(thrown);
}

TEST("stability/after-a-failure-a-smaller-dt-goes-on")
{
    // dt = 1e-2 s blows up within two steps; from the last good state, half
    // the dt that the stability conditions allowed there runs on.
    sph::Parameters<2> p;
    p.dt = 1e-2f;
    sph::SphSolver<2> s(p);
    s.setParticles(courseBlock());
    long long good = -1;
    try {
        s.step(1000);
    } catch (const sph::SimulationUnstable& e) {
        good = e.failure().goodStep;
        s.setTimeStep(Real(0.5) * Real(e.failure().dtAllowed));
    }
    CHECK(good >= 0);
    s.step(1000);  // no throw
    CHECK(s.steps() == good + 1000);
    CHECK(allFinite(s));
}

TEST("stability/compression-check-names-the-bound")
{
    // Two particles on top of each other in a resting block: rho = 1.91 rho0
    // there, far beyond the default bound of 30 %, and the first step's check
    // must say so.
    sph::SphSolver<2> s;
    auto block = courseBlock();
    block.push_back(block[100]);
    s.setParticles(block);
    bool thrown = false;
    try {
        s.step(5);
    } catch (const sph::SimulationUnstable& e) {
        thrown = true;
        CHECK(e.failure().check == "compression");
        CHECK(e.failure().particle == 100);
        CHECK(std::string(e.what()).find("max_density_error = 0.3") != std::string::npos);
        CHECK(s.steps() == 0);
    }
    CHECK(thrown);
}

TEST("stability/adaptive-dt-obeys-the-conditions-and-lands-on-times")
{
    sph::Parameters<2> p;
    p.adaptive = true;
    sph::SphSolver<2> s(p);
    s.setParticles(courseBlock());
    const Real acoustic = p.cfl * p.h / s.soundSpeed();
    s.advanceTo(0.05);
    CHECK_NEAR(s.time(), 0.05, 1e-9);
    CHECK(std::string(s.dtReason()) == "output" || std::string(s.dtReason()) == "acoustic");
    s.advanceTo(0.0733);
    CHECK_NEAR(s.time(), 0.0733, 1e-9);
    s.step(1);
    CHECK(s.dt() <= acoustic * (1 + 1e-6f));
    CHECK(s.dt() > 0.5f * acoustic);  // the flow is slow: the acoustic condition with |v| << c0
    CHECK(std::string(s.dtReason()) == "acoustic");
    CHECK(s.steps() > 0.05 / acoustic);
    CHECK(s.dtMinHits() == 0);
}

TEST("stability/adaptive-dt-reports-the-viscous-condition")
{
    sph::Parameters<2> p;
    p.adaptive = true;
    p.nu = 50;  // 0.125 h^2 / nu = 6.25e-4 s < 0.4 h / c0 at eta = 1 (c0 = 9.8 m/s: 0.02 s)
    p.eta = 1;
    sph::SphSolver<2> s(p);
    s.setParticles(courseBlock());
    s.step(3);
    CHECK(std::string(s.dtReason()) == "viscous");
    CHECK_NEAR(s.dt(), 0.125 * 0.25 / 50, 1e-9);
}

TEST("stability/dt-min-hits-are-counted")
{
    sph::Parameters<2> p;
    p.adaptive = true;
    p.dtMin = 1e-3f;  // far above the acoustic limit: every step is clamped up to dt_min
    p.dtMax = 1e-2f;
    sph::SphSolver<2> s(p);
    s.setParticles(courseBlock());
    // 3 steps at dt_min = 1e-3 s (CFL 4.9): too few for the block to break a health check, so the
    // steps are taken (an exception fails the case) and each one counts as a hit
    s.step(3);
    CHECK(s.dtMinHits() == 3);
    CHECK_NEAR(s.time(), 3e-3, 1e-9);
}

TEST("stability/restart-is-bit-identical")
{
    auto fresh = [] {
        sph::Parameters<2> p;
        p.adaptive = true;
        auto s = std::make_unique<sph::SphSolver<2>>(p);
        s->setParticles(courseBlock());
        return s;
    };
    auto straight = fresh();
    straight->step(150);
    const auto pos = straight->positions();
    const auto vel = straight->velocities();
    const double t = straight->time();
    const long long n = straight->steps();
    straight->step(150);

    auto resumed = fresh();
    resumed->positions() = pos;
    resumed->velocities() = vel;
    resumed->setClock(t, n);
    resumed->step(150);
    CHECK(resumed->positions() == straight->positions());
    CHECK(resumed->velocities() == straight->velocities());
    CHECK(resumed->time() == straight->time());
}

TEST("stability/threads-agree-with-adaptive-dt")
{
    auto run = [](int threads) {
        sph::Parameters<2> p;
        p.adaptive = true;
        sph::SphSolver<2> s(p);
        s.setThreads(threads);
        s.setParticles(courseBlock());
        s.advanceTo(0.03);
        return std::make_pair(s.positions(), s.steps());
    };
    CHECK(run(1) == run(2));
}

TEST("stability/awkward-inputs")
{
    {  // a single particle falls freely and lands on the wall
        sph::SphSolver<2> s;
        s.setParticles({Vec2(10, 10)});
        s.step(2000);
        CHECK(allFinite(s));
        CHECK(s.positions()[0][1] >= s.parameters().wallMin()[1]);
    }
    {  // particles exactly on top of one another, alone: r = 0 gives zero force, not NaN
        sph::SphSolver<2> s;
        s.setParticles({Vec2(5, 5), Vec2(5, 5), Vec2(5, 5.2f)});
        s.step(50);
        CHECK(allFinite(s));
    }
    {  // particles exactly on cell edges, on the walls and on the domain edge
        sph::SphSolver<2> s;
        std::vector<Vec2> pts;
        for (int i = 1; i <= 16; ++i)
            for (int j = 1; j <= 16; ++j) pts.emplace_back(Real(i), Real(j));  // cell corners
        pts.emplace_back(0.25f, 0.25f);  // exactly on the walls, at both corners
        pts.emplace_back(47.75f, 31.75f);
        pts.emplace_back(0.25f, 8);
        s.setParticles(pts);
        s.step(50);
        CHECK(allFinite(s));
    }
    {  // huge h: the domain is a single cell
        sph::Parameters<2> p;
        p.h = 30;
        p.walls = false;
        sph::SphSolver<2> s(p);
        CHECK(s.resX() == 1 && s.resY() == 1);
        s.setParticles({Vec2(10, 10), Vec2(20, 10)});
        s.step(10);
        CHECK(allFinite(s));
    }
}

TEST("stability/check-every-0-turns-the-checks-off")
{
    // dt = 1e-2 blows the course scene up within a few steps; with the checks
    // off nothing is judged, and an explicit checkHealth() is a no-op (it
    // used to take steps % 0).
    sph::Parameters<2> p;
    p.dt = 1e-2f;
    p.checkEvery = 0;
    sph::SphSolver<2> s(p);
    s.setParticles(courseBlock());
    s.checkHealth();
    const auto names = s.passNames();
    CHECK(std::find(names.begin(), names.end(), "checkHealth") == names.end());
    s.step(5);  // no SimulationUnstable
    s.checkHealth();
    CHECK(s.steps() == 5 && s.lastFailure() == nullptr);
}

TEST("stability/every-pass-runs-or-names-what-it-misses")
{
    // Each public pass, in an order no step takes, under both solvers: it
    // runs, or throws std::logic_error naming the pass (never a crash).
    for (const auto solver : {sph::Solver::WCSPH, sph::Solver::DFSPH}) {
        sph::Parameters<2> p;
        p.solver = solver;
        p.nu = 0.01f;
        sph::SphSolver<2> s(p);
        s.setParticles(courseBlock(), testing::lattice<2>(Vec2(20, 0), Vec2(22, 4), 0.5f));
        using S = sph::SphSolver<2>;
        const std::vector<std::pair<const char*, void (S::*)()>> passes = {
            {"pressureSolve", &S::pressureSolve},
            {"computeAlpha", &S::computeAlpha},
            {"applyViscousForce", &S::applyViscousForce},
            {"computeDensity", &S::computeDensity},
            {"buildNeighbor", &S::buildNeighbor},
            {"computeAlpha", &S::computeAlpha},
            {"computeDensity", &S::computeDensity},
            {"computeAlpha", &S::computeAlpha},
            {"computeAlpha", &S::computeAlpha},
            {"divergenceSolve", &S::divergenceSolve},
            {"computePressure", &S::computePressure},
            {"applyPressureForce", &S::applyPressureForce},
            {"applyViscousForce", &S::applyViscousForce},
            {"integrate", &S::integrate},
            {"pressureSolve", &S::pressureSolve},
            {"computeBodyForces", &S::computeBodyForces},
            {"checkHealth", &S::checkHealth},
            {"resolveCollision", &S::resolveCollision}};
        int thrown = 0;
        for (const auto& [name, pass] : passes) {
            try {
                (s.*pass)();
            } catch (const std::logic_error& e) {
                ++thrown;
                const std::string what = e.what();
                CHECK(what.rfind(name, 0) == 0 || what.find("buildNeighbor() first") != std::string::npos);
            }
        }
        CHECK(thrown > 0);
        CHECK(allFinite(s));
    }
}

// Stiff and extreme cases (issue: numerical stability). Each ends either
// stable (no check fires, state finite) or with SimulationUnstable and a
// finite last good state: never NaN, never another exception. Each case
// states which, with its fixed dt and with the adaptive dt (measured; the
// adaptive rule holds every case stable but the two packed too densely to
// start, which the compression check catches at step 0), so that a change
// either way fails. Small particle counts keep the table quick under the
// sanitizers.
#include "check.hpp"
#include "helpers.hpp"

#include <cmath>
#include <functional>
#include <iostream>

using sph::Index;
using sph::Real;
using Vec2 = sph::Vec<2>;

namespace {

enum class Expect { Stable, Unstable };

struct Case {
    std::string name;
    std::function<void(sph::Parameters<2>&)> edit;
    std::function<std::vector<Vec2>(const sph::Parameters<2>&)> fluid;
    long steps;
    Expect fixed;     // the outcome with the case's fixed dt
    Expect adaptive;  // ... and with dt = "adaptive"
};

std::vector<Vec2> smallBlock(const sph::Parameters<2>& p)
{
    // 8 x 8 m of water at spacing h in the corner of the course domain
    return testing::lattice<2>(Vec2(0, 0), Vec2(8, 8), p.h);
}

bool finiteState(const sph::SphSolver<2>& s)
{
    for (Index i = 0; i < s.particleCount(); ++i)
        if (!s.positions()[i].allFinite() || !s.velocities()[i].allFinite() ||
            !std::isfinite(s.densities()[i]) || !std::isfinite(s.pressures()[i]))
            return false;
    return true;
}

void runCase(const Case& c, bool adaptive)
{
    sph::Parameters<2> p;
    c.edit(p);
    p.adaptive = adaptive;
    sph::SphSolver<2> s(p);
    s.setParticles(c.fluid(p));
    const Index n = s.fluidCount();
    std::string outcome = "stable";
    try {
        s.step(c.steps);
    } catch (const sph::SimulationUnstable& e) {
        outcome = "unstable (" + e.failure().check + " at step " + std::to_string(e.failure().step) + ")";
    }
    std::cout << "  " << c.name << (adaptive ? " [adaptive]" : " [fixed]") << ": " << outcome << "\n";
    CHECK(finiteState(s));
    CHECK(s.fluidCount() == n);
    const bool stable = outcome == "stable";
    const Expect expected = adaptive ? c.adaptive : c.fixed;
    if (expected == Expect::Stable && !stable) check::fail(__FILE__, __LINE__, c.name + " should be stable");
    if (expected == Expect::Unstable && stable) check::fail(__FILE__, __LINE__, c.name + " should be caught");
}

const std::vector<Case>& cases()
{
    static const std::vector<Case> table = {
        // stiffness: c0 = |g| / eta from 98 m/s to 98 km/s (k up to 1.4e12 Pa)
        {"eta=0.1", [](auto& p) { p.eta = 0.1f; }, smallBlock, 300, Expect::Stable, Expect::Stable},
        {"eta=0.01", [](auto&) {}, smallBlock, 300, Expect::Stable, Expect::Stable},
        {"eta=0.001 dt=5e-4", [](auto& p) { p.eta = 0.001f; }, smallBlock, 300, Expect::Unstable,
         Expect::Stable},  // CFL 9.8
        {"eta=0.0001 dt=5e-4", [](auto& p) { p.eta = 0.0001f; }, smallBlock, 300, Expect::Unstable,
         Expect::Stable},  // CFL 98
        {"eta=0.0001 dt=1e-6", [](auto& p) { p.eta = 0.0001f, p.dt = 1e-6f; }, smallBlock, 200,
         Expect::Stable, Expect::Stable},
        {"gamma=1", [](auto& p) { p.gamma = 1; }, smallBlock, 300, Expect::Stable, Expect::Stable},
        // fixed dt from 1e-5 to 1e-2 at the course's stiffness (limit 2e-4 at cfl 0.4)
        {"dt=1e-5", [](auto& p) { p.dt = 1e-5f; }, smallBlock, 300, Expect::Stable, Expect::Stable},
        {"dt=1e-4", [](auto& p) { p.dt = 1e-4f; }, smallBlock, 300, Expect::Stable, Expect::Stable},
        {"dt=1e-3", [](auto& p) { p.dt = 1e-3f; }, smallBlock, 300, Expect::Stable,
         Expect::Stable},  // CFL 1.96: survives 300 steps here
        {"dt=1e-2", [](auto& p) { p.dt = 1e-2f; }, smallBlock, 300, Expect::Unstable, Expect::Stable},
        // a drop falling 25 m onto a thin pool (impact at ~22 m/s)
        {"fast impact", [](auto&) {},
         [](const auto& p) {
             auto pts = testing::lattice<2>(Vec2(0.25f, 0.25f), Vec2(47.75f, 1.25f), p.h);
             const auto drop = testing::lattice<2>(Vec2(22, 28), Vec2(26, 31.5f), p.h);
             pts.insert(pts.end(), drop.begin(), drop.end());
             return pts;
         },
         5000, Expect::Stable, Expect::Stable},
        // deep water: four times the course's column height
        {"deep water", [](auto& p) { p.domainMax = Vec2(48, 80); },
         [](const auto& p) { return testing::lattice<2>(Vec2(0, 0), Vec2(4, 64), p.h); }, 300, Expect::Stable,
         Expect::Stable},
        // viscosity: none, and so large that the viscous condition rules
        {"nu=0", [](auto& p) { p.nu = 0; }, smallBlock, 300, Expect::Stable, Expect::Stable},
        {"nu=500 dt=5e-4", [](auto& p) { p.nu = 500; }, smallBlock, 300, Expect::Unstable,
         Expect::Stable},  // 0.125 h^2 / nu = 6e-5
        // bad packing
        {"packed at h/2", [](auto&) {},
         [](const auto& p) { return testing::lattice<2>(Vec2(1, 1), Vec2(5, 5), p.h / 2); }, 300,
         Expect::Unstable, Expect::Unstable},
        {"jittered", [](auto&) {},
         [](const auto& p) {
             return testing::jittered(testing::lattice<2>(Vec2(1, 1), Vec2(9, 9), p.h), 0.2f, 3);
         },
         300, Expect::Unstable, Expect::Unstable},
        // resolution extremes and tiny sets
        {"tiny h", [](auto& p) { p.h = 0.02f, p.dt = 5e-6f, p.domainMax = Vec2(4, 4); },
         [](const auto& p) { return testing::lattice<2>(Vec2(0, 0), Vec2(0.6f, 0.6f), p.h); }, 100,
         Expect::Stable, Expect::Stable},
        {"huge h", [](auto& p) { p.h = 6; },
         [](const auto&) { return std::vector<Vec2>{Vec2(12, 12), Vec2(20, 12)}; }, 300, Expect::Stable,
         Expect::Stable},
        {"single particle", [](auto&) {}, [](const auto&) { return std::vector<Vec2>{Vec2(24, 16)}; }, 2000,
         Expect::Stable, Expect::Stable},
    };
    return table;
}

}  // namespace

TEST("extreme/fixed-dt")
{
    for (const auto& c : cases()) runCase(c, false);
}

TEST("extreme/adaptive-dt")
{
    for (const auto& c : cases()) runCase(c, true);
}

TEST("extreme/empty-fluid-set-is-a-clear-error")
{
    sph::SphSolver<2> s;
    CHECK_THROWS(s.setParticles(std::vector<Vec2>{}), std::invalid_argument, "fluid: the fluid set is empty");
}

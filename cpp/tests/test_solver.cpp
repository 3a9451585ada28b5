// The solver as a whole: parameters, passes, and the course scene.
#include "check.hpp"
#include "helpers.hpp"

#include <algorithm>
#include <cmath>

using sph::Index;
using sph::Real;
using Vec2 = sph::Vec<2>;

namespace {

// The course's initial setup: a 48 x 32 domain, a 16 x 16 block of unit
// cells in the bottom-left corner with 2 x 2 particles per cell.
std::vector<Vec2> courseBlock() { return testing::lattice<2>(Vec2(0, 0), Vec2(16, 16), 0.5f); }

}  // namespace

TEST("solver/course-defaults")
{
    sph::SphSolver<2> s;
    const auto& p = s.parameters();
    CHECK(p.h == 0.5f && p.rho0 == 1000 && p.nu == 0.08f && p.eta == 0.01f && p.gamma == 7 && p.dt == 0.0005f);
    CHECK_NEAR(s.soundSpeed(), 980.0, 1e-2);  // c = |g| / eta
    CHECK_NEAR(s.stiffness(), 1000.0 * 980 * 980 / 7, 1e2);
    CHECK_NEAR(s.mass(), 250.0, 1e-4);  // m0 = rho0 h^2
}

TEST("solver/bad-parameters-name-themselves")
{
    auto with = [](auto edit) {
        sph::Parameters<2> p;
        edit(p);
        return p;
    };
    CHECK_THROWS(sph::SphSolver<2>(with([](auto& p) { p.h = 0; })), std::invalid_argument, "h = 0");
    CHECK_THROWS(sph::SphSolver<2>(with([](auto& p) { p.h = -1; })), std::invalid_argument, "h = -1");
    CHECK_THROWS(sph::SphSolver<2>(with([](auto& p) { p.dt = 0; })), std::invalid_argument, "dt = 0");
    CHECK_THROWS(sph::SphSolver<2>(with([](auto& p) { p.rho0 = -5; })), std::invalid_argument, "rho0 = -5");
    CHECK_THROWS(sph::SphSolver<2>(with([](auto& p) { p.gamma = 0; })), std::invalid_argument, "gamma = 0");
    CHECK_THROWS(sph::SphSolver<2>(with([](auto& p) { p.nu = -1; })), std::invalid_argument, "nu = -1");
    CHECK_THROWS(sph::SphSolver<2>(with([](auto& p) { p.nu = NAN; })), std::invalid_argument, "nu = nan");
    CHECK_THROWS(sph::SphSolver<2>(with([](auto& p) { p.eta = 0; })), std::invalid_argument, "eta = 0");
    CHECK_THROWS(sph::SphSolver<2>(with([](auto& p) { p.g = Vec2::Zero(); })), std::invalid_argument, "give the stiffness k");
    CHECK_THROWS(sph::SphSolver<2>(with([](auto& p) { p.g[0] = INFINITY; })), std::invalid_argument, "g = inf");
    CHECK_THROWS(sph::SphSolver<2>(with([](auto& p) { p.domainMax = Vec2(0.1f, 5); })), std::invalid_argument, "domain");
    CHECK_THROWS(sph::SphSolver<2>(with([](auto& p) { p.h = 1e-4f; })), std::invalid_argument, "increase h");
}

TEST("solver/bad-particles-name-themselves")
{
    sph::SphSolver<2> s;
    CHECK_THROWS(s.setParticles(std::vector<Vec2>{}), std::invalid_argument, "fluid: the fluid set is empty");
    CHECK_THROWS(s.setParticles({Vec2(1, 1), Vec2(49, 1)}), std::invalid_argument, "fluid[1] = (49, 1)");
    CHECK_THROWS(s.setParticles({Vec2(1, NAN)}), std::invalid_argument, "fluid[0]");
    CHECK_THROWS(s.setParticles({Vec2(1, 1)}, {Vec2(-1, 0)}), std::invalid_argument, "boundary[0]");
    CHECK_THROWS(s.setParticles({Vec2(0.1f, 1)}), std::invalid_argument, "outside the push-back walls");
    CHECK_THROWS(s.step(-1), std::invalid_argument, "n = -1");
    CHECK_THROWS(s.setThreads(-2), std::invalid_argument, "threads = -2");
    CHECK_THROWS(s.update(), std::logic_error, "setParticles");
}

TEST("solver/passes-follow-the-scene")
{
    sph::SphSolver<2> s;
    s.setParticles(courseBlock());
    const std::vector<std::string> course = {"buildNeighbor",  "computeDensity",
                                             "computePressure", "checkHealth",
                                             "applyBodyForce",  "applyPressureAndViscousForce",
                                             "integrate",       "resolveCollision"};
    CHECK(s.passNames() == course);

    sph::Parameters<2> p;
    p.nu = 0;
    p.walls = false;
    p.checkEvery = 0;
    sph::SphSolver<2> lean(p);
    lean.setParticles(courseBlock(), testing::lattice<2>(Vec2(0, 0), Vec2(48, 0.5f), 0.5f));
    const std::vector<std::string> expected = {"buildNeighbor", "computeDensity+boundary", "computePressure",
                                               "applyBodyForce", "applyPressureForce+boundary", "integrate"};
    CHECK(lean.passNames() == expected);
}

TEST("solver/course-scene-runs-stable")
{
    // 2,000 steps (1 s) of the course scene: nothing non-finite, nobody
    // beyond the walls, the particle count and so the mass unchanged, and the
    // block has moved (gravity acts).
    sph::SphSolver<2> s;
    const auto block = courseBlock();
    s.setParticles(block);
    CHECK(s.fluidCount() == 1024);
    s.step(2000);
    CHECK(s.steps() == 2000);
    CHECK_NEAR(s.time(), 2000 * double(0.0005f), 1e-12);  // time sums the float dt in double
    const Vec2 lo = s.parameters().wallMin(), hi = s.parameters().wallMax();
    bool finite = true, inside = true;
    double maxRho = 0, sumY0 = 0, sumY = 0, maxX = 0;
    for (Index i = 0; i < s.fluidCount(); ++i) {
        const Vec2 x = s.positions()[i];
        finite &= x.allFinite() && s.velocities()[i].allFinite() && std::isfinite(s.densities()[i]);
        inside &= (x.array() >= lo.array()).all() && (x.array() <= hi.array()).all();
        maxRho = std::max(maxRho, double(s.densities()[i]));
        sumY0 += block[i][1];
        sumY += x[1];
        maxX = std::max(maxX, double(x[0]));
    }
    CHECK(finite);
    CHECK(inside);
    CHECK(maxRho < 1.3 * s.parameters().rho0);
    CHECK(sumY < sumY0);  // the centre of mass fell
    CHECK(maxX > 20);     // and the block spread along the floor
    CHECK(s.fluidCount() == 1024 && s.mass() * s.fluidCount() == Real(250 * 1024));
}

TEST("solver/boundary-particles-never-move")
{
    sph::Parameters<2> p;
    p.walls = false;
    sph::SphSolver<2> s(p);
    // A U-shaped tank three layers thick: floor, left and right walls.
    auto wall = testing::lattice<2>(Vec2(0, 0), Vec2(48, 1.5f), 0.5f);
    for (const Real x0 : {0.0f, 46.5f}) {
        const auto side = testing::lattice<2>(Vec2(x0, 1.5f), Vec2(x0 + 1.5f, 20), 0.5f);
        wall.insert(wall.end(), side.begin(), side.end());
    }
    s.setParticles(testing::lattice<2>(Vec2(1.5f, 1.5f), Vec2(9.5f, 9.5f), 0.5f), wall);
    s.step(400);
    for (Index b = 0; b < s.boundaryCount(); ++b) {
        CHECK(s.positions()[s.fluidCount() + b] == wall[b]);
        CHECK(s.velocities()[s.fluidCount() + b] == Vec2::Zero());
        CHECK(s.kinds()[s.fluidCount() + b] == sph::Kind::Boundary);
    }
    // The wall holds the fluid: nothing falls through the floor or passes the left wall.
    for (Index i = 0; i < s.fluidCount(); ++i) CHECK(s.positions()[i][1] > 1.5f && s.positions()[i][0] > 1.5f);
}

TEST("solver/threads-give-identical-results")
{
    auto run = [](int threads) {
        sph::SphSolver<2> s;
        s.setThreads(threads);
        s.setParticles(courseBlock());
        s.step(200);
        return s.positions();
    };
    CHECK(run(1) == run(2));
}

TEST("solver/unclamped-tait-pressure-breaks-the-course-scene")
{
    // Why clampPressure defaults to true: at the course's stiffness the
    // unclamped EOS gives the free surface p ~ -k (k = 1.4e8 Pa), and that
    // pull throws particles faster than sound within 50 steps; clamped, the
    // same 50 steps stay below 5 m/s.
    auto maxSpeedAfter50 = [](bool clamp) {
        sph::Parameters<2> p;
        p.clampPressure = clamp;
        sph::SphSolver<2> s(p);
        s.setParticles(courseBlock());
        s.step(50);
        double v = 0;
        for (sph::Index i = 0; i < s.fluidCount(); ++i) v = std::max(v, double(s.velocities()[i].norm()));
        return v;
    };
    CHECK(maxSpeedAfter50(false) > 100);
    CHECK(maxSpeedAfter50(true) < 5);
}

namespace {

// update()'s force pass visits the pairs its density pass kept; the public
// applyPressureForce() searches the cells. From the same state (positions and
// rows as update() found them), both must give every particle the same
// acceleration: a pair missed or visited twice would change it by about a
// twelfth of the pressure force, against float rounding of the sums' order
// (the test allows 1e-4 of the largest acceleration).
void checkKeptPairsGiveTheSearchedForces(Real spacing, long steps, bool expectKept)
{
    sph::Parameters<2> p;
    p.nu = 0;  // eq. 4 alone: one force pass either way
    p.sortEvery = 0;
    p.checkEvery = 0;  // (the dense block is far from stable; only its forces matter)
    sph::SphSolver<2> s(p);
    s.setParticles(testing::jittered(testing::lattice<2>(Vec2(1, 1), Vec2(17, 17), spacing), 0.2f * spacing, 7));
    s.step(steps);
    const std::vector<Vec2> x = s.positions(), v = s.velocities();
    s.update();
    CHECK(s.keptPairs().allKept() == expectKept);
    const std::vector<Vec2> kept = s.accelerations();

    sph::SphSolver<2> t(p);
    t.setParticles(x);
    std::copy(v.begin(), v.end(), t.velocities().begin());
    t.buildNeighbor();
    t.computeDensity();
    t.computePressure();
    t.applyBodyForce();
    t.applyPressureForce();
    double worst = 0, largest = 0;
    for (Index i = 0; i < s.fluidCount(); ++i) {
        worst = std::max(worst, double((kept[i] - t.accelerations()[i]).norm()));
        largest = std::max(largest, double(t.accelerations()[i].norm()));
    }
    CHECK(largest > 0);
    CHECK(worst <= 1e-4 * largest);
}

}  // namespace

TEST("solver/kept-pairs-give-the-searched-forces")
{
    checkKeptPairsGiveTheSearchedForces(0.5f, 3, true);  // rest spacing: about 12 neighbours, all kept
}

TEST("solver/a-chunk-too-dense-for-its-pairs-searches-again")
{
    // spacing 0.3 at h = 0.5: 35 neighbours a particle, more than the 23 a
    // chunk has room for, so every chunk falls back to the cell search
    checkKeptPairsGiveTheSearchedForces(0.3f, 0, false);
}

// DFSPH (sph/dfsph.hpp): at rest, momentum, the stopping rule, threads,
// allocation, 3D, bodies and bad parameters. (Dynamic bodies under DFSPH:
// tests/test_dfsph.py, Archimedes and momentum.)
#include "check.hpp"
#include "helpers.hpp"

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>
#include <memory>
#include <random>

// Every allocation of the test program, counted, so that a test can prove a
// steady-state step allocates nothing.
namespace {
std::atomic<long long> gAllocations{0};
}  // namespace

// (GCC sees malloc in operator new and free in operator delete through the
// inlined replacements and takes them for a mismatched pair: they are the pair.)
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void* operator new(std::size_t n)
{
    ++gAllocations;
    if (void* p = std::malloc(n ? n : 1)) return p;
    throw std::bad_alloc();
}
void operator delete(void* p) noexcept
{
    std::free(p);
}
void operator delete(void* p, std::size_t) noexcept
{
    ::operator delete(p);
}

using sph::Index;
using sph::Real;
using Vec2 = sph::Vec<2>;
using Vec3 = sph::Vec<3>;

namespace {

constexpr Real kH = 0.05f;

// A 1 m x 0.5 m column (20 x 10 particles at h = 0.05 m) in a tank whose
// floor and sides are three layers of boundary particles, the push-back
// walls off: the boundary particles hold the fluid.
struct Tank {
    sph::Parameters<2> params;
    std::vector<Vec2> fluid, walls;
};

Tank tank(Real height = 0.5f)
{
    Tank t;
    t.params.h = kH;
    t.params.nu = 0.01f;
    t.params.solver = sph::Solver::DFSPH;
    t.params.adaptive = true;
    t.params.dtMax = 0.005f;
    t.params.walls = false;
    t.params.domainMin = Vec2(-0.2f, -0.2f);
    t.params.domainMax = Vec2(1.2f, 1.0f);
    t.fluid = testing::lattice<2>(Vec2(0, 0), Vec2(1, height), kH);
    const Real w = 3 * kH;
    for (const Vec2& x : testing::lattice<2>(Vec2(-w, -w), Vec2(1 + w, 0.9f), kH))
        if (x[1] < 0 || x[0] < 0 || x[0] > 1) t.walls.push_back(x);
    return t;
}

double meanCompression(const sph::SphSolver<2>& s)
{
    double sum = 0;
    for (Index i = 0; i < s.fluidCount(); ++i) sum += std::max(double(s.densities()[i]) / 1000 - 1, 0.0);
    return sum / s.fluidCount();
}

Real maxSpeed(const sph::SphSolver<2>& s)
{
    Real v = 0;
    for (Index i = 0; i < s.fluidCount(); ++i) v = std::max(v, s.velocities()[i].norm());
    return v;
}

// The tank with gravity ramped in over 0.5 s, stepped to 2 s without
// damping, once for the tests that read it; over the last 0.5 s it gathers
// the time means of the floor's push on the fluid (sum_i m0 rho0 V_b kappa_i
// grad W_ib over the floor particles, y < 0) and of the pressure per row.
// (A step's kappa is what that step needs on top of the previous steps'
// push, so one step's pressure alternates with the solve's iteration count,
// 0 in a step that starts under the tolerance; the mean over steps is the
// pressure.)
struct Settled {
    std::unique_ptr<sph::SphSolver<2>> solver;
    double floorForce = 0;  // [N per metre]
    std::vector<double> rowPressure, rowHeight;
    double rmsSpeed = 0;  // sqrt of the time mean of the mean |v|^2
    long long steps = 0;
};

const Settled& settledTank()
{
    static Settled r = [] {
        Settled out;
        Tank t = tank();
        t.params.gravityRamp = 0.5f;
        out.solver = std::make_unique<sph::SphSolver<2>>(t.params);
        sph::SphSolver<2>& s = *out.solver;
        s.setParticles(t.fluid, t.walls);
        s.advanceTo(1.5);
        const Real rho0 = t.params.rho0;
        out.rowPressure.assign(10, 0);
        out.rowHeight.assign(10, 0);
        std::vector<double> count(10, 0);
        double time = 0;
        while (s.time() < 2.0 - 1e-9) {
            s.update();
            const double dt = s.dt();
            time += dt;
            for (Index i = 0; i < s.fluidCount(); ++i) {
                out.rmsSpeed += dt * s.velocities()[i].squaredNorm() / s.fluidCount();
                const Real kappa = s.pressures()[i] * rho0 / (s.densities()[i] * s.densities()[i]);
                s.forEachBoundaryNeighbor(s.positions()[i], [&](Index b, const Vec2& xib, Real r) {
                    // kappa_i + kappa_b with kappa_b = kappa_i - head (SphSolver::mirrorHead,
                    // capped here by this step's kappa_i where the solver takes the last step's)
                    const Real head = std::min(rho0 / s.densities()[i] * -9.8f * xib[1], kappa);
                    if (s.positions()[b][1] < 0)
                        out.floorForce -= dt * s.mass() * s.boundaryVolumes()[b - s.fluidCount()] *
                                          (2 * kappa - head) * s.kernel().grad_w(xib, r)[1];
                });
                const int row = std::min(9, std::max(0, int(s.positions()[i][1] / kH)));
                out.rowPressure[row] += dt * s.pressures()[i];
                out.rowHeight[row] += dt * s.positions()[i][1];
                count[row] += dt;
            }
        }
        out.floorForce /= time;
        out.rmsSpeed = std::sqrt(out.rmsSpeed / time);
        for (int k = 0; k < 10; ++k) out.rowPressure[k] /= count[k], out.rowHeight[k] /= count[k];
        out.steps = s.steps();
        return out;
    }();
    return r;
}

}  // namespace

TEST("dfsph/passes-are-the-named-solves")
{
    Tank t = tank();
    sph::SphSolver<2> s(t.params);
    s.setParticles(t.fluid, t.walls);
    const std::vector<std::string> want{"buildNeighbor",  "computeDensity+boundary",
                                        "computeAlpha",   "checkHealth",
                                        "chooseTimeStep", "divergenceSolve",
                                        "applyBodyForce", "applyViscousForce+boundary",
                                        "pressureSolve",  "integrate"};
    CHECK(s.passNames() == want);
}

TEST("dfsph/a-lattice-without-gravity-never-moves")
{
    // Periodic, no gravity: the lattice's density (1.00086 rho0) is under the
    // tolerance, so neither solve sweeps and nothing moves, exactly.
    sph::Parameters<2> p;
    p.h = 0.5f;
    p.g = Vec2::Zero();
    p.k = 1;  // (eta is unused by DFSPH, but validate() wants c0 from somewhere)
    p.solver = sph::Solver::DFSPH;
    p.adaptive = true;
    p.domainMax = Vec2(8, 6);
    p.periodic = {true, true};
    p.sortEvery = 0;  // rows keep their order
    sph::SphSolver<2> s(p);
    s.setParticles(testing::lattice<2>(Vec2(0, 0), Vec2(8, 6), 0.5f));
    const auto x0 = s.positions();
    s.step(50);
    CHECK(s.positions() == x0);
    CHECK(maxSpeed(s) == 0);
    CHECK(s.solverStats().pressureIterationsTotal == 0 && s.solverStats().divergenceIterationsTotal == 0);
    CHECK(s.dtReason() == std::string("dt_max"));  // |v| = 0: the CFL condition is no limit
}

TEST("dfsph/a-tank-at-rest-stays-at-rest-under-the-tolerance")
{
    // 2 s after the gravity ramp began, no damping: the column has taken up
    // its weight and stays put, its density error under the tolerance.
    // Measured: rms speed over 1.5-2 s 0.022 m/s (1 % of sqrt(|g| H) =
    // 2.2 m/s: the pressure of one step alternates with its iteration
    // count, a small jitter), max speed 0.045 m/s, mean compression 0.1 %.
    const Settled& r = settledTank();
    const sph::SphSolver<2>& s = *r.solver;
    const sph::SolverStats& st = s.solverStats();
    std::printf(
        "  dfsph tank at rest: rms speed %.4f m/s over 1.5-2 s, max %.4f at 2 s, mean compression %.5f\n",
        r.rmsSpeed, double(maxSpeed(s)), meanCompression(s));
    CHECK(st.unconvergedSteps == 0);
    CHECK(st.densityError <= s.parameters().densityTolerance);        // the solve's own (predicted) error
    CHECK(meanCompression(s) < 2 * s.parameters().densityTolerance);  // the summation density after the step
    CHECK(r.rmsSpeed < 0.05);
    CHECK(maxSpeed(s) < 0.1f);
    // dt = dt_max = 5 ms: the flow speed's CFL condition, not the sound
    // speed's (4e-4 s at c0 = 10 sqrt(|g| H)); 400 steps and the landings
    CHECK(r.steps <= 402);
}

TEST("dfsph/hydrostatic-floor-carries-the-column-and-pressure-grows-with-depth")
{
    // Time means over 1.5-2 s (settledTank): (1) the floor's push per metre
    // against the column's weight rho0 |g| H (H = 0.5 m): within 2 %, the
    // column is at rest on average, so its weight must rest on the floor;
    // (2) each row's pressure against rho0 |g| (H - y) at its mean height,
    // the bottom eight rows (of 10): within 5 %, the row next to the floor
    // included (the mirrored boundary particle's hydrostatic head,
    // SphSolver::mirrorHead); (3) the least-squares slope of the pressure
    // over rows 1-8 against rho0 |g|: within 5 %. The two top rows are the
    // free surface's, where the support is cut. Measured: floor -0.15 %,
    // rows 0-7 from -1.1 % to +3.8 % (the bottom row +1.6 %; 1.8 times
    // hydrostatic with the single-term mirror this replaced), slope +1.6 %.
    const Settled& r = settledTank();
    const double weight = 1000 * 9.8 * 0.5;
    double my = 0, mp = 0, syy = 0, syp = 0;
    for (int k = 1; k <= 8; ++k) my += r.rowHeight[k] / 8, mp += r.rowPressure[k] / 8;
    for (int k = 1; k <= 8; ++k)
        syy += (r.rowHeight[k] - my) * (r.rowHeight[k] - my),
            syp += (r.rowHeight[k] - my) * (r.rowPressure[k] - mp);
    const double slope = -syp / syy;
    std::printf("  dfsph tank rows p / (rho0 |g| (H - y)):");
    for (int k = 0; k < 10; ++k) std::printf(" %.3f", r.rowPressure[k] / (9800 * (0.5 - r.rowHeight[k])));
    std::printf("\n  floor force / weight %.4f, slope / rho0 |g| %.4f\n", r.floorForce / weight,
                slope / 9800);
    CHECK_NEAR(r.floorForce / weight, 1.0, 0.02);
    for (int k = 0; k < 8; ++k) CHECK_NEAR(r.rowPressure[k] / (9800 * (0.5 - r.rowHeight[k])), 1.0, 0.05);
    CHECK_NEAR(slope / 9800, 1.0, 0.05);
}

TEST("dfsph/momentum-is-conserved-without-walls")
{
    // Periodic, no gravity, no viscosity, a jittered (compressed) lattice
    // with random velocities: every sweep's pair term V (kappa_i + kappa_j)
    // grad W_ij is antisymmetric, so the total momentum only rounds.
    sph::Parameters<2> p;
    p.h = 0.5f;
    p.g = Vec2::Zero();
    p.k = 1e6f;  // c0 = 84 m/s for the speed check (DFSPH does not use it otherwise)
    p.nu = 0;
    p.solver = sph::Solver::DFSPH;
    p.dt = 0.01f;
    p.domainMax = Vec2(8, 6);
    p.periodic = {true, true};
    sph::SphSolver<2> s(p);
    s.setParticles(testing::jittered(testing::lattice<2>(Vec2(0, 0), Vec2(8, 6), 0.5f), 0.1f, 4));
    std::mt19937 rng(9);
    std::uniform_real_distribution<Real> u(-1, 1);
    for (Index i = 0; i < s.fluidCount(); ++i) s.velocities()[i] = Vec2(u(rng), u(rng));
    auto momentum = [&] {
        Eigen::Vector2d m = Eigen::Vector2d::Zero();
        for (Index i = 0; i < s.fluidCount(); ++i) m += s.velocities()[i].cast<double>();
        return m;
    };
    double scale = 0;
    for (Index i = 0; i < s.fluidCount(); ++i) scale += s.velocities()[i].norm();
    const Eigen::Vector2d m0 = momentum();
    s.step(20);
    CHECK(s.solverStats().pressureIterationsTotal > 0 && s.solverStats().divergenceIterationsTotal > 0);
    CHECK((momentum() - m0).norm() < 1e-5 * scale);
}

TEST("dfsph/the-solve-stops-at-the-tolerance")
{
    // Its error at the end is under the tolerance, and a ten times smaller
    // tolerance takes more sweeps over the same first ten steps (one step
    // alone may not tell: with the warm start the first steps need 1-2).
    long long sweeps[2] = {0, 0};
    for (int k = 0; k < 2; ++k) {
        Tank t = tank();
        t.params.densityTolerance = k == 0 ? 1e-3f : 1e-4f;
        t.params.peakDensityTolerance = 1;  // the average alone
        sph::SphSolver<2> s(t.params);
        s.setParticles(t.fluid, t.walls);
        s.step(10);
        const sph::SolverStats& st = s.solverStats();
        CHECK(st.converged && st.unconvergedSteps == 0);
        CHECK(st.densityError <= t.params.densityTolerance);
        CHECK(st.pressureIterations > 0 && st.pressureIterations < t.params.maxIterations);
        sweeps[k] = st.pressureIterationsTotal;
    }
    std::printf("  sweeps over 10 steps: %lld (1e-3), %lld (1e-4)\n", sweeps[0], sweeps[1]);
    CHECK(sweeps[1] > sweeps[0]);
}

TEST("dfsph/an-iteration-limit-is-reported")
{
    // One sweep cannot take up a column's weight: the step goes on with the
    // error above the tolerance and says so.
    Tank t = tank();
    t.params.maxIterations = 1;
    t.params.maxDivergenceIterations = 1;
    sph::SphSolver<2> s(t.params);
    s.setParticles(t.fluid, t.walls);
    s.step(5);
    const sph::SolverStats& st = s.solverStats();
    CHECK(!st.converged);
    CHECK(st.pressureIterations == 1);
    CHECK(st.densityError > t.params.densityTolerance || st.peakDensityError > t.params.peakDensityTolerance);
    CHECK(st.unconvergedSteps >= 1 && st.steps == 5);
}

TEST("dfsph/one-and-two-threads-are-bit-identical")
{
    std::vector<Vec2> x[2], v[2];
    for (int threads = 1; threads <= 2; ++threads) {
        Tank t = tank(0.8f);
        t.params.sortEvery = 7;
        sph::SphSolver<2> s(t.params);
        s.setThreads(threads);
        // a dam break: the column against the left wall, two thirds of the floor free
        std::vector<Vec2> column;
        for (const Vec2& p : t.fluid)
            if (p[0] < 0.4f) column.push_back(p);
        s.setParticles(column, t.walls);
        s.step(40);
        x[threads - 1] = s.positions();
        v[threads - 1] = s.velocities();
    }
    CHECK(std::memcmp(x[0].data(), x[1].data(), x[0].size() * sizeof(Vec2)) == 0);
    CHECK(std::memcmp(v[0].data(), v[1].data(), v[0].size() * sizeof(Vec2)) == 0);
}

TEST("dfsph/a-steady-step-allocates-nothing")
{
    Tank t = tank();
    t.params.sortEvery = 5;  // (the reordering included)
    sph::SphSolver<2> s(t.params);
    s.setThreads(1);
    s.setParticles(t.fluid, t.walls);
    s.step(10);
    const long long before = gAllocations.load();
    s.step(20);
    CHECK(gAllocations.load() - before == 0);
}

TEST("dfsph/course-walls-hold-a-dam-break")
{
    // The course's push-back walls are not in the solve: a particle that
    // would cross one stops on it. Without that the corner piled up to 40 %
    // compression within six steps; measured here: under 2 %.
    sph::Parameters<2> p;
    p.h = 0.025f;
    p.nu = 0.005f;
    p.solver = sph::Solver::DFSPH;
    p.adaptive = true;
    p.dtMax = 0.0025f;  // 0.1 h [s/m], as the study (validation/common.py)
    p.domainMax = Vec2(2.5f, 1.5f);
    sph::SphSolver<2> s(p);
    s.setParticles(testing::lattice<2>(Vec2(0.0125f, 0.0125f), Vec2(0.5125f, 1.0125f), 0.025f));
    s.advanceTo(0.3);
    Real rhoMax = 0;
    for (Index i = 0; i < s.fluidCount(); ++i) rhoMax = std::max(rhoMax, s.densities()[i]);
    CHECK(rhoMax < 1020);
    CHECK(s.solverStats().unconvergedSteps == 0);
    Real front = 0;
    for (Index i = 0; i < s.fluidCount(); ++i) front = std::max(front, s.positions()[i][0]);
    CHECK(front > 0.7f);  // it surges (Martin & Moyce: Z = 1.9 at T = 1.2, x = 0.95 m here)
}

TEST("dfsph/a-3d-tank-holds-its-column")
{
    // A 1 x 0.5 x 1 m column, ten layers (h = 0.05 m), in a tank of three
    // layers of boundary particles, gravity ramped in over 0.5 s; at 1.2 s
    // it holds its height and is nearly at rest. Measured: column mean
    // height 0.2487 m (0.25 - 0.5 % of it: the mirrored boundary keeps it
    // off the walls; the single-term mirror this replaced sank it to 0.2431),
    // rms speed 0.065 m/s (3 % of sqrt(|g| H) = 2.2 m/s), max 0.22 m/s,
    // mean compression 0.1 %. A 5-layer column (h = 0.1 m) does not settle
    // (rms 0.23-0.26 m/s with either mirror): too coarse for the 3D support.
    const Real h = 0.05f;
    sph::Parameters<3> p;
    p.h = h;
    p.nu = 0.01f;
    p.solver = sph::Solver::DFSPH;
    p.adaptive = true;
    p.dtMax = 0.005f;
    p.gravityRamp = 0.5f;
    p.walls = false;
    p.domainMin = Vec3(-0.4f, -0.4f, -0.4f);
    p.domainMax = Vec3(1.4f, 1.0f, 1.4f);
    const Real w = 3 * h;
    std::vector<Vec3> walls;
    for (const Vec3& x : testing::lattice<3>(Vec3(-w, -w, -w), Vec3(1 + w, 0.7f, 1 + w), h))
        if (x[1] < 0 || x[0] < 0 || x[0] > 1 || x[2] < 0 || x[2] > 1) walls.push_back(x);
    sph::SphSolver<3> s(p);
    s.setParticles(testing::lattice<3>(Vec3(0, 0, 0), Vec3(1, 0.5f, 1), h), walls);
    s.advanceTo(1.2);
    Real v = 0;
    double excess = 0, rms = 0, y = 0;
    for (Index i = 0; i < s.fluidCount(); ++i) {
        rms += s.velocities()[i].squaredNorm() / s.fluidCount();
        y += s.positions()[i][1] / s.fluidCount();
        v = std::max(v, s.velocities()[i].norm());
        excess += std::max(double(s.densities()[i]) / 1000 - 1, 0.0);
    }
    rms = std::sqrt(rms);
    std::printf("  3d tank: mean height %.4f m, rms speed %.3f m/s, max %.3f, mean compression %.5f\n", y,
                rms, double(v), excess / s.fluidCount());
    CHECK(s.solverStats().unconvergedSteps == 0);
    CHECK(excess / s.fluidCount() < 2 * p.densityTolerance);
    CHECK_NEAR(y, 0.25, 0.1 * h);  // within a tenth of a particle spacing
    CHECK(rms < 0.05 * 2.2);       // 5 % of sqrt(|g| H)
    CHECK(v < 0.3f * 2.2f);        // no particle escapes the column
}

TEST("dfsph/a-static-body-takes-part-and-feels-its-buoyancy")
{
    // A static block [0.4, 0.6] x [0.1, 0.3] m inside the column: its
    // particles enter both solves, so the fluid around it stays at the
    // tolerance and none gets into it.
    Tank t = tank();
    t.params.gravityRamp = 0.5f;
    sph::BodySpec<2> body;
    body.motion = sph::Motion::Static;
    body.particles = testing::lattice<2>(Vec2(0.4f, 0.1f), Vec2(0.6f, 0.3f), kH);
    std::vector<Vec2> fluid;
    for (const Vec2& x : t.fluid)
        if (!(x[0] > 0.4f && x[0] < 0.6f && x[1] > 0.1f && x[1] < 0.3f)) fluid.push_back(x);
    {
        sph::SphSolver<2> s(t.params);
        s.setParticles(fluid, t.walls, {body});
        s.advanceTo(0.6);
        CHECK(s.solverStats().unconvergedSteps == 0);
        CHECK(meanCompression(s) < 2 * t.params.densityTolerance);
        int inside = 0;
        for (Index i = 0; i < s.fluidCount(); ++i) {
            const Vec2& x = s.positions()[i];
            inside +=
                x[0] > 0.4f + kH / 2 && x[0] < 0.6f - kH / 2 && x[1] > 0.1f + kH / 2 && x[1] < 0.3f - kH / 2;
        }
        CHECK(inside == 0);
        // The fluid's force on the block (the reaction of the boundary term
        // its particles add to the constant-density solve), averaged over
        // t = 1-2 s, against its buoyancy rho0 |g| A = 392 N/m (A = 0.2 x
        // 0.2 m, the block's lattice cells). Measured: 0.99 of it, where
        // WCSPH in the same tank reads 0.97; 0.61-0.65 with Akinci's single
        // mirrored term this replaced (sph/dfsph.hpp). Bound: within 10 %,
        // DFSPH's first-order wall error at h / a = 1/4 of the block's side.
        // Sideways: Fx = 38 N/m measured, the column's sloshing past the
        // block (it swung from 9 to 46 N/m with changes that leave the
        // physics alone), so the bound is 15 % of the buoyancy.
        s.advanceTo(1.0);
        double fy = 0, fx = 0;
        const int n = 200;
        for (int k = 0; k < n; ++k) {
            s.advanceTo(1.0 + 0.005 * (k + 1));
            fy += s.body(0).force[1] / n;
            fx += s.body(0).force[0] / n;
        }
        const double buoyancy = 1000 * 9.8 * 0.2 * 0.2;
        std::printf("  dfsph buoyancy: Fy = %.1f N/m against %.1f, Fx = %.2f\n", fy, buoyancy, fx);
        CHECK_NEAR(fy / buoyancy, 1.0, 0.1);
        CHECK(std::abs(fx) < 0.15 * buoyancy);
    }
}

TEST("dfsph/bad-parameters-name-themselves")
{
    auto with = [](auto edit) {
        sph::Parameters<2> p;
        p.solver = sph::Solver::DFSPH;
        edit(p);
        return p;
    };
    CHECK_THROWS(sph::SphSolver<2>(with([](auto& p) { p.densityTolerance = 0; })), std::invalid_argument,
                 "density_tolerance = 0");
    CHECK_THROWS(sph::SphSolver<2>(with([](auto& p) { p.peakDensityTolerance = -1; })), std::invalid_argument,
                 "peak_density_tolerance = -1");
    CHECK_THROWS(sph::SphSolver<2>(with([](auto& p) { p.divergenceTolerance = NAN; })), std::invalid_argument,
                 "divergence_tolerance = nan");
    CHECK_THROWS(sph::SphSolver<2>(with([](auto& p) { p.maxIterations = 0; })), std::invalid_argument,
                 "max_iterations = 0");
    CHECK_THROWS(sph::SphSolver<2>(with([](auto& p) { p.maxDivergenceIterations = -3; })),
                 std::invalid_argument, "max_divergence_iterations = -3");
}

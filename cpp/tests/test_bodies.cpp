// Bodies: the mechanics of static, kinematic and dynamic solids (sph/bodies.hpp).
#include "check.hpp"
#include "helpers.hpp"

#include <cmath>
#include <random>

using sph::Index;
using sph::Real;
using Vec2 = sph::Vec<2>;
using Vec3 = sph::Vec<3>;

namespace {

sph::Parameters<2> quiet(Real size = 20)
{
    sph::Parameters<2> p;
    p.g = Vec2::Zero();
    p.k = 1e5f;  // eta needs |g| > 0; give the stiffness directly
    p.domainMin = Vec2(0, 0);
    p.domainMax = Vec2(size, size);
    p.walls = false;
    p.dt = 1e-3f;
    return p;
}

// A dynamic box body of lattice particles filling [lo, hi], density rho.
sph::BodySpec<2> boxBody(const Vec2& lo, const Vec2& hi, Real spacing, Real rho)
{
    sph::BodySpec<2> b;
    b.motion = sph::Motion::Dynamic;
    b.particles = testing::lattice<2>(lo, hi, spacing);
    const Vec2 size = hi - lo;
    b.pose.position = (lo + hi) / 2;
    b.mass = rho * size[0] * size[1];
    b.inertia = b.mass * size.squaredNorm() / 12;
    return b;
}

// sum over the fluid of m a_i plus the bodies' forces, against the sum of |m a_i|.
double netForceRatio(const sph::SphSolver<2>& s)
{
    Eigen::Vector2d net = Eigen::Vector2d::Zero();
    double scale = 0;
    for (Index i = 0; i < s.fluidCount(); ++i) {
        const Eigen::Vector2d f = double(s.mass()) * s.accelerations()[i].cast<double>();
        net += f;
        scale += f.norm();
    }
    for (const auto& b : s.bodies()) net += b.force.cast<double>();
    return net.norm() / scale;
}

}  // namespace

TEST("bodies/third-law-holds-to-rounding")
{
    // A jittered block of fluid around a dynamic box, no gravity, no walls:
    // the fluid's pair forces cancel among themselves (eq. 4 is
    // antisymmetric), so whatever the body pushes on the fluid must come
    // back as the body's force. Viscosity too: with one velocity for all
    // the fluid, the fluid-fluid terms of eq. 5 vanish exactly and only the
    // body's, moving at another velocity, remain.
    for (const Real nu : {0.0f, 0.5f}) {
        sph::Parameters<2> p = quiet();
        p.nu = nu;
        sph::SphSolver<2> s(p);
        auto fluid = testing::lattice<2>(Vec2(4, 4), Vec2(16, 16), 0.5f);
        std::vector<Vec2> kept;
        for (const auto& x : fluid)
            if (!(x[0] > 8.9f && x[0] < 11.1f && x[1] > 8.9f && x[1] < 11.1f))
                kept.push_back(x);  // h from the body
        if (nu == 0) kept = testing::jittered(kept, 0.1f, 7);
        sph::BodySpec<2> body = boxBody(Vec2(9, 9), Vec2(11, 11), 0.5f, 800);
        body.pose.velocity = Vec2(0.3f, -0.2f);
        body.pose.angularVelocity[0] = 0.4f;
        s.setParticles(kept, {}, {body});
        for (Index i = 0; i < s.fluidCount(); ++i) s.velocities()[i] = Vec2(-0.1f, 0.05f);
        s.buildNeighbor();
        s.computeDensity();
        s.computePressure();
        s.applyBodyForce();  // g = 0: resets the accelerations
        s.applyPressureForce();
        if (nu > 0) s.applyViscousForce();
        s.computeBodyForces();
        CHECK(s.body(0).force.norm() > 1);  // the body is pushed, and hard
        CHECK(netForceRatio(s) < 1e-5);
        // The torque is the sum of the particles' moments about the centroid.
        double torque = 0;
        for (Index k = 0; k < s.body(0).count; ++k) {
            const Vec2 r = s.positions()[s.body(0).first + k] - s.body(0).pose.position;
            const Vec2 f = s.bodyParticleForces()[k];
            torque += double(r[0]) * f[1] - double(r[1]) * f[0];
        }
        CHECK_NEAR(s.body(0).torque[0], torque, 1e-5 * (std::abs(torque) + s.body(0).force.norm()));
    }
}

TEST("bodies/forces-do-not-depend-on-the-thread-count")
{
    auto run = [](int threads) {
        sph::Parameters<2> p;
        p.domainMin = Vec2(0, 0);
        p.domainMax = Vec2(12, 12);
        p.walls = true;
        p.dt = 2e-4f;
        sph::SphSolver<2> s(p);
        s.setThreads(threads);
        auto fluid = testing::lattice<2>(Vec2(0.25f, 0.25f), Vec2(11.75f, 5.25f), 0.5f);
        s.setParticles(fluid, {}, {boxBody(Vec2(5, 6), Vec2(7, 7.5f), 0.5f, 500)});
        s.step(150);
        return s.body(0);
    };
    const auto a = run(1), b = run(2);
    CHECK(a.pose.position == b.pose.position);
    CHECK(a.pose.velocity == b.pose.velocity);
    CHECK(a.pose.angle == b.pose.angle);
    CHECK(a.force == b.force);
}

TEST("bodies/kinematic-particles-follow-the-path")
{
    // A bar turning about a pivot while the pivot slides: every particle at
    // x = X + R r, moving at v = V + omega x (R r), whatever the time.
    sph::SphSolver<2> s(quiet());
    sph::BodySpec<2> bar;
    bar.motion = sph::Motion::Kinematic;
    bar.particles = testing::lattice<2>(Vec2(8, 9.75f), Vec2(12, 10.25f), 0.5f);
    const Vec2 v(0.5f, 0.25f);
    const Real w = 1.5f;
    bar.path = [=](double t) {
        sph::Pose<2> q;
        q.position = Vec2(10, 10) + Real(t) * v;
        q.angle = Real(w * t);
        q.velocity = v;
        q.angularVelocity[0] = w;
        return q;
    };
    s.setParticles(testing::lattice<2>(Vec2(1, 1), Vec2(3, 3), 0.5f), {}, {bar});
    const auto local = s.body(0).local;
    CHECK_NEAR(local[0][0], -1.75, 1e-6);  // the body frame is the path's pose at t = 0
    s.step(400);
    const auto& b = s.body(0);
    const double t = s.time();
    CHECK_NEAR(b.pose.angle, w * t, 1e-5);
    double worst = 0, worstV = 0;
    for (Index k = 0; k < b.count; ++k) {
        const Eigen::Vector2d r = local[k].cast<double>();
        const double c = std::cos(w * t), sn = std::sin(w * t);
        const Eigen::Vector2d arm(c * r[0] - sn * r[1], sn * r[0] + c * r[1]);
        const Eigen::Vector2d x = Eigen::Vector2d(10, 10) + t * v.cast<double>() + arm;
        const Eigen::Vector2d u = v.cast<double>() + w * Eigen::Vector2d(-arm[1], arm[0]);
        worst = std::max(worst, (s.positions()[b.first + k].cast<double>() - x).norm());
        worstV = std::max(worstV, (s.velocities()[b.first + k].cast<double>() - u).norm());
    }
    CHECK(worst < 1e-4);  // float positions near 10 m
    CHECK(worstV < 1e-5);
    // (body rows never move in the arrays: the fluid rows were reordered, the body's were not)
    CHECK(s.ids()[b.first] == b.first);
}

TEST("bodies/kinematic-bodies-move-in-3d")
{
    // A plate spinning about z at a fixed point in 3D: the same placement
    // with a rotation matrix.
    sph::Parameters<3> p;
    p.domainMin = Vec3(0, 0, 0);
    p.domainMax = Vec3(8, 8, 8);
    p.walls = false;
    p.dt = 1e-4f;
    sph::SphSolver<3> s(p);
    sph::BodySpec<3> plate;
    plate.motion = sph::Motion::Kinematic;
    plate.particles = testing::lattice<3>(Vec3(3, 3, 3.75f), Vec3(5, 5, 4.25f), 0.5f);
    plate.path = [](double t) {
        sph::Pose<3> q;
        q.position = Vec3(4, 4, 4);
        const Real a = Real(2 * t);
        q.rotation << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
        q.angularVelocity = Vec3(0, 0, 2);
        return q;
    };
    s.setParticles(testing::lattice<3>(Vec3(1, 1, 1), Vec3(2, 2, 2), 0.5f), {}, {plate});
    s.step(100);
    const auto& b = s.body(0);
    const double a = 2 * s.time();
    const Vec3 r = b.local[0];
    const Vec3 x(Real(4 + std::cos(a) * r[0] - std::sin(a) * r[1]),
                 Real(4 + std::sin(a) * r[0] + std::cos(a) * r[1]), 4 + r[2]);
    CHECK((s.positions()[b.first] - x).norm() < 1e-5);
    CHECK_NEAR(s.velocities()[b.first][0], -2 * (x[1] - 4), 1e-5);
    sph::BodySpec<3> free = plate;
    free.motion = sph::Motion::Dynamic;
    free.mass = 1;
    free.inertia = 1;
    sph::SphSolver<3> s3(p);
    CHECK_THROWS(s3.setParticles(testing::lattice<3>(Vec3(1, 1, 1), Vec3(2, 2, 2), 0.5f), {}, {free}),
                 std::invalid_argument, "dynamic bodies are 2D only");
}

TEST("bodies/free-fall-is-symplectic-euler")
{
    // A dynamic body far from the fluid (one particle, in a corner) falls
    // and spins freely: after n steps of dt, symplectic Euler gives exactly
    // V = V0 + n g dt and X = X0 + n V0 dt + g dt^2 n (n + 1) / 2, which is
    // the analytic X0 + V0 t + g t^2 / 2 plus g dt t / 2; the angle turns at
    // the constant omega.
    sph::Parameters<2> p;
    p.domainMin = Vec2(0, 0);
    p.domainMax = Vec2(40, 40);
    p.dt = 1e-3f;
    p.nu = 0;
    sph::SphSolver<2> s(p);
    sph::BodySpec<2> box = boxBody(Vec2(18, 20), Vec2(22, 22), 0.5f, 500);
    box.pose.velocity = Vec2(1, 2);
    box.pose.angularVelocity[0] = 0.75f;
    s.setParticles({Vec2(1, 1)}, {}, {box});
    const long n = 1500;
    s.step(n);
    const auto& b = s.body(0);
    const double dt = 1e-3f, t = n * dt, g = -9.8f;
    // (float: each of the 1500 additions near 20 m rounds by up to 1e-6 m, the same way each time)
    CHECK_NEAR(b.pose.velocity[1], 2 + n * g * dt, 1e-3);
    CHECK_NEAR(b.pose.position[1], 21 + 2 * t + g * dt * dt * n * (n + 1) / 2, 2e-3);
    // below the analytic fall by g dt t / 2 = 7.4 mm: symplectic, not explicit, Euler (which is above by as
    // much)
    CHECK_NEAR(21 + 2 * t + 0.5 * g * t * t - b.pose.position[1], 0.5 * std::abs(g) * dt * t, 2e-3);
    CHECK_NEAR(b.pose.position[0], 20 + t, 2e-3);
    CHECK_NEAR(b.pose.angle, 0.75 * t, 1e-4);
    CHECK(b.force.norm() == 0);  // no fluid near it
}

TEST("bodies/volumes-are-the-body's-own-and-do-not-change-as-it-moves")
{
    // A body's volumes come from its own particles: the same next to a wall
    // as alone, and the same after it has moved (the number density of a
    // rigid body does not change). The fluid next to it then has the same
    // density wherever the body is: translate body and fluid together and
    // the densities agree.
    const auto bodyAt = [](const Vec2& lo) {
        sph::BodySpec<2> b;
        b.motion = sph::Motion::Kinematic;
        b.particles = testing::lattice<2>(lo, lo + Vec2(2, 2), 0.5f);
        b.path = [lo](double t) {
            sph::Pose<2> q;
            q.position = lo + Vec2(Real(0.5 * t), 0);
            q.velocity = Vec2(0.5f, 0);
            return q;
        };
        return b;
    };
    sph::Parameters<2> p = quiet();
    p.sortEvery = 0;  // fluid rows stay in order: the two runs compare row by row
    const auto wall = testing::lattice<2>(Vec2(2, 2), Vec2(18, 3.5f), 0.5f);
    sph::SphSolver<2> alone(p), byWall(p);
    alone.setParticles({Vec2(15, 15)}, {}, {bodyAt(Vec2(5, 8))});
    byWall.setParticles({Vec2(15, 15)}, wall, {bodyAt(Vec2(5, 3.5f))});  // resting on the wall
    const Index nw = byWall.wallCount();
    for (Index k = 0; k < alone.body(0).count; ++k)
        CHECK(alone.boundaryVolumes()[k] == byWall.boundaryVolumes()[nw + k]);
    // The max rule: every particle of the 4 x 4 lattice gets the volume of its densest, an interior
    // one, whose support (2h, h = spacing) holds the 3 x 3 block: V = h^2 / sum W h^2, the lattice
    // sum 10/(7 pi) (1 + 4 W(1) + 4 W(sqrt 2)) = 10/(7 pi) (2 + (2 - sqrt 2)^3) = 1.000862 (as
    // test_density.cpp's independent value); float rounding of nine terms is below 1e-6.
    const double latticeSum = 10 / (7 * M_PI) * (2 + std::pow(2 - std::sqrt(2.0), 3));
    for (Index k = 0; k < alone.body(0).count; ++k)
        CHECK_NEAR(alone.boundaryVolumes()[k] / 0.25, 1 / latticeSum, 1e-6);
    const std::vector<Real> before = alone.boundaryVolumes();
    alone.step(200);
    CHECK(alone.boundaryVolumes() == before);

    auto densityNear = [&](const Vec2& shift) {
        sph::SphSolver<2> s(p);
        std::vector<Vec2> fluid;
        for (const auto& x : testing::lattice<2>(Vec2(3, 3), Vec2(11, 11), 0.5f))
            if (!(x[0] > 6 && x[0] < 8 && x[1] > 6 && x[1] < 8)) fluid.push_back(x + shift);
        s.setParticles(fluid, {}, {bodyAt(Vec2(6, 6) + shift)});
        s.buildNeighbor();
        s.computeDensity();
        std::vector<Real> d(s.densities().begin(), s.densities().begin() + s.fluidCount());
        return d;
    };
    const auto here = densityNear(Vec2(0, 0)), there = densityNear(Vec2(6.5f, 4));
    for (std::size_t i = 0; i < here.size(); ++i) CHECK_NEAR(here[i], there[i], 2e-6 * here[i]);
}

TEST("bodies/a-dropped-body-rests-on-a-wall-without-entering-it")
{
    // No fluid near: a box dropped 2 m onto a wall of boundary particles
    // lands (particle centres one spacing apart: the surfaces touch) and
    // stays there; a second box dropped onto the first rests on it.
    sph::Parameters<2> p;
    p.domainMin = Vec2(0, 0);
    p.domainMax = Vec2(20, 20);
    p.walls = false;
    p.dt = 5e-4f;
    sph::SphSolver<2> s(p);
    const auto floor = testing::lattice<2>(Vec2(0, 0), Vec2(20, 1.5f), 0.5f);
    s.setParticles({Vec2(19, 19)}, floor,
                   {boxBody(Vec2(8, 3.5f), Vec2(10, 4.5f), 0.5f, 500),
                    boxBody(Vec2(8.5f, 7), Vec2(9.5f, 8), 0.5f, 800)});
    double closest = 1e9, closestPair = 1e9;
    for (int k = 0; k < 60; ++k) {
        s.step(100);
        const auto& a = s.body(0);
        const auto& b = s.body(1);
        for (Index i = a.first; i < a.first + a.count; ++i) {
            for (const auto& w : floor) closest = std::min(closest, double((s.positions()[i] - w).norm()));
            for (Index j = b.first; j < b.first + b.count; ++j)
                closestPair = std::min(closestPair, double((s.positions()[i] - s.positions()[j]).norm()));
        }
    }
    const auto& a = s.body(0);
    const auto& b = s.body(1);
    CHECK(closest > 0.45);  // never closer than 0.9 h
    CHECK(closestPair > 0.45);
    CHECK_NEAR(a.pose.position[1], 1.5 + 0.5, 0.06);  // bottom row h/2 above the wall top: resting on it
    CHECK_NEAR(b.pose.position[1], 2.5 + 0.5, 0.08);  // on top of the first
    CHECK(a.pose.velocity.norm() < 0.05 && b.pose.velocity.norm() < 0.05);
    CHECK(std::abs(a.pose.angle) < 0.01 && std::abs(b.pose.angle) < 0.01);
}

TEST("bodies/domain-walls-stop-a-body")
{
    // No boundary particles: a body thrown sideways meets the domain's
    // walls (where the push-back walls hold the fluid) and stays inside.
    sph::Parameters<2> p;
    p.domainMin = Vec2(0, 0);
    p.domainMax = Vec2(10, 10);
    p.dt = 1e-3f;
    sph::SphSolver<2> s(p);
    sph::BodySpec<2> b = boxBody(Vec2(4, 4), Vec2(6, 5), 0.5f, 500);
    b.pose.velocity = Vec2(8, 0);
    s.setParticles({Vec2(1, 9)}, {}, {b});
    Real lowest = 10, rightmost = 0;
    for (int k = 0; k < 30; ++k) {
        s.step(50);
        for (Index i = s.body(0).first; i < s.body(0).first + s.body(0).count; ++i) {
            lowest = std::min(lowest, s.positions()[i][1]);
            rightmost = std::max(rightmost, s.positions()[i][0]);
        }
    }
    CHECK(rightmost < 9.75f + 0.05f);
    CHECK(lowest > 0.25f - 0.05f);
    CHECK_NEAR(s.body(0).pose.position[1], 0.25 + 0.25,
               0.05);  // lying on the floor: bottom row on the wall plane
}

TEST("bodies/a-failing-step-puts-bodies-back")
{
    // dt 50x the acoustic limit: the health check fails and rolls back;
    // the body's pose and particles are those of the last good state.
    sph::Parameters<2> p;
    p.domainMin = Vec2(0, 0);
    p.domainMax = Vec2(16, 16);
    p.dt = 1e-2f;
    sph::SphSolver<2> s(p);
    s.setParticles(testing::lattice<2>(Vec2(0.25f, 0.25f), Vec2(15.75f, 6.25f), 0.5f), {},
                   {boxBody(Vec2(7, 6.5f), Vec2(9, 8.5f), 0.5f, 500)});
    bool thrown = false;
    try {
        s.step(200);
    } catch (const sph::SimulationUnstable& e) {
        thrown = true;
        const auto& b = s.body(0);
        CHECK(b.pose.allFinite());
        for (Index k = 0; k < b.count; ++k) {
            const Vec2 x = b.pose.position + b.pose.rotation * b.local[k];
            CHECK((s.positions()[b.first + k] - x).norm() < 1e-5f);
        }
        CHECK(s.steps() == e.failure().goodStep);
    }
    CHECK(thrown);
}

TEST("bodies/bad-bodies-are-clear-errors")
{
    sph::SphSolver<2> s(quiet());
    const std::vector<Vec2> fluid{Vec2(1, 1)};
    sph::BodySpec<2> b = boxBody(Vec2(5, 5), Vec2(6, 6), 0.5f, 500);
    b.mass = 0;
    CHECK_THROWS(s.setParticles(fluid, {}, {b}), std::invalid_argument, "bodies[0]: mass = 0");
    sph::BodySpec<2> k;
    k.motion = sph::Motion::Kinematic;
    k.particles = {Vec2(5, 5)};
    CHECK_THROWS(s.setParticles(fluid, {}, {k}), std::invalid_argument, "needs a path");
    k.path = [](double) {
        sph::Pose<2> q;
        q.position = Vec2(std::nan(""), 0);
        return q;
    };
    CHECK_THROWS(s.setParticles(fluid, {}, {k}), std::invalid_argument, "not finite");
    sph::BodySpec<2> empty;
    CHECK_THROWS(s.setParticles(fluid, {}, {empty}), std::invalid_argument, "bodies[0].particles");
    sph::BodySpec<2> outside;
    outside.particles = {Vec2(25, 5)};
    CHECK_THROWS(s.setParticles(fluid, {}, {outside}), std::invalid_argument, "bodies[0].particles[0]");
    // A path that leaves the domain fails the step before anything moves.
    k.path = [](double t) {
        sph::Pose<2> q;
        q.position = Vec2(Real(5 + 1000 * t), 5);
        return q;
    };
    s.setParticles(fluid, {}, {k});
    CHECK_THROWS(s.step(100), std::invalid_argument, "outside the domain");
    const long long steps = s.steps();
    const double t = s.time();
    CHECK_THROWS(s.update(), std::invalid_argument, "outside the domain");
    CHECK(s.steps() == steps && s.time() == t);
}

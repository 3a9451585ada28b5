// Momentum conservation of the pair forces (eq. 4 and eq. 5).
#include "check.hpp"
#include "helpers.hpp"

#include <cmath>
#include <random>

using sph::Index;
using sph::Real;
using Vec2 = sph::Vec<2>;

namespace {

sph::Parameters<2> noGravity()
{
    sph::Parameters<2> p;
    p.g = Vec2::Zero();
    p.k = 1e5f;  // eta needs |g| > 0; give the stiffness directly
    p.domainMin = Vec2(0, 0);
    p.domainMax = Vec2(20, 20);
    p.walls = false;
    return p;
}

// sum_i m a_i relative to sum_i m |a_i|: zero up to float rounding (~1e-7
// per term, accumulated over ~13 neighbours per particle and N particles).
double netForceRatio(const sph::SphSolver<2>& s)
{
    Eigen::Vector2d net = Eigen::Vector2d::Zero();
    double scale = 0;
    for (Index i = 0; i < s.fluidCount(); ++i) {
        net += s.accelerations()[i].cast<double>();
        scale += s.accelerations()[i].cast<double>().norm();
    }
    return net.norm() / scale;
}

}  // namespace

TEST("conservation/pressure-force-sums-to-zero")
{
    // A jittered block with free surfaces all round: densities and pressures
    // differ from particle to particle, but eq. 4 is antisymmetric in i, j.
    sph::SphSolver<2> s(noGravity());
    s.setParticles(testing::jittered(testing::lattice<2>(Vec2(5, 5), Vec2(12, 11), 0.5f), 0.12f, 11));
    s.buildNeighbor();
    s.computeDensity();
    s.computePressure();
    s.applyBodyForce();  // g = 0: resets the accelerations to zero
    s.applyPressureForce();
    CHECK(netForceRatio(s) < 1e-5);
    double maxA = 0;
    for (const auto& a : s.accelerations()) maxA = std::max(maxA, double(a.norm()));
    CHECK(maxA > 1);  // the forces are far from zero, only their sum vanishes
}

TEST("conservation/viscous-force-sums-to-zero-at-equal-density")
{
    // Eq. 5 weighs the pair (i, j) by 1 / rho_j, so it is antisymmetric only
    // where rho_i = rho_j. This checks that case: particles evenly spaced on a
    // ring all have the same neighbourhood, hence the same density, and carry
    // random velocities.
    sph::SphSolver<2> s(noGravity());
    std::vector<Vec2> ring;
    const int n = 60;
    const double R = 4.0;  // spacing 2 pi R / n = 0.42 < 2h
    for (int i = 0; i < n; ++i)
        ring.emplace_back(Real(10 + R * std::cos(2 * M_PI * i / n)),
                          Real(10 + R * std::sin(2 * M_PI * i / n)));
    s.setParticles(ring);
    std::mt19937 rng(5);
    std::uniform_real_distribution<Real> u(-1, 1);
    for (auto& v : s.velocities()) v = Vec2(u(rng), u(rng));
    s.buildNeighbor();
    s.computeDensity();
    double dmin = 1e30, dmax = 0;
    for (const Real d : s.densities()) dmin = std::min(dmin, double(d)), dmax = std::max(dmax, double(d));
    CHECK(dmax - dmin <= 1e-5 * dmax);  // equal densities, to rounding
    s.computePressure();                // (also gives the forces 1 / rho per particle)
    s.applyBodyForce();
    s.applyViscousForce();
    CHECK(netForceRatio(s) < 1e-5);
}

TEST("conservation/periodic-box-conserves-momentum")
{
    // A jittered periodic box with random velocities: pressure forces sum to
    // zero (eq. 4 is antisymmetric whatever the densities); the viscous ones
    // too once the jitter is zero and so all densities are equal.
    for (const Real jitter : {0.1f, 0.0f}) {
        sph::Parameters<2> p = noGravity();
        p.domainMax = Vec2(8, 6);
        p.periodic = {true, true};
        sph::SphSolver<2> s(p);
        s.setParticles(testing::jittered(testing::lattice<2>(Vec2(0, 0), Vec2(8, 6), 0.5f), jitter, 4));
        std::mt19937 rng(9);
        std::uniform_real_distribution<Real> u(-1, 1);
        for (auto& v : s.velocities()) v = Vec2(u(rng), u(rng));
        s.buildNeighbor();
        s.computeDensity();
        s.computePressure();
        s.applyBodyForce();
        s.applyPressureForce();
        // (On the perfect lattice the pressure forces themselves vanish, so
        // their ratio is rounding over rounding: only the jittered box says something.)
        if (jitter > 0) CHECK(netForceRatio(s) < 1e-5);
        if (jitter == 0) {
            s.applyBodyForce();
            s.applyViscousForce();
            CHECK(netForceRatio(s) < 1e-5);
        }
    }
}

// The same template in three dimensions: grid, density, conservation, a run.
#include "check.hpp"
#include "helpers.hpp"

#include <algorithm>
#include <cmath>
#include <random>

using sph::Index;
using sph::Real;
using Vec3 = sph::Vec<3>;

namespace {

sph::Parameters<3> box3(Real size)
{
    sph::Parameters<3> p;
    p.domainMin = Vec3::Zero();
    p.domainMax = Vec3::Constant(size);
    p.g = Vec3(0, -9.8f, 0);
    return p;
}

// The 3D cubic spline written out in double precision, independent of the code.
double cubic3d(double r, double h)
{
    const double q = r / h, s = 1.0 / (M_PI * h * h * h);
    if (q < 1) return s * (1 - 1.5 * q * q + 0.75 * q * q * q);
    if (q < 2) return s * 0.25 * std::pow(2 - q, 3);
    return 0;
}

}  // namespace

TEST("3d/grid-neighbours-equal-brute-force")
{
    sph::Parameters<3> p = box3(6);
    p.walls = false;
    sph::SphSolver<3> s(p);
    CHECK(s.resX() == 6 && s.resY() == 6 && s.resZ() == 6);
    CHECK(s.idx1d(1, 2, 3) == 1 + 6 * (2 + 3 * 6));
    std::mt19937 rng(4);
    std::uniform_real_distribution<Real> u(0, 6);
    std::vector<Vec3> pts;
    for (int i = 0; i < 1500; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
    for (int i = 0; i <= 6; ++i)
        pts.emplace_back(Real(i), Real(i), Real(6 - i));  // cell corners and domain corners
    s.setParticles(pts);
    s.buildNeighbor();
    const auto& x = s.positions();
    const Real sr2 = s.kernel().supportRadius2();
    long long pairs = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        std::vector<Index> found, brute;
        s.forEachFluidNeighbor(x[i], [&](Index j, const Vec3&, Real) { found.push_back(j); });
        for (std::size_t j = 0; j < x.size(); ++j)
            if ((x[i] - x[j]).squaredNorm() < sr2) brute.push_back(Index(j));
        std::sort(found.begin(), found.end());
        CHECK(found == brute);
        pairs += Index(brute.size());
    }
    CHECK(pairs > 3 * Index(x.size()));
}

TEST("3d/lattice-density-is-the-lattice-sum")
{
    const double h = 0.5;
    double sum = 0;
    for (int k = -3; k <= 3; ++k)
        for (int j = -3; j <= 3; ++j)
            for (int i = -3; i <= 3; ++i) sum += cubic3d(h * std::sqrt(double(i * i + j * j + k * k)), h);
    const double expected = 1000 * h * h * h * sum;  // m0 = rho0 h^3
    CHECK_NEAR(expected / 1000, 1.0, 0.01);
    sph::Parameters<3> p = box3(6);
    sph::SphSolver<3> s(p);
    CHECK_NEAR(s.mass(), 1000 * 0.125, 1e-4);
    CHECK_NEAR(s.kernel().normalisation(), 1 / (M_PI * 0.125), 1e-5);
    s.setParticles(testing::lattice<3>(Vec3::Zero(), Vec3::Constant(6), Real(h)));
    s.buildNeighbor();
    s.computeDensity();
    int interior = 0;
    for (Index i = 0; i < s.fluidCount(); ++i) {
        const Vec3 x = s.positions()[i];
        if (x.minCoeff() < 1.5f || x.maxCoeff() > 4.5f) continue;
        ++interior;
        CHECK_NEAR(s.densities()[i], expected, 3e-6 * expected);
    }
    CHECK(interior > 100);
}

TEST("3d/pressure-and-viscous-forces-conserve-momentum")
{
    sph::Parameters<3> p = box3(8);
    p.g = Vec3::Zero();
    p.k = 1e5f;
    p.periodic = {true, true, true};
    p.walls = false;
    sph::SphSolver<3> s(p);
    s.setParticles(testing::lattice<3>(Vec3::Zero(), Vec3::Constant(8), 0.5f));  // equal densities everywhere
    std::mt19937 rng(8);
    std::uniform_real_distribution<Real> u(-1, 1);
    for (auto& v : s.velocities()) v = Vec3(u(rng), u(rng), u(rng));
    s.buildNeighbor();
    s.computeDensity();
    s.computePressure();
    s.applyBodyForce();
    s.applyViscousForce();
    Eigen::Vector3d net = Eigen::Vector3d::Zero();
    double scale = 0;
    for (const auto& a : s.accelerations()) net += a.cast<double>(), scale += a.cast<double>().norm();
    CHECK(net.norm() < 1e-5 * scale);
    CHECK(scale > 1);
}

TEST("3d/a-block-falls-and-stays-in-the-tank")
{
    sph::Parameters<3> p = box3(8);
    p.domainMax = Vec3(12, 8, 4);
    sph::SphSolver<3> s(p);
    s.setParticles(testing::lattice<3>(Vec3(0.25f, 0.25f, 0.25f), Vec3(4.25f, 4.25f, 3.75f), 0.5f));
    s.step(400);
    const Vec3 lo = p.wallMin(), hi = p.wallMax();
    double maxRho = 0;
    for (Index i = 0; i < s.fluidCount(); ++i) {
        const Vec3 x = s.positions()[i];
        CHECK(x.allFinite() && (x.array() >= lo.array()).all() && (x.array() <= hi.array()).all());
        maxRho = std::max(maxRho, double(s.densities()[i]));
    }
    CHECK(maxRho < 1.05 * 1000);
}

// The neighbour grid against a brute-force search.
#include "check.hpp"
#include "helpers.hpp"

#include <algorithm>
#include <random>

using sph::Index;
using sph::Real;
using Vec2 = sph::Vec<2>;

namespace {

sph::Parameters<2> gridParams()
{
    sph::Parameters<2> p;
    p.h = 0.5f;  // cells of 2h = 1
    p.domainMin = Vec2(0, 0);
    p.domainMax = Vec2(10, 8);
    p.walls = false;  // particles on the domain edge are the point here
    return p;
}

// Random points, plus points exactly on cell faces, cell corners and every
// domain edge, where an off-by-one cell index would lose neighbours.
std::vector<Vec2> awkwardPoints()
{
    std::mt19937 rng(7);
    std::uniform_real_distribution<Real> ux(0, 10), uy(0, 8);
    std::vector<Vec2> pts;
    for (int i = 0; i < 600; ++i) pts.emplace_back(ux(rng), uy(rng));
    for (int i = 0; i <= 10; ++i)
        for (int j = 0; j <= 8; ++j) pts.emplace_back(Real(i), Real(j));  // corners, incl. domain corners
    for (int i = 0; i < 60; ++i) {
        pts.emplace_back(Real(i % 11), uy(rng));  // on vertical faces, x = 0 and x = 10 included
        pts.emplace_back(ux(rng), Real(i % 9));   // on horizontal faces, y = 0 and y = 8 included
    }
    return pts;
}

}  // namespace

TEST("grid/geometry")
{
    sph::SphSolver<2> s(gridParams());
    CHECK(s.resX() == 10);
    CHECK(s.resY() == 8);
    CHECK(s.idx1d(2, 3) == 2 + 3 * 10);
    // The course grid: 48 x 32 cells of size 2h = 1.
    sph::SphSolver<2> course;
    CHECK(course.resX() == 48);
    CHECK(course.resY() == 32);
}

TEST("grid/neighbours-equal-brute-force")
{
    sph::SphSolver<2> s(gridParams());
    s.setParticles(awkwardPoints());
    s.buildNeighbor();  // (reorders the rows by cell, too)
    const auto& pts = s.positions();

    // Every particle is in exactly one cell, the one its position names.
    std::size_t binned = 0;
    for (int j = 0; j < s.resY(); ++j)
        for (int i = 0; i < s.resX(); ++i)
            for (const Index p : s.pidxInGrid()[s.idx1d(i, j)]) {
                ++binned;
                CHECK(s.grid().cellIndex(pts[p]) == s.idx1d(i, j));
            }
    CHECK(binned == pts.size());

    const Real sr2 = s.kernel().supportRadius2();
    long long pairs = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        std::vector<Index> found, brute;
        s.forEachFluidNeighbor(pts[i], [&](Index j, const Vec2& xij, Real r) {
            found.push_back(j);
            CHECK_NEAR(xij.norm(), r, 1e-6);
        });
        for (std::size_t j = 0; j < pts.size(); ++j)
            if ((pts[i] - pts[j]).squaredNorm() < sr2) brute.push_back(Index(j));
        std::sort(found.begin(), found.end());
        CHECK(std::adjacent_find(found.begin(), found.end()) == found.end());  // no duplicates
        CHECK(found == brute);
        pairs += Index(brute.size());
    }
    CHECK(pairs > 10 * Index(pts.size()));  // the test really compares neighbourhoods
}

TEST("grid/rebuild-after-motion")
{
    // After particles move, the next build forgets their old cells.
    sph::SphSolver<2> s(gridParams());
    auto pts = testing::jittered(testing::lattice<2>(Vec2(1, 1), Vec2(4, 4), 0.5f), 0.1f, 3);
    s.setParticles(pts);
    s.buildNeighbor();
    for (auto& x : s.positions()) x += Vec2(5, 3);
    s.buildNeighbor();
    std::size_t binned = 0;
    for (Index c = 0; c < s.grid().cellCount(); ++c) binned += s.pidxInGrid()[c].size();
    CHECK(binned == pts.size());
    for (Index i = 0; i < s.fluidCount(); ++i) {
        const auto cell = s.pidxInGrid()[s.grid().cellIndex(s.positions()[i])];
        CHECK(std::find(cell.begin(), cell.end(), i) != cell.end());
    }
}

TEST("grid/outside-and-nan-stay-in-range")
{
    // A particle that left the domain (or went NaN) is binned in an edge
    // cell rather than indexing outside the grid.
    sph::Grid<2> g(Vec2(0, 0), Vec2(10, 8), 1);
    CHECK(g.cellIndex(Vec2(-5, -5)) == g.idx1d(0, 0));
    CHECK(g.cellIndex(Vec2(50, 50)) == g.idx1d(9, 7));
    CHECK(g.cellIndex(Vec2(NAN, 3.5f)) == g.idx1d(0, 3));
    CHECK(g.cellIndex(Vec2(INFINITY, -INFINITY)) == g.idx1d(9, 0));
}

TEST("grid/periodic-neighbours-equal-brute-force-nearest-image")
{
    // Periodic along x only, then along both axes: neighbours across a seam
    // are found, with x_ij the nearest image. Domain lengths that are not a
    // multiple of 2h test the widened periodic cells.
    for (const bool py : {false, true}) {
        sph::Parameters<2> p = gridParams();
        p.domainMax = Vec2(10.3f, 8.6f);
        p.periodic = {true, py};
        sph::SphSolver<2> s(p);
        std::mt19937 rng(11);
        std::uniform_real_distribution<Real> ux(0, 10.3f), uy(0, 8.6f);
        std::vector<Vec2> pts;
        for (int i = 0; i < 700; ++i) pts.emplace_back(ux(rng), uy(rng));
        for (int i = 0; i < 20; ++i)
            pts.emplace_back(0, uy(rng)), pts.emplace_back(10.3f, uy(rng)), pts.emplace_back(ux(rng), 0);
        s.setParticles(pts);
        s.buildNeighbor();
        pts = s.positions();  // rows reordered by cell
        const Vec2 L(10.3f, 8.6f);
        const Real sr2 = s.kernel().supportRadius2();
        long long seam = 0;
        for (std::size_t i = 0; i < pts.size(); ++i) {
            std::vector<std::pair<Index, Real>> found, brute;
            s.forEachFluidNeighbor(pts[i], [&](Index j, const Vec2& xij, Real r) {
                found.emplace_back(j, xij[0]);
                CHECK_NEAR(xij.norm(), r, 1e-5);
            });
            for (std::size_t j = 0; j < pts.size(); ++j) {
                Vec2 d = pts[i] - pts[j];
                d[0] -= L[0] * std::round(d[0] / L[0]);
                if (py) d[1] -= L[1] * std::round(d[1] / L[1]);
                if (d.squaredNorm() < sr2) {
                    brute.emplace_back(Index(j), d[0]);
                    seam += std::fabs(pts[i][0] - pts[j][0]) > 5;
                }
            }
            std::sort(found.begin(), found.end());
            CHECK(found.size() == brute.size());
            for (std::size_t k = 0; k < std::min(found.size(), brute.size()); ++k) {
                CHECK(found[k].first == brute[k].first);
                CHECK_NEAR(found[k].second, brute[k].second, 1e-4);
            }
        }
        CHECK(seam > 100);  // many pairs really are across the x seam
    }
}

TEST("grid/periodic-axis-needs-three-cells")
{
    sph::Parameters<2> p = gridParams();
    p.domainMax = Vec2(2.5f, 8);
    p.periodic = {true, false};
    CHECK_THROWS(sph::SphSolver<2>{p}, std::invalid_argument, "periodic: axis 0");
}

TEST("grid/periodic-particles-wrap")
{
    sph::Parameters<2> p = gridParams();
    p.periodic = {true, true};
    p.g = Vec2(5, -3);
    p.nu = 0;
    sph::SphSolver<2> s(p);
    s.setParticles({Vec2(9.9f, 0.05f)});
    s.velocities()[0] = Vec2(4, -2);
    s.step(100);  // travels (0.21, -0.10) m in 0.05 s: across both seams
    const Vec2 x = s.positions()[0];
    CHECK(x[0] >= 0 && x[0] < 10 && x[1] >= 0 && x[1] < 8);
    CHECK(x[0] < 1 && x[1] > 7);
}

TEST("grid/rows-are-reordered-by-cell-and-ids-follow")
{
    sph::Parameters<2> p;
    p.sortEvery = 1;
    sph::SphSolver<2> sorted(p);
    p.sortEvery = 0;
    sph::SphSolver<2> unsorted(p);
    // a shuffled block: the first build must put its rows in cell order
    auto block = testing::lattice<2>(Vec2(0.25f, 0.25f), Vec2(16.25f, 16.25f), 0.5f);
    std::mt19937 rng(2);
    std::shuffle(block.begin(), block.end(), rng);
    sorted.setParticles(block);
    unsorted.setParticles(block);
    sorted.step(50);
    unsorted.step(50);

    sorted.buildNeighbor();
    for (Index i = 1; i < sorted.fluidCount(); ++i)
        CHECK(sorted.grid().cellIndex(sorted.positions()[i - 1]) <=
              sorted.grid().cellIndex(sorted.positions()[i]));
    std::vector<int> seen(sorted.fluidCount(), 0);
    for (Index i = 0; i < sorted.fluidCount(); ++i) ++seen[sorted.ids()[i]];
    CHECK(std::all_of(seen.begin(), seen.end(), [](int n) { return n == 1; }));  // a permutation
    for (Index i = 0; i < unsorted.fluidCount(); ++i) CHECK(unsorted.ids()[i] == i);

    // The same particles in another memory order: the same motion, up to
    // the rounding of sums taken in another order (1e-7 relative per step).
    double worst = 0;
    for (Index i = 0; i < sorted.fluidCount(); ++i)
        worst =
            std::max(worst, double((sorted.positions()[i] - unsorted.positions()[sorted.ids()[i]]).norm()));
    CHECK(worst < 1e-3);
}

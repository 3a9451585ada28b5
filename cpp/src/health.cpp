// The health checks (sph/health.hpp).
#include "sph/health.hpp"

#include "sph/parallel.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace sph {

namespace {
// The first offending particle of each check (INT32_MAX: none), in one pass.
struct FirstOffenders {
    Index nonFinite = std::numeric_limits<Index>::max();
    Index outside = std::numeric_limits<Index>::max();
    Index compressed = std::numeric_limits<Index>::max();
    Index fast = std::numeric_limits<Index>::max();
};

template <int D>
std::string describeParticle(const ParticleState<D>& s, Index i, bool withDensity)
{
    std::ostringstream m;
    m.precision(6);
    m << "(" << (i < s.nFluid ? "fluid" : "boundary") << ") at x = (" << s.pos[i].transpose() << "), v = ("
      << s.vel[i].transpose() << ")";
    if (withDensity) m << ", rho = " << s.d[i] << ", p = " << s.p[i];
    return m.str();
}
}  // namespace

template <int D>
bool findFailure(const ParticleState<D>& s, const Parameters<D>& p, Real c, bool withDensity, Index bodyRows,
                 long long step, double time, int threads, Failure& f)
{
    const Vec<D> lo = p.domainMin, hi = p.domainMax;
    const Real rhoMax = p.rho0 * (1 + p.maxDensityError);
    const Real c2 = c * c;
    const FirstOffenders h = parallelReduce(
        s.nFluid, threads, FirstOffenders{},
        [&](Index i, FirstOffenders& acc) {
            const Vec<D>& x = s.pos[i];
            const Real v2 = s.vel[i].squaredNorm();
            const bool finite = x.allFinite() && std::isfinite(v2) &&
                                (!withDensity || (std::isfinite(s.d[i]) && std::isfinite(s.p[i])));
            if (!finite)
                acc.nonFinite = std::min(acc.nonFinite, i);
            else if ((x.array() < lo.array()).any() || (x.array() > hi.array()).any())
                acc.outside = std::min(acc.outside, i);
            if (withDensity && s.d[i] > rhoMax) acc.compressed = std::min(acc.compressed, i);
            if (v2 > c2) acc.fast = std::min(acc.fast, i);
        },
        [](FirstOffenders& r, const FirstOffenders& part) {
            r.nonFinite = std::min(r.nonFinite, part.nonFinite);
            r.outside = std::min(r.outside, part.outside);
            r.compressed = std::min(r.compressed, part.compressed);
            r.fast = std::min(r.fast, part.fast);
        });

    const Index none = std::numeric_limits<Index>::max();
    Index nonFinite = h.nonFinite;
    if (nonFinite == none && bodyRows >= 0)
        for (Index b = bodyRows; b < s.count() && nonFinite == none; ++b)
            if (!s.pos[b].allFinite() || !s.vel[b].allFinite()) nonFinite = b;
    const char* check = nullptr;
    Index bad = none;
    if (nonFinite != none)
        check = "non-finite", bad = nonFinite;
    else if (h.outside != none)
        check = "outside-domain", bad = h.outside;
    else if (h.compressed != none)
        check = "compression", bad = h.compressed;
    else if (h.fast != none)
        check = "speed", bad = h.fast;
    if (!check) return true;

    f = Failure();
    f.check = check;
    f.step = step;
    f.time = time;
    f.particle = s.ids[bad];
    std::ostringstream why;
    why.precision(6);
    if (f.check == "compression")
        why << "; rho / rho0 - 1 = " << (s.d[bad] / p.rho0 - 1)
            << " > max_density_error = " << p.maxDensityError;
    else if (f.check == "speed")
        why << "; |v| = " << s.vel[bad].norm() << " m/s > c0 = " << c << " m/s";
    else if (f.check == "outside-domain")
        why << "; the domain is [" << lo.transpose() << "] - [" << hi.transpose() << "]";
    f.values = describeParticle(s, bad, withDensity) + why.str();
    return false;
}

template bool findFailure<2>(const ParticleState<2>&, const Parameters<2>&, Real, bool, Index, long long,
                             double, int, Failure&);
template bool findFailure<3>(const ParticleState<3>&, const Parameters<3>&, Real, bool, Index, long long,
                             double, int, Failure&);

}  // namespace sph

// DFSPH's passes: the stiffness factors and the two Jacobi-style solves
// (Bender & Koschier 2015, 2017). The equations are in sph/dfsph.hpp; the
// rest of the step (neighbours, density, body force, viscosity,
// integration, collisions, health) is SphSolver's own passes.
#include "sph/solver.hpp"

#include "sph/parallel.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <limits>
#include <stdexcept>

namespace sph {

template <int D>
void SphSolver<D>::configureDfsph()
{
    const std::size_t n = std::size_t(_nFluid);
    _alpha.assign(n, 0);
    _kappa.assign(n, 0);
    _kappaSum.assign(n, 0);
    _source.assign(n, 0);
    _vstar.assign(n, VecD::Zero());
    _kappaLast.assign(n, 0);
    _kappaDiv.assign(n, 0);
    _mirrorAcc.assign(n, VecD::Zero());
    _pairStart.assign(n + 1, 0);
    _pairSplit.assign(n, 0);
    _stats = SolverStats();

    const bool boundary = boundaryCount() > 0;
    _passes.clear();
    _passes.push_back({"buildNeighbor", &SphSolver::buildNeighbor, 0});
    // (computeDensity also counts the neighbour pairs that computeAlpha keeps)
    _passes.push_back(
        {boundary ? "computeDensity+boundary" : "computeDensity", &SphSolver::computeDensity, 0});
    _passes.push_back({"computeAlpha", &SphSolver::computeAlpha, 0});
    if (_params.checkEvery > 0) _passes.push_back({"checkHealth", &SphSolver::checkHealth, 0});
    if (_params.adaptive) _passes.push_back({"chooseTimeStep", &SphSolver::chooseTimeStep, 0});
    if (_params.maxDivergenceIterations > 0)
        _passes.push_back({"divergenceSolve", &SphSolver::divergenceSolve, 0});
    _passes.push_back({"applyBodyForce", &SphSolver::applyBodyForce, 0});
    _forcePass = nullptr;
    if (_params.nu > 0) {
        _forcePass = boundary ? &SphSolver::pairViscousPass<true> : &SphSolver::pairViscousPass<false>;
        _passes.push_back({boundary ? "applyViscousForce+boundary" : "applyViscousForce", _forcePass, 0});
    }
    _passes.push_back({"pressureSolve", &SphSolver::pressureSolve, 0});
    if (!_bodies.empty()) _passes.push_back({"computeBodyForces", &SphSolver::computeBodyForces, 0});
    if (_movingBodies) _passes.push_back({"integrateBodies", &SphSolver::integrateBodies, 0});
    _passes.push_back({"integrate", &SphSolver::integrate, 0});
    if (_movingBodies) _passes.push_back({"moveBodies", &SphSolver::moveBodies, 0});
    if (_params.walls) _passes.push_back({"resolveCollision", &SphSolver::resolveCollision, 0});
}

template <int D>
void SphSolver<D>::setWarmStart(const std::vector<Real>& kappa)
{
    if (_params.solver != Solver::DFSPH)
        throw std::invalid_argument("warm start: only the dfsph solver has one");
    if (kappa.size() != std::size_t(_nFluid))
        throw std::invalid_argument("warm start: expected " + std::to_string(_nFluid) + " values, got " +
                                    std::to_string(kappa.size()));
    for (const Real k : kappa)
        if (!(k >= 0) || !std::isfinite(k))
            throw std::invalid_argument("warm start: kappa = " + std::to_string(k) +
                                        " must be >= 0 and finite");
    std::copy(kappa.begin(), kappa.end(), _kappaSum.begin());
}

template <int D>
void SphSolver<D>::computeAlpha()
{
    boundaryCount() > 0 ? alphaPass<true>() : alphaPass<false>();
}

template <int D>
template <bool WithBoundary>
void SphSolver<D>::alphaPass()
{
    // The step's neighbour pairs, searched once here and kept for every sweep
    // of both solves (the positions do not move until integrate): for each
    // fluid particle i its fluid neighbours j, then its boundary neighbours
    // b, each with V_j grad W_ij (V_j = h^D, or the Akinci volume V_b).
    // Sizes grow only: a steady state reuses the storage.
    // (computeDensity counted each particle's pairs into _pairStart[i + 1]
    // and _pairSplit[i].) With viscosity, eq. 5's F(r) is kept per pair too.
    const int threads = resolveThreads(_threads);
    const Real vf = _m0 / _params.rho0;
    const VecD g = _params.gravityAt(_time);
    const bool visc = _params.nu > 0;
    _pairStart[0] = 0;
    for (Index i = 0; i < _nFluid; ++i) _pairStart[std::size_t(i) + 1] += _pairStart[i];
    const std::size_t pairs = std::size_t(_pairStart[std::size_t(_nFluid)]);
    if (pairs > _pairRow.capacity()) {  // (a denser state than any before: room for a quarter more)
        _pairRow.reserve(pairs + pairs / 4);
        _pairGrad.reserve(pairs + pairs / 4);
        if (visc) _pairVisc.reserve(pairs + pairs / 4);
    }
    _pairRow.resize(pairs);
    _pairGrad.resize(pairs);
    if (visc) _pairVisc.resize(pairs);
    // alpha_i = 1 / (|sum_j V_j grad W_ij + sum_b V_b grad W_ib|^2 + sum_j |V_j grad W_ij|^2),
    // 1 / rho_i for the viscous force pass (computePressure's job under WCSPH),
    // and the boundary term's hydrostatic part (mirrorHead), fixed for the step.
    parallelFor(_nFluid, threads, [&](Index i) {
        const VecD& xi = _pos[i];
        Index k = _pairStart[i];
        VecD sum = VecD::Zero(), head = VecD::Zero();
        Real squares = 0;
        forEachFluidNeighbor(xi, [&](Index j, const VecD& xij, Real r) {
            const VecD gw = vf * _kernel.grad_w(xij, r);
            if (visc) _pairVisc[std::size_t(k)] = viscousFactor(r);
            _pairRow[std::size_t(k)] = j;
            _pairGrad[std::size_t(k++)] = gw;
            sum += gw;
            squares += gw.squaredNorm();
        });
        _pairSplit[i] += _pairStart[i];  // (from a count to the row of the first boundary pair)
        _invRho[i] = 1 / _d[i];
        if constexpr (WithBoundary) {
            _kappaLast[i] = _kappaSum[i];
            forEachBoundaryNeighbor(xi, [&](Index j, const VecD& xij, Real r) {
                const VecD gw = _bvol[j - _nFluid] * _kernel.grad_w(xij, r);
                if (visc) _pairVisc[std::size_t(k)] = viscousFactor(r);
                _pairRow[std::size_t(k)] = j;
                _pairGrad[std::size_t(k++)] = gw;
                sum += gw;
                head += mirrorHead(_invRho[i], g, xij, _kappaLast[i]) * gw;
            });
            _mirrorAcc[i] = head;
        }
        const Real denominator = sum.squaredNorm() + squares;
        _alpha[i] = denominator > Real(1e-6) * vf * vf / (_params.h * _params.h) ? 1 / denominator : 0;
    });
}

template <int D>
template <bool WithBoundary>
void SphSolver<D>::pairViscousPass()
{
    // eq. 5 as forcePass has it (a_i += 2 nu m0 sum_j F(r) / rho_j (v_i - v_j),
    // the boundary particles with V_b and wallFriction), over the pairs
    // alphaPass kept rather than a second neighbour search.
    const Real scale = 2 * _params.nu * _m0;
    const Real wallScale = 2 * _params.nu * _params.wallFriction;
    const bool wallVisc = wallViscosity();
    parallelFor(_nFluid, resolveThreads(_threads), [&](Index i) {
        const VecD& vi = _vel[i];
        const Index begin = _pairStart[i], split = _pairSplit[i], end = _pairStart[std::size_t(i) + 1];
        const ViscousWeight weight = viscousWeight(i);
        VecD fv = VecD::Zero();
        for (Index k = begin; k < split; ++k) {
            const Index j = _pairRow[k];
            fv += (_pairVisc[k] * weight(_invRho[j])) * (vi - _vel[j]);
        }
        VecD a = scale * fv;
        if constexpr (WithBoundary) {
            if (wallVisc) {
                VecD bv = VecD::Zero();
                for (Index k = split; k < end; ++k) {
                    const Index b = _pairRow[k];
                    bv += (_bvol[b - _nFluid] * _pairVisc[k]) * (vi - _vel[b]);
                }
                a += wallScale * bv;
            }
        }
        _acc[i] += a;
    });
}

template <int D>
template <bool WithBoundary, bool Predicted>
double SphSolver<D>::sourcePass()
{
    // Predicted: the constant-density source rho*_i / rho0 - 1, with v* = v + dt a.
    // Otherwise: the divergence source (D rho_i / Dt) / rho0 [1/s], zero at the
    // free surface (fewer neighbours than a full support's three quarters).
    // Both clamped at 0; returns their average, summed in row order in double.
    // Over the pairs alphaPass kept.
    const Real dt = _dt;
    const Real invRho0 = 1 / _params.rho0;
    const Index full = D == 2 ? 7 : 20;
    const std::vector<VecD>& v = Predicted ? _vstar : _vel;
    if constexpr (Predicted) {
        // v* = v + dt a, but a particle that would cross a push-back wall
        // (which is not in the solve) stops on it, its tangential motion
        // stopped too, as resolveCollision stops it (the course's walls).
        VecD lo = _params.wallMin(), hi = _params.wallMax();
        for (int a = 0; a < D; ++a)
            if (_params.periodic[a] || !_params.walls)
                lo[a] = -std::numeric_limits<Real>::infinity(), hi[a] = std::numeric_limits<Real>::infinity();
        const Real invDt = 1 / dt;
        parallelFor(_nFluid, resolveThreads(_threads), [&](Index i) {
            const VecD vs = _vel[i] + dt * _acc[i];
            const VecD x = _pos[i] + dt * vs;
            const auto out = (x.array() < lo.array()) || (x.array() > hi.array());
            _vstar[i] = out.any()
                            ? VecD(out.select((x.cwiseMax(lo).cwiseMin(hi) - _pos[i]) * invDt, VecD::Zero()))
                            : vs;
        });
    }
    parallelFor(_nFluid, resolveThreads(_threads), [&](Index i) {
        const VecD& vi = v[i];
        const Index begin = _pairStart[i], split = _pairSplit[i], end = _pairStart[std::size_t(i) + 1];
        Real div = 0;
        for (Index k = begin; k < split; ++k) div += (vi - v[_pairRow[k]]).dot(_pairGrad[k]);
        if constexpr (WithBoundary) {
            Real bsum = 0;
            for (Index k = split; k < end; ++k) bsum += (vi - _vel[_pairRow[k]]).dot(_pairGrad[k]);
            div += bsum;
        }
        Real s;
        if constexpr (Predicted)
            s = _d[i] * invRho0 + dt * div - 1;
        else
            s = end - begin < full ? 0 : div;
        _source[i] = s > 0 ? s : 0;
    });
    double total = 0;
    Real peak = 0;
    for (Index i = 0; i < _nFluid; ++i) total += double(_source[i]), peak = std::max(peak, _source[i]);
    _sourcePeak = peak;
    return total / double(_nFluid);
}

template <int D>
template <bool WithBoundary, bool ToAcceleration>
void SphSolver<D>::kappaPass(Real dt)
{
    // dv_i = -dt sum_j V_j (kappa_i + kappa_j) grad W_ij - dt sum_b V_b 2 kappa_i grad W_ib,
    // into the acceleration (dv / dt, the constant-density solve) or the
    // velocity (the divergence solve). Reads only _kappa, writes only row i.
    parallelFor(_nFluid, resolveThreads(_threads), [&](Index i) {
        const Real ki = _kappa[i];
        const Index begin = _pairStart[i], split = _pairSplit[i], end = _pairStart[std::size_t(i) + 1];
        VecD a = VecD::Zero();
        for (Index k = begin; k < split; ++k) a += (ki + _kappa[_pairRow[k]]) * _pairGrad[k];
        if constexpr (WithBoundary) {
            VecD b = VecD::Zero();
            for (Index k = split; k < end; ++k) b += _pairGrad[k];
            a += (2 * ki) * b;
        }
        if constexpr (ToAcceleration)
            _acc[i] -= a;
        else
            _vel[i] -= dt * a;
    });
}

template <int D>
void SphSolver<D>::divergenceSolve()
{
    // Sweeps until the average (D rho / Dt) / rho0 is under divergenceTolerance / dt [1/s]:
    // kappa^v_i = source_i alpha_i / dt, v_i -= dt sum ... (dt cancels: kappa holds kappa^v dt).
    const bool boundary = boundaryCount() > 0;
    const double tolerance = double(_params.divergenceTolerance) / double(_dt);
    auto source = [&] { return boundary ? sourcePass<true, false>() : sourcePass<false, false>(); };
    // (_kappaDiv sums the sweeps for computeBodyForces: the boundary term's
    // velocity change is an impulse on the bodies too.)
    std::fill(_kappaDiv.begin(), _kappaDiv.end(), Real(0));
    double err = source();
    int it = 0;
    while (err > tolerance && it < _params.maxDivergenceIterations) {
        parallelFor(_nFluid, resolveThreads(_threads), [&](Index i) {
            _kappa[i] = _source[i] * _alpha[i];
            _kappaDiv[i] += _kappa[i];
        });
        boundary ? kappaPass<true, false>(1) : kappaPass<false, false>(1);
        err = source();
        ++it;
    }
    _stats.divergenceIterations = it;
    _stats.divergenceError = Real(err);
    _stats.divergenceIterationsTotal += it;
    _stats.converged = !(err > tolerance);
}

template <int D>
void SphSolver<D>::pressureSolve()
{
    // Sweeps until the average predicted density error is under densityTolerance:
    // kappa_i = source_i alpha_i / dt^2, a_i -= sum ... ; p_i = rho_i^2 / rho0 sum kappa_i.
    const bool boundary = boundaryCount() > 0;
    const Real dt = _dt;
    const Real invDt2 = 1 / (dt * dt);
    auto source = [&] { return boundary ? sourcePass<true, true>() : sourcePass<false, true>(); };
    // Warm start (Bender & Koschier 2017, sec. 4.3; SPlisHSPlasH): half of
    // the last step's kappa first, so that the sweeps only correct what
    // changed. Without it each step rebuilt the whole hydrostatic pressure
    // from zero, one neighbour layer per sweep: a 100-particle-wide dam break
    // (20k particles) hit the 100-sweep limit and the compression check.
    // The boundary term's fixed hydrostatic part goes in with it.
    parallelFor(_nFluid, resolveThreads(_threads), [&](Index i) {
        _kappa[i] = Real(0.5) * _kappaSum[i];
        _kappaSum[i] = _kappa[i];
        if (boundary) _acc[i] += _mirrorAcc[i];
    });
    boundary ? kappaPass<true, true>(dt) : kappaPass<false, true>(dt);
    double err = source();
    int it = 0;
    const Real peakTolerance = _params.peakDensityTolerance;
    while ((err > double(_params.densityTolerance) || _sourcePeak > peakTolerance) &&
           it < _params.maxIterations) {
        parallelFor(_nFluid, resolveThreads(_threads), [&](Index i) {
            _kappa[i] = _source[i] * _alpha[i] * invDt2;
            _kappaSum[i] += _kappa[i];
        });
        boundary ? kappaPass<true, true>(dt) : kappaPass<false, true>(dt);
        err = source();
        ++it;
    }
    // A particle the solve held at a push-back wall (v* clamped) stops there:
    // its acceleration becomes (v* - v) / dt, so that resolveCollision has
    // nothing to reflect (its push-back would turn the pressure that holds
    // the fluid up into a bounce).
    const Real invRho0 = 1 / _params.rho0;
    const Real invDt = 1 / dt;
    parallelFor(_nFluid, resolveThreads(_threads), [&](Index i) {
        _p[i] = _d[i] * _d[i] * invRho0 * stepKappa(i, invDt);
        const VecD vs = _vel[i] + dt * _acc[i];
        if (vs != _vstar[i]) _acc[i] = (_vstar[i] - _vel[i]) * invDt;
    });
    const bool converged = !(err > double(_params.densityTolerance)) && !(_sourcePeak > peakTolerance);
    _stats.pressureIterations = it;
    _stats.densityError = Real(err);
    _stats.peakDensityError = _sourcePeak;
    _stats.pressureIterationsTotal += it;
    if (_params.maxDivergenceIterations == 0) _stats.converged = true, _stats.divergenceIterations = 0;
    _stats.converged = _stats.converged && converged;
    ++_stats.steps;
    if (!_stats.converged) ++_stats.unconvergedSteps;
}

// The class itself is instantiated in solver.cpp; these are the members defined here.
#define SPH_DFSPH_MEMBERS(D)                       \
    template void SphSolver<D>::configureDfsph();  \
    template void SphSolver<D>::computeAlpha();    \
    template void SphSolver<D>::divergenceSolve(); \
    template void SphSolver<D>::pressureSolve();   \
    template void SphSolver<D>::setWarmStart(const std::vector<Real>&);
SPH_DFSPH_MEMBERS(2)
SPH_DFSPH_MEMBERS(3)
#undef SPH_DFSPH_MEMBERS

}  // namespace sph

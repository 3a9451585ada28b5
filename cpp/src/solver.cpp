// The passes of SphSolver::update(), one function per equation of the
// exercise. See sph/solver.hpp for the step as a whole.
#include "sph/solver.hpp"

#include "sph/parallel.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace sph {

template <int D>
SphSolver<D>::SphSolver(const Parameters<D>& params) : _params(params)
{
    _params.validate();
    _kernel = CubicSpline<D>(_params.h);
    _grid = Grid<D>(_params.domainMin, _params.domainMax, _kernel.supportRadius(), _params.periodic);
    _periodicAny = _grid.anyPeriodic();
    for (int a = 0; a < D; ++a) {
        if (!_params.periodic[a]) continue;
        _period[a] = _params.domainMax[a] - _params.domainMin[a];
        _invPeriod[a] = 1 / _period[a];
    }
    _m0 = _params.particleMass();
    _viscEps = Real(0.01) * _params.h * _params.h;
    _k = _params.stiffness();
    _c = _params.soundSpeed();
    if (!(_k > 0) || !std::isfinite(_k)) {
        std::ostringstream s;
        s << "k = " << _k << ": the EOS stiffness must be positive and finite (from eta = " << _params.eta
          << ", |g| = " << _params.g.norm() << ", gamma = " << _params.gamma << ")";
        throw std::invalid_argument(s.str());
    }
    _pidxInGrid.resize(_grid.cellCount());
    _bidxInGrid.resize(_grid.cellCount());
    _dt = _params.dt;
    _dtReason = _params.adaptive ? "adaptive" : "fixed";
}

template <int D>
void SphSolver<D>::setTimeStep(Real dt)
{
    if (!(dt > 0) || !std::isfinite(dt)) {
        std::ostringstream s;
        s << "dt = " << dt << ": must be positive and finite";
        throw std::invalid_argument(s.str());
    }
    _params.dt = dt;
    if (!_params.adaptive) _dt = dt;
}

template <int D>
void SphSolver<D>::setAdaptive(bool adaptive)
{
    _params.adaptive = adaptive;
    _dt = adaptive ? _dt : _params.dt;
    _dtReason = adaptive ? "adaptive" : "fixed";
    configurePasses();
}

template <int D>
void SphSolver<D>::setClock(double time, long long steps)
{
    if (!std::isfinite(time) || steps < 0) {
        std::ostringstream s;
        s << "time = " << time << ", steps = " << steps << ": a clock must be finite and non-negative";
        throw std::invalid_argument(s.str());
    }
    _time = time;
    _steps = steps;
    saveGoodState();
}

template <int D>
void SphSolver<D>::setThreads(int n)
{
    if (n < 0)
        throw std::invalid_argument("threads = " + std::to_string(n) + ": must be >= 0 (0: OMP_NUM_THREADS)");
    _threads = n;
}

template <int D>
void SphSolver<D>::checkPosition(const VecD& x, const char* what, Index i) const
{
    for (int a = 0; a < D; ++a) {
        if (!std::isfinite(x[a]) || x[a] < _params.domainMin[a] || x[a] > _params.domainMax[a]) {
            std::ostringstream s;
            s << what << "[" << i << "] = (";
            for (int b = 0; b < D; ++b) s << (b ? ", " : "") << x[b];
            s << "): outside the domain [" << _params.domainMin.transpose() << "] - ["
              << _params.domainMax.transpose() << "]";
            throw std::invalid_argument(s.str());
        }
    }
}

template <int D>
void SphSolver<D>::setParticles(const Real* fluid, Index nFluid, const Real* boundary, Index nBoundary,
                                const std::vector<BodySpec<D>>& bodies)
{
    if (nFluid <= 0)
        throw std::invalid_argument("fluid: the fluid set is empty (" + std::to_string(nFluid) +
                                    " particles)");
    if (nBoundary < 0)
        throw std::invalid_argument("boundary: negative particle count " + std::to_string(nBoundary));
    if (!fluid || (nBoundary > 0 && !boundary)) throw std::invalid_argument("fluid/boundary: null array");
    std::vector<VecD> f(nFluid), b(nBoundary);
    for (Index i = 0; i < nFluid; ++i) f[i] = Eigen::Map<const VecD>(fluid + std::size_t(i) * D);
    for (Index i = 0; i < nBoundary; ++i) b[i] = Eigen::Map<const VecD>(boundary + std::size_t(i) * D);
    setParticles(f, b, bodies);
}

template <int D>
void SphSolver<D>::setParticles(const std::vector<VecD>& fluid, const std::vector<VecD>& boundary,
                                const std::vector<BodySpec<D>>& bodies)
{
    if (fluid.empty()) throw std::invalid_argument("fluid: the fluid set is empty (0 particles)");
    long long total = static_cast<long long>(fluid.size()) + static_cast<long long>(boundary.size());
    for (const auto& b : bodies) total += static_cast<long long>(b.particles.size());
    if (total > 0x7fffffffLL)
        throw std::invalid_argument("fluid/boundary: too many particles for 32-bit indices");
    for (std::size_t i = 0; i < fluid.size(); ++i) checkPosition(fluid[i], "fluid", Index(i));
    if (_params.walls) {
        // A particle between the domain edge and a push-back wall would be
        // moved onto the wall in one step at (distance / dt), hundreds of m/s.
        VecD lo = _params.wallMin(), hi = _params.wallMax();
        for (int a = 0; a < D; ++a)
            if (_params.periodic[a]) lo[a] = _params.domainMin[a], hi[a] = _params.domainMax[a];
        for (std::size_t i = 0; i < fluid.size(); ++i) {
            if ((fluid[i].array() < lo.array()).any() || (fluid[i].array() > hi.array()).any()) {
                std::ostringstream s;
                s << "fluid[" << i << "] = (" << fluid[i].transpose() << "): outside the push-back walls ["
                  << lo.transpose() << "] - [" << hi.transpose() << "] (half a spacing h inside the domain)";
                throw std::invalid_argument(s.str());
            }
        }
    }
    for (std::size_t i = 0; i < boundary.size(); ++i) checkPosition(boundary[i], "boundary", Index(i));
    for (std::size_t k = 0; k < bodies.size(); ++k) {
        const std::string what = "bodies[" + std::to_string(k) + "].particles";
        if (bodies[k].particles.empty())
            throw std::invalid_argument(what + ": a body needs at least one particle");
        for (std::size_t i = 0; i < bodies[k].particles.size(); ++i)
            checkPosition(bodies[k].particles[i], what.c_str(), Index(i));
    }

    _nFluid = static_cast<Index>(fluid.size());
    _bodyRowsBegin = _nFluid + static_cast<Index>(boundary.size());
    const std::size_t n = static_cast<std::size_t>(total);
    _pos.assign(fluid.begin(), fluid.end());
    _pos.insert(_pos.end(), boundary.begin(), boundary.end());
    _groupOf.assign(boundary.size(), 0);
    for (std::size_t k = 0; k < bodies.size(); ++k) {
        _pos.insert(_pos.end(), bodies[k].particles.begin(), bodies[k].particles.end());
        _groupOf.insert(_groupOf.end(), bodies[k].particles.size(), Index(k + 1));
    }
    _vel.assign(n, VecD::Zero());
    _acc.assign(n, VecD::Zero());
    _d.assign(n, 0);
    _p.assign(n, 0);
    _invRho.assign(_nFluid, 0);
    _pOverRho2.assign(_nFluid, 0);
    _kind.assign(n, Kind::Fluid);
    for (std::size_t i = _nFluid; i < n; ++i) _kind[i] = Kind::Boundary;
    _time = 0;
    _steps = 0;
    makeBodies(bodies);  // evaluates kinematic paths at t = 0

    _bidxInGrid.setOffset(_nFluid);
    _cellOfBoundary.assign(n - _nFluid, 0);
    binBoundary();
    _cellOfFluid.assign(_nFluid, 0);
    _ids.resize(n);
    for (std::size_t i = 0; i < n; ++i) _ids[i] = Index(i);
    _scratchVec.resize(_nFluid);
    _scratchReal.resize(_nFluid);
    _scratchIndex.resize(_nFluid);
    computeBoundaryVolumes();
    // Moving bodies' particles from their poses from the start, so that
    // x_b = X + R r_b holds in every state the solver hands out.
    if (_movingBodies) placeBodies();
    // Boundary particles show rest density and no pressure of their own.
    for (std::size_t i = _nFluid; i < n; ++i) _d[i] = _params.rho0;

    _dtMinHits = 0;
    _hasFailure = false;
    configurePasses();
    saveGoodState();
}

template <int D>
void SphSolver<D>::makeBodies(const std::vector<BodySpec<D>>& specs)
{
    _bodies.clear();
    _paths.assign(specs.size(), Path<D>());
    _movingBodies = _dynamicBodies = false;
    Index first = _bodyRowsBegin;
    for (std::size_t k = 0; k < specs.size(); ++k) {
        const BodySpec<D>& spec = specs[k];
        const std::string name = "bodies[" + std::to_string(k) + "]";
        Body<D> b;
        b.motion = spec.motion;
        b.first = first;
        b.count = static_cast<Index>(spec.particles.size());
        first += b.count;
        b.pose = spec.pose;
        if (spec.motion == Motion::Dynamic) {
            if (D != 2)
                throw std::invalid_argument(
                    name + ": dynamic bodies are 2D only (a 3D solid may be static or kinematic)");
            if (!(spec.mass > 0) || !std::isfinite(spec.mass))
                throw std::invalid_argument(name + ": mass = " + std::to_string(spec.mass) +
                                            ": must be positive and finite");
            if (!(spec.inertia > 0) || !std::isfinite(spec.inertia))
                throw std::invalid_argument(name + ": inertia = " + std::to_string(spec.inertia) +
                                            ": must be positive and finite");
            b.mass = spec.mass;
            b.inertia = spec.inertia;
        }
        if (spec.motion == Motion::Kinematic) {
            if (!spec.path)
                throw std::invalid_argument(
                    name + ": a kinematic body needs a path (its pose as a function of time)");
            _paths[k] = spec.path;
            b.pose = kinematicPose(Index(k), 0.0);
        }
        if constexpr (D == 2) b.pose.rotation = rotation2(b.pose.angle);  // in 2D the angle is the state
        if (!b.pose.allFinite()) throw std::invalid_argument(name + ": the pose at t = 0 is not finite");
        // r_b = R^T (x_b - X): the body frame is the pose at t = 0.
        b.local.resize(spec.particles.size());
        for (std::size_t i = 0; i < spec.particles.size(); ++i)
            b.local[i] = b.pose.rotation.transpose() * (spec.particles[i] - b.pose.position);
        _movingBodies |= b.moves();
        _dynamicBodies |= spec.motion == Motion::Dynamic;
        _bodies.push_back(std::move(b));
    }
    _nextPoses.resize(_bodies.size());
    _bforce.assign(std::size_t(particleCount() - _bodyRowsBegin), VecD::Zero());
}

template <int D>
Pose<D> SphSolver<D>::kinematicPose(Index k, double t) const
{
    Pose<D> p = _paths[std::size_t(k)](t);
    const std::string name = "bodies[" + std::to_string(k) + "]";
    if constexpr (D == 2) {
        p.rotation = rotation2(p.angle);
    } else {
        // A rotation matrix, to float precision: R^T R = I.
        const Real err = (p.rotation.transpose() * p.rotation - Mat<D>::Identity()).cwiseAbs().maxCoeff();
        if (!(err < Real(1e-4)))
            throw std::invalid_argument(name + ": the path's rotation at t = " + std::to_string(t) +
                                        " is not a rotation matrix (|R^T R - I| = " + std::to_string(err) +
                                        ")");
    }
    if (!p.allFinite())
        throw std::invalid_argument(name + ": the path's pose at t = " + std::to_string(t) +
                                    " is not finite");
    return p;
}

template <int D>
void SphSolver<D>::binBoundary()
{
    const Index nb = boundaryCount();
    parallelFor(nb, resolveThreads(_threads),
                [&](Index b) { _cellOfBoundary[b] = _grid.cellIndex(_pos[_nFluid + b]); });
    _bidxInGrid.build(_cellOfBoundary.data(), nb);
}

template <int D>
void SphSolver<D>::placeBodies()
{
    // x_b = X + R r_b, v_b = V + omega x (R r_b), for every moving body's
    // particles; across a periodic side x_b wraps like a fluid particle.
    const Index n = particleCount() - _bodyRowsBegin;
    parallelFor(n, resolveThreads(_threads), [&](Index k) {
        const Index row = _bodyRowsBegin + k;
        const Body<D>& body = _bodies[std::size_t(_groupOf[row - _nFluid] - 1)];
        if (!body.moves()) return;
        const VecD a = arm(body, row);
        VecD x = body.pose.position + a;
        for (int ax = 0; ax < D; ++ax) {
            if (!_params.periodic[ax]) continue;
            x[ax] -= _period[ax] * std::floor((x[ax] - _params.domainMin[ax]) * _invPeriod[ax]);
        }
        _pos[row] = x;
        _vel[row] = body.pose.velocity + cross<D>(body.pose.angularVelocity, a);
    });
    binBoundary();
}

template <int D>
void SphSolver<D>::setBodyPoses(const std::vector<Pose<D>>& poses)
{
    if (poses.size() != _bodies.size())
        throw std::invalid_argument("bodies: expected " + std::to_string(_bodies.size()) + " poses, got " +
                                    std::to_string(poses.size()));
    for (std::size_t k = 0; k < poses.size(); ++k) {
        Pose<D> p = poses[k];
        if constexpr (D == 2) p.rotation = rotation2(p.angle);
        if (!p.allFinite())
            throw std::invalid_argument("bodies[" + std::to_string(k) + "]: the pose is not finite");
        if (!_bodies[k].moves()) continue;  // a static body stays where it was made
        _bodies[k].pose = p;
    }
    if (_movingBodies) placeBodies();
    saveGoodState();
}

template <int D>
void SphSolver<D>::computeBoundaryVolumes()
{
    // Akinci et al. 2012, eq. 4: V_b = 1 / delta_b with the number density
    // delta_b = sum_k W_bk over the boundary neighbours k of b's own body
    // (the walls count as one body), including b itself, so that a densely
    // sampled wall weighs no more than a sparse one, and a body's volumes do
    // not change as it passes a wall or another body.
    //
    // delta_b is exact where b's support is filled with its body's particles.
    // The layer that faces the fluid has no particles of its own on the
    // fluid side, so its delta_b comes out low (by 16 % on a lattice at
    // spacing h: 1.8505 against 2.2010 in units of the kernel's
    // normalisation) and its V_b high, which made the fluid row next to a
    // wall 3 % over-dense and kicked it at 20-30 m/s at the course's stiffness
    // (test density/boundary-particles-complete-the-support). The number
    // density of a solid is the one in its interior: each particle takes
    // the largest delta among itself and its neighbours of the same body,
    // which is the interior's value one layer in. On a lattice this is exact
    // for every layer of a wall three or more layers thick; a one-layer wall
    // (or two layers) has no interior and keeps Akinci's values, which then
    // stand in for the missing layers as in the paper.
    const Index nb = boundaryCount();
    std::vector<Real> delta(nb, 0);
    parallelFor(nb, resolveThreads(_threads), [&](Index b) {
        const Index group = _groupOf[b];
        Real sum = 0;
        forEachBoundaryNeighbor(_pos[_nFluid + b], [&](Index k, const VecD&, Real r) {
            if (_groupOf[k - _nFluid] == group) sum += _kernel.f(r);
        });
        delta[b] = sum;  // >= W(0) > 0: b is its own neighbour
    });
    _bvol.assign(nb, 0);
    parallelFor(nb, resolveThreads(_threads), [&](Index b) {
        const Index group = _groupOf[b];
        Real interior = delta[b];
        forEachBoundaryNeighbor(_pos[_nFluid + b], [&](Index k, const VecD&, Real) {
            if (_groupOf[k - _nFluid] == group) interior = std::max(interior, delta[k - _nFluid]);
        });
        _bvol[b] = Real(1) / interior;
    });
}

template <int D>
void SphSolver<D>::configurePasses()
{
    if (_params.solver == Solver::DFSPH) {
        _sorted = SortedFields();
        return configureDfsph();  // src/dfsph.cpp
    }
    const bool boundary = boundaryCount() > 0;
    _sorted.allocate(_nFluid, 2 * D + 2);  // positions, and the force pass's v, p / rho^2, 1 / rho
    _passes.clear();
    _passes.push_back({"buildNeighbor", &SphSolver::buildNeighbor, 0});
    _passes.push_back(
        {boundary ? "computeDensity+boundary" : "computeDensity", &SphSolver::computeDensity, 0});
    _passes.push_back({"computePressure", &SphSolver::computePressure, 0});
    if (_params.checkEvery > 0) _passes.push_back({"checkHealth", &SphSolver::checkHealth, 0});
    _passes.push_back({"applyBodyForce", &SphSolver::applyBodyForce, 0});
    // eq. 4 and eq. 5 share one neighbour loop when both are on.
    const bool viscosity = _params.nu > 0;
    const char* forces = nullptr;
    if (boundary && viscosity)
        forces = "applyPressureAndViscousForce+boundary",
        _forcePass = &SphSolver::forcePass<true, true, true>;
    else if (boundary)
        forces = "applyPressureForce+boundary", _forcePass = &SphSolver::forcePass<true, true, false>;
    else if (viscosity)
        forces = "applyPressureAndViscousForce", _forcePass = &SphSolver::forcePass<false, true, true>;
    else
        forces = "applyPressureForce", _forcePass = &SphSolver::forcePass<false, true, false>;
    _passes.push_back({forces, _forcePass, 0});
    if (!_bodies.empty()) _passes.push_back({"computeBodyForces", &SphSolver::computeBodyForces, 0});
    if (_params.adaptive) _passes.push_back({"chooseTimeStep", &SphSolver::chooseTimeStep, 0});
    // Before the fluid moves: a kinematic path may fail, and the step must
    // then leave the state as it was.
    if (_movingBodies) _passes.push_back({"integrateBodies", &SphSolver::integrateBodies, 0});
    _passes.push_back({"integrate", &SphSolver::integrate, 0});
    if (_movingBodies) _passes.push_back({"moveBodies", &SphSolver::moveBodies, 0});
    if (_params.walls) _passes.push_back({"resolveCollision", &SphSolver::resolveCollision, 0});
}

template <int D>
std::vector<std::string> SphSolver<D>::passNames() const
{
    std::vector<std::string> names;
    for (const auto& p : _passes) names.emplace_back(p.name);
    return names;
}

template <int D>
std::vector<double> SphSolver<D>::passSeconds() const
{
    std::vector<double> s;
    for (const auto& p : _passes) s.push_back(p.seconds);
    return s;
}

template <int D>
void SphSolver<D>::update()
{
    if (_nFluid == 0) throw std::logic_error("update: no particles; call setParticles first");
    using clock = std::chrono::steady_clock;
    for (auto& pass : _passes) {
        const auto t0 = clock::now();
        (this->*pass.run)();
        pass.seconds += std::chrono::duration<double>(clock::now() - t0).count();
    }
}

template <int D>
void SphSolver<D>::step(long n)
{
    if (n < 0) throw std::invalid_argument("n = " + std::to_string(n) + ": the step count must be >= 0");
    for (long s = 0; s < n; ++s) update();
    checkResult();
}

template <int D>
void SphSolver<D>::stepToward(double until)
{
    advance(until, 1);
}

template <int D>
void SphSolver<D>::advanceTo(double until)
{
    advance(until, std::numeric_limits<long>::max());
}

template <int D>
void SphSolver<D>::advance(double until, long maxSteps)
{
    if (!std::isfinite(until))
        throw std::invalid_argument("until = " + std::to_string(until) + ": must be finite");
    if (!_params.adaptive) {
        const double remaining = (until - _time) / double(_params.dt);
        // within a thousandth of a step of a whole number of steps: the float dt
        // (1e-4 is 9.99999975e-05) must not add a step
        const long n = remaining > 0 ? static_cast<long>(std::ceil(remaining - 1e-3)) : 0;
        step(std::min(n, maxSteps));  // checks the result
        return;
    }
    // Stop within a millionth of a step of `until`: the clock sums floats.
    _landAt = until;
    _landing = true;
    try {
        for (long k = 0; k < maxSteps && until - _time > 1e-6 * double(_dt); ++k) update();
    } catch (...) {
        _landing = false;
        throw;
    }
    _landing = false;
    checkResult();
}

// --- the passes -------------------------------------------------------------

template <int D>
void SphSolver<D>::buildNeighbor()
{
    parallelForLight(_nFluid, resolveThreads(_threads),
                     [&](Index i) { _cellOfFluid[i] = _grid.cellIndex(_pos[i]); });
    _pidxInGrid.build(_cellOfFluid.data(), _nFluid);
    if (_params.sortEvery > 0 && _steps % _params.sortEvery == 0) reorderByCell();
}

template <int D>
template <class T>
void SphSolver<D>::permuteRows(std::vector<T>& values, std::vector<T>& scratch,
                               const std::vector<Index>& order)
{
    // Copy back into the same storage: numpy views keep pointing at it.
    parallelForLight(_nFluid, resolveThreads(_threads), [&](Index k) { scratch[k] = values[order[k]]; });
    std::copy(scratch.begin(), scratch.begin() + _nFluid, values.begin());
}

template <int D>
void SphSolver<D>::reorderByCell()
{
    // Rows in cell order (stable within a cell): neighbours then sit close in
    // memory, so the neighbour loops stay cache friendly once the flow mixes.
    const std::vector<Index>& order = _pidxInGrid.entries();
    permuteRows(_pos, _scratchVec, order);
    permuteRows(_vel, _scratchVec, order);
    permuteRows(_acc, _scratchVec, order);
    permuteRows(_d, _scratchReal, order);
    permuteRows(_p, _scratchReal, order);
    permuteRows(_ids, _scratchIndex, order);
    permuteRows(_cellOfFluid, _scratchIndex, order);
    if (!_kappaSum.empty()) permuteRows(_kappaSum, _scratchReal, order);  // DFSPH's warm start
    _pidxInGrid.build(_cellOfFluid.data(), _nFluid);                      // now rows 0..N-1 in order
}

template <int D>
void SphSolver<D>::setIds(const std::vector<Index>& ids)
{
    std::vector<char> seen(_nFluid, 0);
    bool ok = ids.size() == std::size_t(_nFluid);
    for (std::size_t k = 0; ok && k < ids.size(); ++k) {
        ok = ids[k] >= 0 && ids[k] < _nFluid && !seen[ids[k]];
        if (ok) seen[ids[k]] = 1;
    }
    if (!ok)
        throw std::invalid_argument("ids: expected a permutation of 0.." + std::to_string(_nFluid - 1) +
                                    " (" + std::to_string(ids.size()) + " values given)");
    std::copy(ids.begin(), ids.end(), _ids.begin());
    saveGoodState();
}

template <int D>
void SphSolver<D>::computeDensity()
{
    const bool boundary = boundaryCount() > 0;
    if (_params.solver == Solver::DFSPH)
        boundary ? densityPass<true>() : densityPass<false>();
    else
        boundary ? densityBlockPass<true>() : densityBlockPass<false>();
}

template <int D>
Real SphSolver<D>::boundaryDensity(const VecD& x, Index& count) const
{
    Real bsum = 0;
    forEachBoundaryNeighbor(x, [&](Index j, const VecD&, Real r) {
        bsum += _bvol[j - _nFluid] * _kernel.f(r);
        ++count;
    });
    return _params.rho0 * bsum;
}

template <int D>
template <bool WithBoundary>
void SphSolver<D>::densityPass()
{
    // eq. 1: rho_i = sum_j m_j W_ij; a boundary particle b weighs rho0 V_b.
    // DFSPH's solve stores the step's pairs; their count comes from here.
    parallelFor(_nFluid, resolveThreads(_threads), [&](Index i) {
        const VecD& xi = _pos[i];
        Real sum = 0;
        Index n = 0;
        forEachFluidNeighbor(xi, [&](Index, const VecD&, Real r) {
            sum += _kernel.f(r);
            ++n;
        });
        Real rho = _m0 * sum;
        Index nb = 0;
        if constexpr (WithBoundary) rho += boundaryDensity(xi, nb);
        _d[i] = rho;
        _pairStart[std::size_t(i) + 1] = n + nb;
        _pairSplit[i] = n;
    });
}

template <int D>
template <bool WithBoundary>
void SphSolver<D>::densityBlockPass()
{
    // eq. 1 over the candidates of the cell block, kLanes at a time; those
    // beyond the support weigh zero.
    const Real* x[D];
    for (int a = 0; a < D; ++a) x[a] = _sorted.field(a);
    forEachRowByCell<0>([](Index, Index, Real* const*) {},
                        [&](Index i, Index k, const BlockRuns<D>& runs) SPH_FLATTEN {
                            Packet sum = Packet::Zero();
                            for (const auto& run : runs) {
                                Packet xi[D];
                                for (int a = 0; a < D; ++a) xi[a] = Packet::Constant(x[a][k] - run.image[a]);
                                for (Index m = run.first; m < run.last; m += Packet::SizeAtCompileTime) {
                                    Packet r2 = Packet::Zero();
                                    for (int a = 0; a < D; ++a) {
                                        const Packet d = xi[a] - SortedFields::load(x[a] + m);
                                        r2 += d * d;
                                    }
                                    sum += _kernel.fPacket(r2.sqrt()) * SortedFields::laneMask(run.last - m);
                                }
                            }
                            Real rho = _m0 * sum.sum();
                            if constexpr (WithBoundary) {
                                Index unused = 0;
                                rho += boundaryDensity(_pos[i], unused);
                            }
                            _d[i] = rho;
                        });
}

template <int D>
template <bool Seven, bool Clamp>
Real SphSolver<D>::taitPressure(Real rho) const
{
    const Real x = rho / _params.rho0;
    Real xg;
    if constexpr (Seven) {  // the course's exponent, without pow()
        const Real x2 = x * x;
        xg = x2 * x2 * x2 * x;
    } else {
        xg = std::pow(x, _params.gamma);
    }
    const Real p = _k * (xg - 1);
    // max(0, p) compiles to a compare and a mask, max(p, 0) to a branch,
    // which a free surface, where clamped and unclamped particles alternate,
    // mispredicts. (A NaN p becomes 0; the health checks see the NaN density.)
    if constexpr (Clamp) return std::max(Real(0), p);
    return p;
}

template <int D>
void SphSolver<D>::computePressure()
{
    // The EOS's two switches chosen once, outside the loop (measured: 10 ns a
    // particle on a developed flow with them inside, 3 at the start).
    auto pass = [&](auto seven, auto clamp) {
        parallelForLight(_nFluid, resolveThreads(_threads), [&](Index i) {
            const Real p = taitPressure<decltype(seven)::value, decltype(clamp)::value>(_d[i]),
                       inv = 1 / _d[i];
            _p[i] = p;
            _invRho[i] = inv;
            _pOverRho2[i] = p * inv * inv;
        });
    };
    using yes = std::true_type;
    using no = std::false_type;
    const bool seven = _params.gamma == Real(7);
    if (_params.clampPressure)
        seven ? pass(yes(), yes()) : pass(no(), yes());
    else
        seven ? pass(yes(), no()) : pass(no(), no());
}

template <int D>
void SphSolver<D>::applyBodyForce()
{
    // eq. 2 divided by m_i; the first force pass, so it also resets the sum.
    const VecD g = _params.gravityAt(_time);
    parallelForLight(_nFluid, resolveThreads(_threads), [&](Index i) { _acc[i] = g; });
}

template <int D>
void SphSolver<D>::applyPressureForce()
{
    boundaryCount() > 0 ? forcePass<true, true, false>() : forcePass<false, true, false>();
}

template <int D>
void SphSolver<D>::applyViscousForce()
{
    boundaryCount() > 0 ? forcePass<true, false, true>() : forcePass<false, false, true>();
}

template <int D>
template <bool WithBoundary, bool Pressure, bool Viscosity>
void SphSolver<D>::forcePass()
{
    // The pair forces, divided by m_i, in one neighbour loop (each optional):
    //   eq. 4:  a_i -= sum_j m_j (p_i / rho_i^2 + p_j / rho_j^2) grad W_ij
    //   eq. 5:  a_i += 2 nu sum_j (m_j / rho_j) u_ij (x_ij . grad W_ij) / (x_ij . x_ij + 0.01 h^2),
    //           where x_ij . grad W_ij = r dW/dr.
    // A boundary particle b weighs rho0 V_b in eq. 4 and V_b in place of
    // m_j / rho_j in eq. 5, with its own velocity (zero for a fixed wall:
    // no-slip) and the factor wallFriction (0: free-slip). Its density and
    // pressure are mirrored from the fluid particle (Akinci et al. 2012):
    // rho_b = rho_i, and p_b = p_i plus the hydrostatic difference between
    // the two positions (Adami et al. 2012),
    //   p_b = p_i + rho_i g . (x_b - x_i),  clamped at 0 with the EOS,
    // so that the wall feels the pressure at its own surface rather than the
    // pressure half a spacing into the fluid: a floor then carries a column
    // at rho0 |g| H and a floating body sinks to the depth Archimedes says,
    // not h / 2 less (see boundaryPressure). p / rho^2 and 1 / rho come per
    // particle from computePressure. The fluid pairs run over cell blocks,
    // kLanes candidates at a time (sph/cell_block.hpp); those beyond the
    // support and i itself (r = 0, where dW/dr = 0) add zero.
    const Real twoNu = 2 * _params.nu;
    const bool wallVisc = Viscosity && wallViscosity();
    const VecD g = _params.gravityAt(_time);
    const Packet eps = Packet::Constant(_viscEps), tiny = Packet::Constant(Real(1e-30));
    // the fields copied per row in cell order: x_j (D), v_j (D), p_j / rho_j^2, 1 / rho_j
    [[maybe_unused]] constexpr int kV = D, kP = 2 * D, kInvRho = 2 * D + 1;
    const Real* f[2 * D + 2];
    for (int a = 0; a < 2 * D + 2; ++a) f[a] = _sorted.field(a);
    forEachRowByCell<D + 2>(
        [&](Index j, Index k, Real* const* field) {  // (only what the pass reads)
            if constexpr (Viscosity) {
                for (int a = 0; a < D; ++a) field[a][k] = _vel[std::size_t(j)][a];
                field[D + 1][k] = _invRho[std::size_t(j)];
            }
            if constexpr (Pressure) field[D][k] = _pOverRho2[std::size_t(j)];
        },
        [&](Index i, Index k, const BlockRuns<D>& runs) SPH_FLATTEN {
            const VecD& xi = _pos[i];
            const VecD& vi = _vel[i];
            const ViscousWeight weight = viscousWeight(i);
            const Packet own = Packet::Constant(weight.own), other = Packet::Constant(weight.other);
            const Packet pI = Packet::Constant(_pOverRho2[i]);
            Packet u[D], fp[D], fv[D];
            for (int a = 0; a < D; ++a) {
                u[a] = Packet::Constant(vi[a]);
                fp[a] = fv[a] = Packet::Zero();
            }
            for (const auto& run : runs) {
                Packet x[D];
                for (int a = 0; a < D; ++a) x[a] = Packet::Constant(f[a][k] - run.image[a]);
                for (Index m = run.first; m < run.last; m += Packet::SizeAtCompileTime) {
                    Packet d[D], r2 = Packet::Zero();
                    for (int a = 0; a < D; ++a) {
                        d[a] = x[a] - SortedFields::load(f[a] + m);
                        r2 += d[a] * d[a];
                    }
                    const Packet r = r2.sqrt(), invR = Real(1) / r.max(tiny);
                    // (lanes past the run's end: zero; every term below carries dw)
                    const Packet dw = _kernel.derivativePacket(r) * SortedFields::laneMask(run.last - m);
                    if constexpr (Pressure) {
                        // grad W_ij = (dW/dr / r) x_ij; dW/dr = 0 at r = 0 (i itself)
                        const Packet s = (pI + SortedFields::load(f[kP] + m)) * (dw * invR);
                        for (int a = 0; a < D; ++a) fp[a] += s * d[a];
                    }
                    if constexpr (Viscosity) {  // viscousFactor(r) times the weight, in lanes
                        const Packet w =
                            dw * r / (r2 + eps) * (own + other * SortedFields::load(f[kInvRho] + m));
                        for (int a = 0; a < D; ++a) fv[a] += w * (u[a] - SortedFields::load(f[kV + a] + m));
                    }
                }
            }
            VecD a = VecD::Zero();
            for (int c = 0; c < D; ++c) {
                if constexpr (Pressure) a[c] -= _m0 * fp[c].sum();
                if constexpr (Viscosity) a[c] += (twoNu * _m0) * fv[c].sum();
            }
            if constexpr (WithBoundary) {
                // (computeBodyForces gathers the reaction of these two terms)
                const Real p = _p[i];
                const VecD rhoG = _d[i] * g;
                VecD bp = VecD::Zero(), bv = VecD::Zero();
                forEachBoundaryNeighbor(xi, [&](Index j, const VecD& xij, Real r) {
                    const Real vb = _bvol[j - _nFluid];
                    if constexpr (Pressure)
                        bp += (vb * (p + boundaryPressure(p, rhoG, xij))) * _kernel.grad_w(xij, r);
                    if constexpr (Viscosity)
                        if (wallVisc) bv += (vb * viscousFactor(r)) * (vi - _vel[j]);
                });
                if constexpr (Pressure) a -= (_params.rho0 * _invRho[i] * _invRho[i]) * bp;
                if constexpr (Viscosity) a += (twoNu * _params.wallFriction) * bv;
            }
            _acc[i] += a;
        });
}

template <int D>
void SphSolver<D>::computeBodyForces()
{
    // The fluid's force on each body particle b is the reaction of the
    // boundary terms that forcePass adds to its fluid neighbours i:
    //   eq. 4:  m0 a_ib = -m0 rho0 V_b (p_i + p_b) / rho_i^2 grad W(x_ib)
    //   eq. 5:  m0 a_ib = m0 2 nu f_wall V_b F(r) (v_i - v_b)
    // so F_b = -sum_i m0 a_ib, gathered per particle (grad W(x_ib) =
    // -grad W(x_bi)), then summed per body in row order in double: the same
    // pairs as the fluid saw (the search is symmetric), Newton's third law
    // to rounding, and the same numbers for any thread count.
    // With DFSPH the pressure term is that of its constant-density solve,
    //   m0 a_ib = -m0 V_b (2 kappa_i - head_ib) grad W(x_ib)  (src/dfsph.cpp),
    // with kappa_i the step's summed stiffness, plus the divergence solve's
    // impulse over the step (its kappa^v_i dt summed, over dt): measured, a
    // body thrown through still water lost 17 % of the momentum without it.
    const bool dfsph = _params.solver == Solver::DFSPH;
    const Real invDt = 1 / _dt;
    const Index n = particleCount() - _bodyRowsBegin;
    const Real pressureScale = _params.rho0 * _m0;
    const Real viscousScale = 2 * _params.nu * _params.wallFriction * _m0;
    const bool wallVisc = wallViscosity();
    const VecD g = _params.gravityAt(_time);
    parallelFor(n, resolveThreads(_threads), [&](Index k) {
        const Index b = _bodyRowsBegin + k;
        const VecD& xb = _pos[b];
        const VecD& vb = _vel[b];
        VecD fp = VecD::Zero(), fv = VecD::Zero();
        forEachFluidNeighbor(xb, [&](Index i, const VecD& xbi, Real r) {
            if (dfsph) {
                // kappa_i + kappa_b, as kappaPass and alphaPass (x_ib = -x_bi)
                const Real head = mirrorHead(_invRho[i], g, -xbi, _kappaLast[i]);
                fp += (2 * stepKappa(i, invDt) - head) * _kernel.grad_w(xbi, r);
            } else {
                // x_ib = -x_bi: the same p_b as forcePass computed for this pair
                const Real p = _p[i];
                const Real pb = boundaryPressure(p, _d[i] * g, -xbi);
                fp += ((p + pb) * _invRho[i] * _invRho[i]) * _kernel.grad_w(xbi, r);
            }
            if (wallVisc) fv += viscousFactor(r) * (_vel[i] - vb);
        });
        const Real volume = _bvol[b - _nFluid];
        _bforce[k] = -((dfsph ? _m0 : pressureScale) * volume) * fp - (viscousScale * volume) * fv;
    });
    for (Body<D>& body : _bodies) {
        Eigen::Matrix<double, D, 1> f = Eigen::Matrix<double, D, 1>::Zero();
        Eigen::Matrix<double, Spin<D>::RowsAtCompileTime, 1> t = decltype(t)::Zero();
        for (Index row = body.first; row < body.first + body.count; ++row) {
            const VecD& fb = _bforce[row - _bodyRowsBegin];
            f += fb.template cast<double>();
            t += moment<D>(arm(body, row), fb).template cast<double>();
        }
        body.force = f.template cast<Real>();
        body.torque = t.template cast<Real>();
    }
}

template <int D>
void SphSolver<D>::integrateBodies()
{
    // The poses at the end of the step, for every moving body. Kinematic
    // paths are asked first: a path may throw (an error in a Python
    // function, a pose outside the domain), and then nothing has changed.
    const Real dt = _dt;
    const double next = _time + double(dt);
    for (std::size_t k = 0; k < _bodies.size(); ++k) {
        const Body<D>& body = _bodies[k];
        if (body.motion != Motion::Kinematic) continue;
        const Pose<D> p = kinematicPose(Index(k), next);
        for (const VecD& r : body.local) {
            const VecD x = p.position + p.rotation * r;
            for (int a = 0; a < D; ++a) {
                if (_params.periodic[a] || (x[a] >= _params.domainMin[a] && x[a] <= _params.domainMax[a]))
                    continue;
                std::ostringstream s;
                s << "bodies[" << k << "]: the path puts a particle at (" << x.transpose()
                  << ") at t = " << next << " s, outside the domain [" << _params.domainMin.transpose()
                  << "] - [" << _params.domainMax.transpose() << "]";
                throw std::invalid_argument(s.str());
            }
        }
        _nextPoses[k] = p;
    }
    if constexpr (D == 2) {
        if (_dynamicBodies) {
            // Symplectic Euler (eq. 6 for a rigid body): the velocities take
            // gravity and the fluid's force and torque, the contacts keep the
            // new velocities from closing any gap, then the pose moves with them.
            for (std::size_t k = 0; k < _bodies.size(); ++k) {
                const Body<D>& body = _bodies[k];
                if (body.motion != Motion::Dynamic) continue;
                Pose<D>& p = _nextPoses[k];
                p = body.pose;
                p.velocity += dt * (body.force / body.mass + _params.gravityAt(_time));
                p.angularVelocity += (dt / body.inertia) * body.torque;
            }
            resolveContacts(dt);
            for (std::size_t k = 0; k < _bodies.size(); ++k) {
                if (_bodies[k].motion != Motion::Dynamic) continue;
                Pose<D>& p = _nextPoses[k];
                p.position += dt * p.velocity;
                p.angle += dt * p.angularVelocity[0];
                p.rotation = rotation2(p.angle);
                for (int a = 0; a < D; ++a)  // the frame re-enters across a periodic side, like its particles
                    if (_params.periodic[a])
                        p.position[a] -=
                            _period[a] * std::floor((p.position[a] - _params.domainMin[a]) * _invPeriod[a]);
            }
        }
    }
    for (std::size_t k = 0; k < _bodies.size(); ++k)
        if (_bodies[k].moves()) _bodies[k].pose = _nextPoses[k];
}

template <int D>
void SphSolver<D>::resolveContacts(Real dt)
{
    // Non-penetration of dynamic bodies, kept simple: two boundary particles
    // of different bodies (or a body particle and a wall particle) are in
    // contact when their centres are one spacing h apart, which is where
    // their surfaces meet (each particle stands for h^D of solid). A body
    // particle meets a domain wall where a fluid particle would (the push-back
    // walls, h / 2 inside the domain). Each pair within the kernel's support,
    // and each wall within reach this step, is a speculative contact
    // (Catto 2013): the new normal velocity may close the gap but not more,
    //   v_n >= -gap / dt        (gap >= 0)
    //   v_n >= -beta gap / dt   (gap < 0: overlapping pairs part softly),
    // enforced by frictionless normal impulses, equal and opposite between
    // two dynamic bodies, by sequential passes over the contacts in a fixed
    // order (deterministic, whatever the thread count).
    static constexpr Real kBeta = Real(0.2);
    static constexpr int kIterations = 30;
    const Real reach = _params.h;  // contact distance
    const VecD lo = _params.wallMin(), hi = _params.wallMax();
    _contacts.clear();
    for (std::size_t k = 0; k < _bodies.size(); ++k) {
        const Body<D>& body = _bodies[k];
        if (body.motion != Motion::Dynamic) continue;
        const Pose<D>& next = _nextPoses[k];
        for (Index row = body.first; row < body.first + body.count; ++row) {
            const VecD& x = _pos[row];
            forEachBoundaryNeighbor(x, [&](Index j, const VecD& xij, Real r) {
                const Index other = _groupOf[j - _nFluid] - 1;  // -1: the walls
                if (other == Index(k) || !(r > 0)) return;
                const bool otherDynamic = other >= 0 && _bodies[std::size_t(other)].motion == Motion::Dynamic;
                if (otherDynamic && other < Index(k)) return;  // listed from the other body
                _contacts.push_back(
                    {Index(k), row, j, otherDynamic ? other : Index(-1), xij / r, r - reach, 0});
            });
            const Real speed = (next.velocity + cross<D>(next.angularVelocity, arm(body, row))).norm();
            for (int a = 0; a < D; ++a) {
                if (_params.periodic[a]) continue;
                const Real near = reach + 2 * dt * speed;
                VecD n = VecD::Zero();
                n[a] = 1;
                if (x[a] - lo[a] < near) _contacts.push_back({Index(k), row, -1, -1, n, x[a] - lo[a], 0});
                if (hi[a] - x[a] < near) _contacts.push_back({Index(k), row, -1, -1, -n, hi[a] - x[a], 0});
            }
        }
    }
    if (_contacts.empty()) return;
    auto pointVelocity = [&](Index k, const VecD& a) {
        const Pose<D>& p = _nextPoses[std::size_t(k)];
        return VecD(p.velocity + cross<D>(p.angularVelocity, a));
    };
    for (int it = 0; it < kIterations; ++it) {
        Real largest = 0;  // the largest velocity change of this sweep [m/s]
        for (Contact& c : _contacts) {
            const Body<D>& A = _bodies[std::size_t(c.body)];
            const VecD ra = arm(A, c.row);
            const Spin<D> raxn = moment<D>(ra, c.normal);
            VecD v = pointVelocity(c.body, ra);
            Real invK = 1 / A.mass + raxn.squaredNorm() / A.inertia;
            VecD rb = VecD::Zero();
            Spin<D> rbxn = Spin<D>::Zero();
            if (c.otherBody >= 0) {
                const Body<D>& B = _bodies[std::size_t(c.otherBody)];
                rb = arm(B, c.other);
                rbxn = moment<D>(rb, c.normal);
                v -= pointVelocity(c.otherBody, rb);
                invK += 1 / B.mass + rbxn.squaredNorm() / B.inertia;
            } else if (c.other >= 0) {
                v -= _vel[c.other];  // a wall (zero) or a kinematic body's particle
            }
            const Real target = -(c.gap >= 0 ? c.gap : kBeta * c.gap) / dt;
            const Real total = std::max(c.impulse + (target - v.dot(c.normal)) / invK, Real(0));
            const Real dl = total - c.impulse;
            if (dl == 0) continue;
            c.impulse = total;
            Pose<D>& pa = _nextPoses[std::size_t(c.body)];
            pa.velocity += (dl / A.mass) * c.normal;
            pa.angularVelocity += (dl / A.inertia) * raxn;
            if (c.otherBody >= 0) {
                const Body<D>& B = _bodies[std::size_t(c.otherBody)];
                Pose<D>& pb = _nextPoses[std::size_t(c.otherBody)];
                pb.velocity -= (dl / B.mass) * c.normal;
                pb.angularVelocity -= (dl / B.inertia) * rbxn;
            }
            largest = std::max(largest, std::abs(dl) * invK);
        }
        if (largest < Real(1e-6) * _params.h / dt) break;  // a millionth of a spacing per step
    }
}

template <int D>
void SphSolver<D>::moveBodies()
{
    placeBodies();
}

template <int D>
void SphSolver<D>::integrate()
{
    // eq. 6, symplectic Euler: the new velocity moves the particle.
    const Real dt = _dt;
    parallelForLight(_nFluid, resolveThreads(_threads), [&](Index i) {
        _vel[i] += dt * _acc[i];
        _pos[i] += dt * _vel[i];
    });
    if (_periodicAny) wrapPeriodic();
    _time += dt;
    ++_steps;
}

template <int D>
void SphSolver<D>::wrapPeriodic()
{
    // A particle that crossed a periodic side re-enters at the other one.
    const VecD lo = _params.domainMin, hi = _params.domainMax;
    parallelForLight(_nFluid, resolveThreads(_threads), [&](Index i) {
        for (int a = 0; a < D; ++a) {
            if (!_params.periodic[a]) continue;
            Real& x = _pos[i][a];
            if (x < lo[a])
                x += _period[a];
            else if (x >= hi[a])
                x -= _period[a];
        }
    });
}

template <int D>
void SphSolver<D>::resolveCollision()
{
    // The course's push-back: a particle past a wall is put back on it, and
    // its velocity becomes the push-back displacement over dt, so the normal
    // motion reverses (at most at the incoming speed) and the tangential
    // motion stops.
    VecD lo = _params.wallMin(), hi = _params.wallMax();
    for (int a = 0; a < D; ++a)
        if (_params.periodic[a])
            lo[a] = -std::numeric_limits<Real>::infinity(), hi[a] = std::numeric_limits<Real>::infinity();
    const Real invDt = 1 / _dt;
    parallelForLight(_nFluid, resolveThreads(_threads), [&](Index i) {
        const VecD p0 = _pos[i];
        bool outside = false;
        for (int a = 0; a < D; ++a) outside |= (p0[a] < lo[a]) || (p0[a] > hi[a]);
        if (!outside) return;
        const VecD p = p0.cwiseMax(lo).cwiseMin(hi);
        _pos[i] = p;
        _vel[i] = (p - p0) * invDt;
    });
}

// --- time step and health -----------------------------------------------------

template <int D>
typename SphSolver<D>::TimeStepLimits SphSolver<D>::limitsFor(Real vmax, Real amax) const
{
    const Real inf = std::numeric_limits<Real>::infinity();
    const Real h = _params.h;
    TimeStepLimits l;
    // DFSPH's pressure is implicit: its CFL condition is on the flow speed alone, cfl h / |v|max.
    const bool dfsph = _params.solver == Solver::DFSPH;
    const Real speed = dfsph ? vmax : _c + vmax;
    l.acoustic = speed > 0 ? _params.cfl * h / speed : inf;
    l.viscous = _params.nu > 0 ? _params.viscousFactor * h * h / _params.nu : inf;
    l.force = amax > 0 && !dfsph ? _params.forceFactor * std::sqrt(h / amax) : inf;
    return l;
}

namespace {
struct MaxSpeeds {
    float v2 = 0, a2 = 0;
};
}  // namespace

template <int D>
typename SphSolver<D>::TimeStepLimits SphSolver<D>::timeStepLimits() const
{
    const MaxSpeeds m = parallelReduce(
        _nFluid, resolveThreads(_threads), MaxSpeeds{},
        [&](Index i, MaxSpeeds& acc) {
            acc.v2 = std::max(acc.v2, _vel[i].squaredNorm());
            acc.a2 = std::max(acc.a2, _acc[i].squaredNorm());
        },
        [](MaxSpeeds& r, const MaxSpeeds& part) {
            r.v2 = std::max(r.v2, part.v2);
            r.a2 = std::max(r.a2, part.a2);
        });
    Real v2 = m.v2;
    // A moving body's particles carry their speed into the fluid's
    // neighbourhoods: the acoustic condition counts them too.
    if (_movingBodies)
        for (Index b = _bodyRowsBegin; b < particleCount(); ++b) v2 = std::max(v2, _vel[b].squaredNorm());
    return limitsFor(std::sqrt(v2), std::sqrt(m.a2));
}

template <int D>
void SphSolver<D>::chooseTimeStep()
{
    // After the forces, before the integration: the force condition sees
    // this step's accelerations. max is exact, so the choice does not depend
    // on the thread count.
    const TimeStepLimits l = timeStepLimits();
    Real dt = l.acoustic;
    _dtReason = _params.solver == Solver::DFSPH ? "cfl" : "acoustic";
    if (l.viscous < dt) dt = l.viscous, _dtReason = "viscous";
    if (l.force < dt) dt = l.force, _dtReason = "force";
    if (dt > _params.dtMax) dt = _params.dtMax, _dtReason = "dt_max";
    if (dt < _params.dtMin) dt = _params.dtMin, _dtReason = "dt_min", ++_dtMinHits;
    if (_landing) {
        // Land on the output time: the last step ends there, and a last
        // stretch shorter than two steps is split in two equal ones rather
        // than leaving a sliver.
        const double left = _landAt - _time;
        if (left <= dt)
            dt = static_cast<Real>(left), _dtReason = "output";
        else if (left < 2.0 * dt)
            dt = static_cast<Real>(left / 2), _dtReason = "output";
    }
    _dt = dt;
}

template <int D>
std::string SphSolver<D>::describeParticle(Index i, bool withDensity) const
{
    std::ostringstream s;
    s.precision(6);
    s << "(" << (i < _nFluid ? "fluid" : "boundary") << ") at x = (" << _pos[i].transpose() << "), v = ("
      << _vel[i].transpose() << ")";
    if (withDensity) s << ", rho = " << _d[i] << ", p = " << _p[i];
    return s.str();
}

namespace {
// The first offending particle of each check (INT32_MAX: none), and the
// largest speed and acceleration, in one pass.
struct Health {
    Index nonFinite = std::numeric_limits<Index>::max();
    Index outside = std::numeric_limits<Index>::max();
    Index compressed = std::numeric_limits<Index>::max();
    Index fast = std::numeric_limits<Index>::max();
};
}  // namespace

template <int D>
void SphSolver<D>::checkHealth()
{
    // Runs after computePressure: positions, velocities, densities and
    // pressures all describe the state at the start of this step (the result
    // of the previous one), so a state that passes is consistent and becomes
    // the last good state.
    if (_steps % _params.checkEvery != 0) return;
    inspect(true);
}

template <int D>
void SphSolver<D>::checkResult()
{
    // At the end of step() and advanceTo(): the last step's result has not
    // had its densities computed yet, so check what can be checked without
    // them, and never hand back a non-finite state.
    if (_params.checkEvery > 0) inspect(false);
}

template <int D>
void SphSolver<D>::inspect(bool withDensity)
{
    const VecD lo = _params.domainMin, hi = _params.domainMax;
    const Real rhoMax = _params.rho0 * (1 + _params.maxDensityError);
    const Real c2 = _c * _c;
    const Health h = parallelReduce(
        _nFluid, resolveThreads(_threads), Health{},
        [&](Index i, Health& acc) {
            const VecD& x = _pos[i];
            const Real v2 = _vel[i].squaredNorm();
            const bool finite = x.allFinite() && std::isfinite(v2) &&
                                (!withDensity || (std::isfinite(_d[i]) && std::isfinite(_p[i])));
            if (!finite)
                acc.nonFinite = std::min(acc.nonFinite, i);
            else if ((x.array() < lo.array()).any() || (x.array() > hi.array()).any())
                acc.outside = std::min(acc.outside, i);
            if (withDensity && _d[i] > rhoMax) acc.compressed = std::min(acc.compressed, i);
            if (v2 > c2) acc.fast = std::min(acc.fast, i);
        },
        [](Health& r, const Health& p) {
            r.nonFinite = std::min(r.nonFinite, p.nonFinite);
            r.outside = std::min(r.outside, p.outside);
            r.compressed = std::min(r.compressed, p.compressed);
            r.fast = std::min(r.fast, p.fast);
        });

    const Index none = std::numeric_limits<Index>::max();
    Index nonFinite = h.nonFinite;
    // A dynamic body's pose comes from the fluid's forces: if they blew up,
    // so did its particles.
    if (nonFinite == none && _dynamicBodies)
        for (Index b = _bodyRowsBegin; b < particleCount() && nonFinite == none; ++b)
            if (!_pos[b].allFinite() || !_vel[b].allFinite()) nonFinite = b;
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
    if (!check) {
        if (withDensity) saveGoodState();
        return;
    }

    Failure f;
    f.check = check;
    f.step = _steps;
    f.time = _time;
    f.particle = _ids[bad];
    std::ostringstream why;
    why.precision(6);
    if (f.check == "compression")
        why << "; rho / rho0 - 1 = " << (_d[bad] / _params.rho0 - 1)
            << " > max_density_error = " << _params.maxDensityError;
    else if (f.check == "speed")
        why << "; |v| = " << _vel[bad].norm() << " m/s > c0 = " << _c << " m/s";
    else if (f.check == "outside-domain")
        why << "; the domain is [" << lo.transpose() << "] - [" << hi.transpose() << "]";
    f.values = describeParticle(bad, withDensity) + why.str();
    restoreGoodState();
    f.dtAllowed = timeStepLimits().stable();
    f.goodStep = _goodSteps;
    f.goodTime = _goodTime;
    _failure = f;
    _hasFailure = true;
    throw SimulationUnstable(f);
}

template <int D>
void SphSolver<D>::saveGoodState()
{
    // Positions, velocities and row order are the whole state: densities,
    // pressures and accelerations follow from them (restoreGoodState).
    // Sized by the first call, then copied into: no allocation.
    _goodPos = _pos;
    _goodVel = _vel;
    _goodIds = _ids;
    _goodTime = _time;
    _goodSteps = _steps;
    _goodDt = _dt;
    _goodPoses.resize(_bodies.size());
    for (std::size_t k = 0; k < _bodies.size(); ++k) _goodPoses[k] = _bodies[k].pose;
}

template <int D>
void SphSolver<D>::restoreGoodState()
{
    _pos = _goodPos;
    _vel = _goodVel;
    _ids = _goodIds;
    _time = _goodTime;
    _steps = _goodSteps;
    _dt = _goodDt;
    for (std::size_t k = 0; k < _bodies.size(); ++k) _bodies[k].pose = _goodPoses[k];
    // Recompute what follows from the state, as the step from it computed it
    // (deterministic, so the same numbers): the boundary bins, densities,
    // pressures, accelerations and the forces on the bodies.
    if (_movingBodies) binBoundary();  // (the body particles came back with _pos)
    buildNeighbor();
    computeDensity();
    if (_params.solver == Solver::DFSPH)
        computeAlpha();  // (DFSPH's pressures come from its solve, which is not re-run here)
    else
        computePressure();
    applyBodyForce();
    if (_forcePass) (this->*_forcePass)();  // the same force pass as update(), for the same rounding
    if (!_bodies.empty()) computeBodyForces();
}

template class SphSolver<2>;
template class SphSolver<3>;

}  // namespace sph

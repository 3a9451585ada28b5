// SphSolver: the course's weakly compressible SPH solver (Kiwon Um's SPH
// exercise, Telecom Paris), for D = 2 (and D = 3).
//
// One step, update(), runs the exercise's passes in order:
//
//   buildNeighbor       particles into the cells of _pidxInGrid   (sec. 2.1)
//   computeDensity      rho_i = sum_j m_j W_ij                     (eq. 1)
//   computePressure     p_i = k ((rho_i / rho0)^gamma - 1)         (eq. 3)
//   checkHealth         non-finite, outside, compressed, supersonic
//   applyBodyForce      a_i = g                                    (eq. 2)
//   applyPressureForce  symmetric pressure gradient                (eq. 4)
//   applyViscousForce   the course's viscosity, if nu > 0          (eq. 5)
//                       (one neighbour loop for both: applyPressureAndViscousForce)
//   computeBodyForces   the fluid's force and torque on each body, if any
//   chooseTimeStep      the stability conditions, if adaptive
//   integrateBodies     moving bodies' poses at the end of the step, if any
//   integrate           symplectic Euler                           (eq. 6)
//   moveBodies          moving bodies' particles to their poses, if any
//   resolveCollision    push-back at the walls, if walls are on    (sec. 5)
//
// WCSPH's density and force passes sum over cell blocks, kLanes candidates at a
// time (sph/cell_block.hpp); DFSPH's passes walk each particle's neighbours.
//
// checkHealth judges the state the step starts from, once its densities are
// known; step() and advanceTo() also check their final state (without
// densities). A failed check puts the solver back to its last good state and
// throws SimulationUnstable (sph/health.hpp).
//
// Which passes run is decided once, when particles are set, so a scene
// without viscosity, walls or bodies never pays for them.
//
// Particle layout: fluid particles occupy [0, fluidCount()), boundary
// particles (section 5) [fluidCount(), particleCount()): first the walls
// (setParticles' boundary array, which never moves), then each body's
// particles (sph/bodies.hpp), body after body. Boundary rows never change
// order. Each boundary particle carries a volume V_b (Akinci et al. 2012,
// see computeBoundaryVolumes), so that it adds rho0 V_b W_ib to the density
// of a fluid particle whatever the wall's sampling. Their pressure is
// mirrored from the fluid particle that meets them, with the hydrostatic
// difference between the two (p_b = p_i + rho_i g . (x_b - x_i), rho_b =
// rho_i in eq. 4); their velocity (zero unless a body moves them) enters eq. 5.
//
// The state arrays are contiguous (N x D floats for vectors) and are never
// reallocated after setParticles(): views on them stay valid until the next
// setParticles() call.
#pragma once

#include "sph/bodies.hpp"
#include "sph/cell_block.hpp"
#include "sph/cell_lists.hpp"
#include "sph/dfsph.hpp"
#include "sph/grid.hpp"
#include "sph/health.hpp"
#include "sph/kernel.hpp"
#include "sph/parallel.hpp"
#include "sph/parameters.hpp"
#include "sph/types.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

namespace sph {

template <int D>
class SphSolver {
public:
    using VecD = Vec<D>;

    explicit SphSolver(const Parameters<D>& params = Parameters<D>());

    // Replaces all particles. fluid and boundary are row-major n x D arrays
    // of positions [m]; fluid velocities start at zero. boundary holds the
    // walls (static); bodies are solids with their own particles and motion
    // (sph/bodies.hpp). Throws std::invalid_argument for an empty fluid set,
    // a position that is not finite or lies outside the domain, or a bad body
    // (dynamic in 3D, no mass, a kinematic body without a path).
    void setParticles(const std::vector<VecD>& fluid, const std::vector<VecD>& boundary = {},
                      const std::vector<BodySpec<D>>& bodies = {});
    void setParticles(const Real* fluid, Index nFluid, const Real* boundary, Index nBoundary,
                      const std::vector<BodySpec<D>>& bodies = {});

    // One time step: of size parameters().dt, or chosen by the stability
    // conditions when adaptive. Throws SimulationUnstable (state rolled back
    // to the last good one) when a health check fails.
    void update();
    // n time steps.
    void step(long n);
    // Steps until time() reaches `until`: fixed dt takes ceil((until - t) / dt)
    // steps; adaptive dt shortens the last steps to land on `until` exactly.
    void advanceTo(double until);
    // One step toward `until`: with an adaptive dt, shortened so as not to
    // pass it (as advanceTo's last step is); with a fixed dt, one step while
    // `until` is ahead (as advanceTo counts them). For observing every step.
    void stepToward(double until);

    // --- time stepping ----------------------------------------------------
    struct TimeStepLimits {
        // [s]; +inf where a condition does not apply. Under DFSPH acoustic is the
        // CFL condition on the flow speed alone, cfl h / |v|max, and force is +inf.
        Real acoustic, viscous, force;
        Real stable() const { return std::min(acoustic, std::min(viscous, force)); }
    };
    // The three conditions for the current velocities and accelerations.
    TimeStepLimits timeStepLimits() const;
    // The dt of the last step (or the fixed dt before any step) and the condition that set it.
    Real dt() const { return _dt; }
    const char* dtReason() const { return _dtReason; }
    long long dtMinHits() const { return _dtMinHits; }
    void setTimeStep(Real dt);
    void setAdaptive(bool adaptive);
    // For restarts: the clock a saved state was taken at.
    void setClock(double time, long long steps);
    // The failure of the last update() that threw, if any.
    const Failure* lastFailure() const { return _hasFailure ? &_failure : nullptr; }

    // --- state ---------------------------------------------------------
    Index particleCount() const { return static_cast<Index>(_pos.size()); }
    Index fluidCount() const { return _nFluid; }
    Index boundaryCount() const { return particleCount() - _nFluid; }
    double time() const { return _time; }
    long long steps() const { return _steps; }

    std::vector<VecD>& positions() { return _pos; }
    std::vector<VecD>& velocities() { return _vel; }
    const std::vector<VecD>& positions() const { return _pos; }
    const std::vector<VecD>& velocities() const { return _vel; }
    const std::vector<VecD>& accelerations() const { return _acc; }
    const std::vector<Real>& densities() const { return _d; }
    const std::vector<Real>& pressures() const { return _p; }
    const std::vector<Kind>& kinds() const { return _kind; }
    // The particle (its index when the particles were set) that each row
    // holds. Fluid rows are reordered by cell every parameters().sortEvery
    // steps for memory locality; boundary rows never move.
    const std::vector<Index>& ids() const { return _ids; }
    // For restarts: the row order a saved state was taken in (a permutation of the fluid ids).
    void setIds(const std::vector<Index>& ids);
    // Volume V_b of each boundary particle (indexed from 0 = first boundary particle).
    const std::vector<Real>& boundaryVolumes() const { return _bvol; }

    // --- bodies ------------------------------------------------------------
    // The walls are the first wallCount() boundary particles; body k's
    // particles are rows [body(k).first, body(k).first + body(k).count).
    Index wallCount() const { return _bodyRowsBegin - _nFluid; }
    Index bodyCount() const { return static_cast<Index>(_bodies.size()); }
    const Body<D>& body(Index k) const { return _bodies.at(std::size_t(k)); }
    const std::vector<Body<D>>& bodies() const { return _bodies; }
    // The fluid's force on each body particle at the last force pass [N],
    // indexed from 0 = the first particle of body 0.
    const std::vector<VecD>& bodyParticleForces() const { return _bforce; }
    // For restarts: every body's pose (bodyCount() of them); places the
    // moving bodies' particles. Throws std::invalid_argument for a wrong
    // count or a pose that is not finite.
    void setBodyPoses(const std::vector<Pose<D>>& poses);

    const Parameters<D>& parameters() const { return _params; }
    const CubicSpline<D>& kernel() const { return _kernel; }
    Real mass() const { return _m0; }
    Real stiffness() const { return _k; }
    Real soundSpeed() const { return _c; }

    // OpenMP threads for this solver's passes; 0 follows OMP_NUM_THREADS.
    void setThreads(int n);
    int threads() const { return _threads; }

    // --- the course's grid API -----------------------------------------
    int resX() const { return _grid.resX(); }
    int resY() const { return _grid.resY(); }
    template <int E = D, std::enable_if_t<E == 3, int> = 0>
    int resZ() const
    {
        return _grid.res(2);
    }
    template <int E = D, std::enable_if_t<E == 2, int> = 0>
    Index idx1d(int i, int j) const
    {
        return _grid.idx1d(i, j);
    }
    template <int E = D, std::enable_if_t<E == 3, int> = 0>
    Index idx1d(int i, int j, int k) const
    {
        return _grid.idx1d(i, j, k);
    }
    const Grid<D>& grid() const { return _grid; }
    // Fluid particle indices in each cell, as of the last buildNeighbor():
    // pidxInGrid()[idx1d(i, j)] iterates the particles of cell (i, j).
    const CellLists& pidxInGrid() const { return _pidxInGrid; }

    // Calls fn(j, xij, r) for every fluid particle j with r = |x - x_j| < 2h,
    // where xij = x - x_j; includes the particle at x itself (r = 0).
    template <class Fn>
    void forEachFluidNeighbor(const VecD& x, Fn&& fn) const
    {
        forEachIn(_pidxInGrid, x, fn);
    }
    // The same over boundary particles; j is a particle index (>= fluidCount()).
    template <class Fn>
    void forEachBoundaryNeighbor(const VecD& x, Fn&& fn) const
    {
        forEachIn(_bidxInGrid, x, fn);
    }

    // --- the passes, in the order update() calls them --------------------
    // Public so that a student (or a test) can run and inspect one at a time.
    // The force passes read p / rho^2 and 1 / rho, which computePressure leaves.
    void buildNeighbor();
    void computeDensity();
    void computePressure();
    void applyBodyForce();
    void applyPressureForce();
    void applyViscousForce();
    void computeBodyForces();
    void chooseTimeStep();
    void integrateBodies();
    void integrate();
    void moveBodies();
    void resolveCollision();
    void checkHealth();
    // DFSPH (parameters().solver == Solver::DFSPH; sph/dfsph.hpp, src/dfsph.cpp).
    void computeAlpha();
    void divergenceSolve();
    void pressureSolve();
    // What the DFSPH solves did (iterations, errors, non-convergence).
    const SolverStats& solverStats() const { return _stats; }
    // DFSPH's kappa of the last step per fluid row (its warm start), and for
    // restarts setting it back (fluidCount() values, finite and >= 0).
    const std::vector<Real>& warmStart() const { return _kappaSum; }
    void setWarmStart(const std::vector<Real>& kappa);

    // --- what ran -------------------------------------------------------
    // Names of the passes update() runs, in order.
    std::vector<std::string> passNames() const;
    // Wall seconds spent in each pass since setParticles(), in passNames() order.
    std::vector<double> passSeconds() const;

private:
    using Pass = void (SphSolver::*)();
    struct PassEntry {
        const char* name;
        Pass run;
        double seconds;
    };

    void configurePasses();
    // Tait equation of state, eq. 3: p = k ((rho / rho0)^gamma - 1).
    // (Seven: gamma = 7; Clamp: parameters().clampPressure.)
    template <bool Seven, bool Clamp>
    Real taitPressure(Real rho) const;
    // The distance factor of eq. 5: (x_ij . grad W_ij) / (x_ij . x_ij + 0.01 h^2) = r W'(r) / (r^2 + 0.01
    // h^2).
    Real viscousFactor(Real r) const { return _kernel.derivative_f(r) * r / (r * r + _viscEps); }
    // Eq. 5's 1 / rho weight of the pair (i, j), as own + other / rho_j:
    // the course's 1 / rho_j, or (1/rho_i + 1/rho_j) / 2 with
    // parameters().symmetricViscosity. Set per fluid row i, no branch per pair.
    struct ViscousWeight {
        Real own, other;
        Real operator()(Real invRhoJ) const { return own + other * invRhoJ; }
    };
    ViscousWeight viscousWeight(Index i) const
    {
        return _params.symmetricViscosity ? ViscousWeight{Real(0.5) * _invRho[i], Real(0.5)}
                                          : ViscousWeight{0, 1};
    }
    // The pressure of a boundary particle b as fluid particle i sees it:
    // mirrored, p_b = p_i + rho_i g . (x_b - x_i), with rhoG = rho_i g and
    // xib = x_i - x_b; clamped at 0 when the EOS is, so that a wall never
    // pulls the fluid. (A moving body's own acceleration is left out of the
    // hydrostatic difference: its effect is of order rho |a_b| h.)
    Real boundaryPressure(Real p, const VecD& rhoG, const VecD& xib) const
    {
        const Real pb = p - rhoG.dot(xib);
        return _params.clampPressure ? std::max(Real(0), pb) : pb;  // (no branch: see taitPressure)
    }
    // DFSPH's counterpart, in kappa (= rho0 p / rho^2) units: kappa_b =
    // kappa_i - head, with head = rho0 / rho_i g . x_ib the hydrostatic
    // difference, capped at `cap` (the particle's kappa of the last step) so
    // that kappa_b >= 0 holds for a settled state and a wall above the fluid
    // does not pull it. Linear in kappa_i, so the solve stays a Jacobi one.
    Real mirrorHead(Real invRho, const VecD& g, const VecD& xib, Real cap) const
    {
        return std::min(_params.rho0 * invRho * g.dot(xib), cap);
    }
    // DFSPH's kappa of fluid row i over the whole step: the constant-density
    // solve's plus the divergence solve's impulse over dt (invDt = 1 / dt);
    // the reported pressure and the force on the bodies both come from it.
    Real stepKappa(Index i, Real invDt) const { return _kappaSum[i] + _kappaDiv[i] * invDt; }
    // Whether eq. 5 acts between fluid and boundary particles.
    bool wallViscosity() const { return _params.nu > 0 && _params.wallFriction > 0; }
    void computeBoundaryVolumes();
    void makeBodies(const std::vector<BodySpec<D>>& specs);
    // Puts the particles of the moving bodies at their poses (x_b, v_b) and
    // re-bins the boundary particles.
    void placeBodies();
    void binBoundary();
    // The lever arm R r_b of body row `row` (k: its body).
    VecD arm(const Body<D>& body, Index row) const
    {
        return body.pose.rotation * body.local[std::size_t(row - body.first)];
    }
    Pose<D> kinematicPose(Index k, double t) const;
    void resolveContacts(Real dt);
    void checkPosition(const VecD& x, const char* what, Index i) const;
    void saveGoodState();
    void restoreGoodState();
    TimeStepLimits limitsFor(Real vmax, Real amax) const;
    std::string describeParticle(Index i, bool withDensity) const;
    void inspect(bool withDensity);
    void checkResult();

    // The boundary loops are compiled in or out, chosen once in
    // configurePasses(), so a scene without boundary particles pays nothing.
    // Eq. 1 two ways: DFSPH's walks each particle's neighbours and counts
    // them (its solve stores the pairs); WCSPH's runs over cell blocks.
    template <bool WithBoundary>
    void densityPass();
    template <bool WithBoundary>
    void densityBlockPass();
    // Eq. 1's boundary term for a fluid particle at x, rho0 sum_b V_b W_ib;
    // adds the number of boundary neighbours to count.
    Real boundaryDensity(const VecD& x, Index& count) const;
    template <bool WithBoundary, bool Pressure, bool Viscosity>
    void forcePass();

    template <class Fn>
    void forEachIn(const CellLists& cells, const VecD& x, Fn&& fn) const
    {
        // One well-predicted branch per particle, none per pair.
        if (_periodicAny)
            forEachInT<true>(cells, x, fn);
        else
            forEachInT<false>(cells, x, fn);
    }

    // x - x_j, across a periodic seam to the nearest image.
    template <bool Periodic>
    VecD separation(const VecD& x, Index j) const
    {
        VecD xij = x - _pos[j];
        if constexpr (Periodic)
            xij -= _period.cwiseProduct((xij.cwiseProduct(_invPeriod)).array().round().matrix());
        return xij;
    }

    // WCSPH's fluid loops (sph/cell_block.hpp): copies the fluid positions
    // and fill(j, k, fields)'s fields of each row j into _sorted in cell
    // order (k), then calls row(i, k, runs) for every fluid row i, k its
    // place in cell order and runs the block around the cell it was binned
    // in at the last buildNeighbor(). Rows are taken in cell order, in
    // chunks shared among the threads; a row's result does not depend on
    // which thread or chunk took it.
    template <int Fields, class Fill, class Row>
    void forEachRowByCell(Fill&& fill, Row&& row)
    {
        const std::vector<Index>& order = _pidxInGrid.entries();
        if (order.size() != std::size_t(_nFluid))
            throw std::logic_error(
                "the neighbour grid does not hold the particles; call buildNeighbor() first");
        const int threads = resolveThreads(_threads);
        std::array<Real*, D + Fields> f;
        for (int a = 0; a < D + Fields; ++a) f[std::size_t(a)] = _sorted.field(a);
        parallelForLight(_nFluid, threads, [&](Index k) {
            const Index j = order[std::size_t(k)];
            for (int a = 0; a < D; ++a) f[std::size_t(a)][k] = _pos[std::size_t(j)][a];
            fill(j, k, f.data() + D);
        });
        constexpr Index kChunk = 256;
        parallelFor((_nFluid + kChunk - 1) / kChunk, threads, [&](Index chunk) {
            BlockRuns<D> runs;
            Index gathered = -1;
            const Index end = std::min(_nFluid, (chunk + 1) * kChunk);
            for (Index k = chunk * kChunk; k < end; ++k) {
                const Index i = order[std::size_t(k)], cell = _cellOfFluid[std::size_t(i)];
                if (cell != gathered) {
                    runs.gather(_grid, _pidxInGrid, cell);
                    gathered = cell;
                }
                row(i, k, static_cast<const BlockRuns<D>&>(runs));
            }
        });
    }

    template <bool Periodic, class Fn>
    void forEachInT(const CellLists& cells, const VecD& x, Fn&& fn) const
    {
        // The candidates of a run of cells are filtered into a small buffer
        // without a branch (the count advances by r2 < sr2), then handed to
        // fn in their order. A branch per candidate is taken about half the
        // time in a disordered flow and mispredicted as often (on a lattice
        // it is predicted perfectly). Measured, 1 thread: at 10k the developed
        // flow ran at 1.92 M/s with the branch, 3.20 without; at 100k the
        // shuffled column 2.9-3.3 against 3.7-4.0, while the lattice start,
        // where the branch never misses, went from 4.9-5.5 to 4.3-4.7: a
        // real flow is disordered after its first moments. Same pairs, same
        // order: the same sums bit for bit. (Measured and dropped: one buffer
        // for all the runs around x, and a buffer of indices only, the
        // offsets computed again: both slower.)
        constexpr int kBuffer = 32;
        const Real sr2 = _kernel.supportRadius2();
        _grid.forEachRunAround(_grid.cellOf(x), [&](Index c0, Index c1) {
            const auto run = cells.run(c0, c1);
            for (const Index* it = run.begin(); it != run.end();) {
                Index js[kBuffer];
                Real r2s[kBuffer];
                VecD xs[kBuffer];
                int m = 0;
                for (const Index* stop = it + std::min<std::ptrdiff_t>(kBuffer, run.end() - it); it != stop;
                     ++it) {
                    const Index j = *it;
                    const VecD xij = separation<Periodic>(x, j);
                    const Real r2 = xij.squaredNorm();
                    js[m] = j;
                    r2s[m] = r2;
                    xs[m] = xij;
                    m += r2 < sr2;
                }
                for (int k = 0; k < m; ++k) fn(js[k], xs[k], std::sqrt(r2s[k]));
            }
        });
    }

    // DFSPH's sweeps (src/dfsph.cpp).
    void configureDfsph();
    template <bool WithBoundary>
    void alphaPass();
    template <bool WithBoundary>
    void pairViscousPass();
    template <bool WithBoundary, bool Predicted>
    double sourcePass();
    template <bool WithBoundary, bool ToAcceleration>
    void kappaPass(Real dt);

    // advanceTo and stepToward: at most maxSteps of the steps that reach `until`.
    void advance(double until, long maxSteps);
    void wrapPeriodic();
    void reorderByCell();
    template <class T>
    void permuteRows(std::vector<T>& values, std::vector<T>& scratch, const std::vector<Index>& order);

    Parameters<D> _params;
    CubicSpline<D> _kernel;
    Grid<D> _grid;
    Real _m0, _k, _c;
    int _threads = 0;
    bool _periodicAny = false;
    VecD _period = VecD::Zero(), _invPeriod = VecD::Zero();  // L and 1/L along periodic axes, 0 elsewhere

    Index _nFluid = 0;
    std::vector<VecD> _pos, _vel, _acc;
    std::vector<Real> _d, _p;
    std::vector<Real> _invRho, _pOverRho2;  // per fluid particle, from computePressure
    std::vector<Kind> _kind;
    std::vector<Real> _bvol;
    Real _viscEps = 0;  // the 0.01 h^2 of eq. 5

    // DFSPH, per fluid particle (sized by configurePasses() when the solver is dfsph).
    std::vector<Real> _alpha;      // stiffness factor alpha_i [m^2]
    std::vector<Real> _kappa;      // this sweep's kappa_i [m^2/s^2], or kappa^v_i dt [m^2/s]
    std::vector<Real> _kappaSum;   // the step's kappa_i (warm start + sweeps), carried to the next step
    std::vector<Real> _source;     // the solve's source: rho*/rho0 - 1 or (D rho/Dt)/rho0, clamped at 0
    Real _sourcePeak = 0;          // its largest value, from the last sourcePass
    std::vector<VecD> _vstar;      // the predicted velocity v + dt a, within the push-back walls
    std::vector<Real> _kappaLast;  // the last step's kappa_i, mirrorHead's cap (alphaPass)
    std::vector<Real> _kappaDiv;   // the divergence solve's kappa^v_i dt, summed over the step's sweeps
    std::vector<VecD> _mirrorAcc;  // the acceleration of the mirrorHead part of the boundary term (alphaPass)
    // The step's neighbour pairs (alphaPass): rows [_pairStart[i], _pairStart[i + 1])
    // of _pairRow / _pairGrad (V_j grad W_ij) are i's, fluid ones before _pairSplit[i].
    std::vector<Index> _pairStart, _pairSplit, _pairRow;
    std::vector<VecD> _pairGrad;
    std::vector<Real> _pairVisc;  // eq. 5's F(r) per pair, when nu > 0 (pairViscousPass)
    SolverStats _stats;
    SortedFields _sorted;  // WCSPH: the fields its block loops read, in cell order (forEachRowByCell)

    // Bodies (sph/bodies.hpp). _groupOf[b] for boundary particle b (from 0):
    // 0 for the walls, k + 1 for body k.
    std::vector<Body<D>> _bodies;
    std::vector<Path<D>> _paths;      // per body; empty unless kinematic
    std::vector<Pose<D>> _nextPoses;  // integrateBodies' poses, committed when all are known
    std::vector<Index> _groupOf;
    std::vector<Index> _cellOfBoundary;
    std::vector<VecD> _bforce;  // per body particle, from computeBodyForces
    Index _bodyRowsBegin = 0;   // the first body row (= fluid + walls)
    bool _movingBodies = false;
    bool _dynamicBodies = false;
    struct Contact {
        Index body;       // the dynamic body
        Index row;        // its particle
        Index other;      // the other particle's row, or -1 for a domain wall
        Index otherBody;  // the other dynamic body, or -1 (static, kinematic or a domain wall)
        VecD normal;      // from the other towards the body
        Real gap;         // distance beyond contact [m] (< 0: overlapping)
        Real impulse;     // accumulated normal impulse [N s]
    };
    std::vector<Contact> _contacts;

    CellLists _pidxInGrid;            // fluid particles per cell
    CellLists _bidxInGrid;            // boundary particles per cell (re-binned only when bodies move)
    std::vector<Index> _cellOfFluid;  // cell of each fluid particle at the last build
    std::vector<Index> _ids;          // the particle each row holds (rows are reordered by cell)
    // Scratch for the reordering, sized once with the particles.
    std::vector<VecD> _scratchVec;
    std::vector<Real> _scratchReal;
    std::vector<Index> _scratchIndex;

    // The last state that passed the health checks.
    std::vector<VecD> _goodPos, _goodVel;
    std::vector<Index> _goodIds;
    std::vector<Pose<D>> _goodPoses;
    double _goodTime = 0;
    long long _goodSteps = 0;
    Real _goodDt = 0;

    std::vector<PassEntry> _passes;
    Pass _forcePass = nullptr;  // the force pass configurePasses() chose
    double _time = 0;
    long long _steps = 0;
    Real _dt = 0;
    const char* _dtReason = "fixed";
    long long _dtMinHits = 0;
    double _landAt = 0;  // adaptive steps shorten to land here (advanceTo)
    bool _landing = false;
    Failure _failure;
    bool _hasFailure = false;
};

}  // namespace sph

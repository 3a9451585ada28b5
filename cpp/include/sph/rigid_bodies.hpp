// The solids' motion: the bodies (sph/bodies.hpp) made from their specs,
// their particles placed from their poses, their poses advanced (kinematic
// paths, dynamic bodies by symplectic Euler with a contact solver), and the
// fluid's force on each body summed from its particles.
#pragma once

#include "sph/bodies.hpp"
#include "sph/neighbors/search.hpp"
#include "sph/parameters.hpp"
#include "sph/state.hpp"
#include "sph/types.hpp"

#include <vector>

namespace sph {

template <int D>
class RigidBodies {
public:
    using VecD = Vec<D>;

    // Makes the bodies of `specs`, whose particles are rows [rowsBegin,
    // rowsEnd) in spec order. Throws std::invalid_argument for a bad body
    // (dynamic in 3D, no mass, a kinematic body without a path, a pose that
    // is not finite).
    void make(const std::vector<BodySpec<D>>& specs, Index nFluid, Index rowsBegin, Index rowsEnd);

    const std::vector<Body<D>>& all() const { return _bodies; }
    std::vector<Body<D>>& all() { return _bodies; }
    bool empty() const { return _bodies.empty(); }
    bool moving() const { return _moving; }
    bool dynamic() const { return _dynamic; }
    Index rowsBegin() const { return _rowsBegin; }
    // Body group of boundary particle b (from 0): 0 for the walls, k + 1 for body k.
    Index groupOf(Index b) const { return _groupOf[std::size_t(b)]; }
    const std::vector<Index>& groups() const { return _groupOf; }
    // The fluid's force on each body particle [N], from the first body row on.
    std::vector<VecD>& particleForces() { return _bforce; }
    const std::vector<VecD>& particleForces() const { return _bforce; }

    // The lever arm R r_b of body row `row`.
    static VecD arm(const Body<D>& body, Index row)
    {
        return body.pose.rotation * body.local[std::size_t(row - body.first)];
    }
    // Body k's pose from its path at time t (checked: finite, a rotation).
    Pose<D> kinematicPose(Index k, double t) const;
    // Sets every moving body's pose (a restart); static ones keep theirs.
    void setPoses(const std::vector<Pose<D>>& poses);

    // x_b = X + R r_b, v_b = V + omega x (R r_b) for every moving body's
    // particles (the caller re-bins them).
    void place(ParticleState<D>& s, const PeriodicBox<D>& box, int threads) const;
    // The poses at the end of the step of size dt from time t, for every
    // moving body, committed once all are known (a kinematic path may
    // throw, and then nothing has changed).
    void advance(Real dt, double t, const Parameters<D>& params, const NeighborSearch<D>& nbr,
                 const ParticleState<D>& s);
    // F and tau of each body: its particles' forces summed in row order in
    // double (the same numbers for any thread count).
    void sumForces();

private:
    struct Contact {
        Index body;       // the dynamic body
        Index row;        // its particle
        Index other;      // the other particle's row, or -1 for a domain wall
        Index otherBody;  // the other dynamic body, or -1 (static, kinematic or a domain wall)
        VecD normal;      // from the other towards the body
        Real gap;         // distance beyond contact [m] (< 0: overlapping)
        Real impulse;     // accumulated normal impulse [N s]
    };
    void findContacts(Real dt, const Parameters<D>& params, const NeighborSearch<D>& nbr,
                      const ParticleState<D>& s);
    void resolveContacts(Real dt, const Parameters<D>& params, const NeighborSearch<D>& nbr,
                         const ParticleState<D>& s);
    void integrateDynamic(Real dt, double t, const Parameters<D>& params, const NeighborSearch<D>& nbr,
                          const ParticleState<D>& s);

    std::vector<Body<D>> _bodies;
    std::vector<Path<D>> _paths;      // per body; empty unless kinematic
    std::vector<Pose<D>> _nextPoses;  // advance's poses, committed when all are known
    std::vector<Index> _groupOf;
    std::vector<VecD> _bforce;
    std::vector<Contact> _contacts;
    Index _nFluid = 0;
    Index _rowsBegin = 0;  // the first body row (= fluid + walls)
    bool _moving = false;
    bool _dynamic = false;
};

}  // namespace sph

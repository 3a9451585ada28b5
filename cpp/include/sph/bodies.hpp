// Solids made of boundary particles (the exercise's section 5 and its
// extensions: static, moving and free solid objects).
//
// A body is a rigid set of boundary particles. Its particles are stored
// once in the body frame (r_b) and placed in the world from the body's pose:
//
//   x_b = X + R r_b,    v_b = V + omega x (R r_b)
//
// X is the world position of the body frame's origin, R its rotation, V and
// omega its linear and angular velocity. How the pose changes is the body's
// motion:
//
//   Static     never moves (walls, obstacles): its particles are never placed again.
//   Kinematic  the pose is given: a path, a function of time, is asked for the
//              pose at the end of each step (one-way coupling: the fluid
//              feels the body, the body does not feel the fluid).
//   Dynamic    a 2D rigid body (two-way coupling): mass M and moment of
//              inertia I about the frame origin, which is the centroid,
//              integrated by symplectic Euler from gravity and the force F
//              and torque tau of the fluid on its particles (the exact
//              reaction of the forces they exert on the fluid).
//
// Angular velocity and torque are a number (about z) in 2D and a vector in
// 3D: Spin<D>. Bodies are plain data; the solver (sph/solver.hpp) moves them.
#pragma once

#include "sph/types.hpp"

#include <Eigen/Geometry>  // cross products

#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

namespace sph {

enum class Motion : std::uint8_t { Static = 0, Kinematic = 1, Dynamic = 2 };

inline const char* motionName(Motion m)
{
    return m == Motion::Static ? "static" : (m == Motion::Kinematic ? "kinematic" : "dynamic");
}

// Angular velocity or torque: about z in 2D (one component), a vector in 3D.
template <int D>
using Spin = Eigen::Matrix<Real, D == 2 ? 1 : 3, 1>;

// omega x r: the velocity of a point at lever arm r of a body spinning at omega.
template <int D>
Vec<D> cross(const Spin<D>& w, const Vec<D>& r)
{
    if constexpr (D == 2)
        return Vec<D>(-w[0] * r[1], w[0] * r[0]);
    else
        return w.cross(r);
}

// r x f: the torque of a force f at lever arm r.
template <int D>
Spin<D> moment(const Vec<D>& r, const Vec<D>& f)
{
    if constexpr (D == 2) {
        Spin<D> t;
        t[0] = r[0] * f[1] - r[1] * f[0];
        return t;
    } else {
        return r.cross(f);
    }
}

// The 2D rotation by `angle` [rad], counter-clockwise.
inline Mat<2> rotation2(Real angle)
{
    const Real c = std::cos(angle), s = std::sin(angle);
    Mat<2> r;
    r << c, -s, s, c;
    return r;
}

// Where a body is and how it moves. In 2D, `angle` is the state (it keeps
// its winding: a stirrer's angle grows past 2 pi) and `rotation` follows
// from it; in 3D `rotation` is the state and `angle` is unused.
template <int D>
struct Pose {
    Vec<D> position = Vec<D>::Zero();           // X [m]
    Mat<D> rotation = Mat<D>::Identity();       // R: body frame to world
    Vec<D> velocity = Vec<D>::Zero();           // V [m/s]
    Spin<D> angularVelocity = Spin<D>::Zero();  // omega [rad/s]
    Real angle = 0;                             // 2D: the angle of R [rad]

    bool allFinite() const
    {
        return position.allFinite() && rotation.allFinite() && velocity.allFinite() &&
               angularVelocity.allFinite() && std::isfinite(angle);
    }
};

// A kinematic body's motion: the pose at time t [s]. Called once per step
// (and once when the particles are set), from the thread that steps.
template <int D>
using Path = std::function<Pose<D>(double)>;

// What setParticles() needs to make a body.
template <int D>
struct BodySpec {
    Motion motion = Motion::Static;
    std::vector<Vec<D>> particles;  // world positions of its boundary particles at t = 0 [m]
    Pose<D> pose;                   // the body frame at t = 0 (for a kinematic body, path(0) replaces it)
    Real mass = 0;                  // dynamic: M [kg] (2D: per unit depth)
    Real inertia = 0;               // dynamic: I about the frame origin [kg m^2]
    Path<D> path;                   // kinematic: the pose as a function of time
};

template <int D>
struct Body {
    Motion motion = Motion::Static;
    Index first = 0;            // its first particle row
    Index count = 0;            // its number of particles
    std::vector<Vec<D>> local;  // r_b: particle positions in the body frame [m]
    Pose<D> pose;
    Real mass = 0, inertia = 0;
    Vec<D> force = Vec<D>::Zero();     // F: the fluid's force on the body at the last force pass [N]
    Spin<D> torque = Spin<D>::Zero();  // tau: its torque about X [N m]

    bool moves() const { return motion != Motion::Static; }
};

}  // namespace sph

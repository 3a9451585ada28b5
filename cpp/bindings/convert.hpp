// What the binding files share: float32 point arrays and flat poses from
// Python, checked into the core's types (std::invalid_argument, a
// ValueError, naming the argument when they do not fit).
#pragma once

#include "sph/bodies.hpp"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace sphpy_bindings {

namespace py = pybind11;

using Array = py::array_t<sph::Real, py::array::c_style>;

template <int D>
inline const sph::Real* checkedPoints(const Array& a, const char* name, sph::Index& n)
{
    if (a.ndim() != 2 || a.shape(1) != D) {
        std::ostringstream s;
        s << name << ": expected an (N, " << D << ") float32 array, got shape (";
        for (py::ssize_t k = 0; k < a.ndim(); ++k) s << (k ? ", " : "") << a.shape(k);
        s << ")";
        throw std::invalid_argument(s.str());
    }
    n = static_cast<sph::Index>(a.shape(0));
    return a.data();
}

// A pose as a flat list of numbers, the form Python paths return and
// set_body_poses takes:
//   2D: x, y, angle, vx, vy, omega                               (6)
//   3D: x, y, z, R (row by row, 9), vx, vy, vz, wx, wy, wz      (18)
template <int D>
constexpr std::size_t kPoseSize = D == 2 ? 6 : 18;

template <int D>
inline sph::Pose<D> poseFromFlat(const std::vector<double>& v, const std::string& what)
{
    if (v.size() != kPoseSize<D>) {
        std::ostringstream s;
        s << what << ": expected " << kPoseSize<D> << " numbers for a " << D << "D pose, got " << v.size();
        throw std::invalid_argument(s.str());
    }
    sph::Pose<D> p;
    std::size_t k = 0;
    for (int a = 0; a < D; ++a) p.position[a] = sph::Real(v[k++]);
    if constexpr (D == 2) {
        p.angle = sph::Real(v[k++]);
        p.rotation = sph::rotation2(p.angle);
    } else {
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) p.rotation(r, c) = sph::Real(v[k++]);
    }
    for (int a = 0; a < D; ++a) p.velocity[a] = sph::Real(v[k++]);
    for (int a = 0; a < sph::Spin<D>::RowsAtCompileTime; ++a) p.angularVelocity[a] = sph::Real(v[k++]);
    return p;
}

}  // namespace sphpy_bindings

// BodySpec2 / BodySpec3 and Body2 / Body3: what the solver needs to make a
// body, and a body as the solver holds it.
#include "bindings.hpp"
#include "convert.hpp"

#include "sph/bodies.hpp"

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace py = pybind11;

namespace sphpy_bindings {

namespace {

// A Python callable held by the core. The core copies and destroys its
// paths without the GIL (the solver steps with the GIL released), so the
// Python object sits behind a shared pointer whose deleter takes the GIL,
// and a call takes the GIL for as long as Python runs.
template <int D>
struct PythonPath {
    std::shared_ptr<py::object> fn;
    explicit PythonPath(py::object f)
        : fn(new py::object(std::move(f)), [](py::object* p) {
              py::gil_scoped_acquire gil;
              delete p;
          })
    {
    }
    sph::Pose<D> operator()(double t) const
    {
        py::gil_scoped_acquire gil;
        return poseFromFlat<D>((*fn)(t).template cast<std::vector<double>>(),
                               "path(" + std::to_string(t) + ")");
    }
};

sph::Motion motionFromName(const std::string& name)
{
    if (name == "static") return sph::Motion::Static;
    if (name == "kinematic") return sph::Motion::Kinematic;
    if (name == "dynamic") return sph::Motion::Dynamic;
    throw std::invalid_argument("motion = '" + name + "': expected 'static', 'kinematic' or 'dynamic'");
}

template <int D>
void bindBodies(py::module_& m, const char* specName, const char* bodyName)
{
    using Spec = sph::BodySpec<D>;
    using B = sph::Body<D>;
    py::class_<Spec>(m, specName, "What the solver needs to make a body (sphpy.solids builds these).")
        .def(
            py::init([](const std::string& motion, const Array& particles, const std::vector<double>& pose,
                        sph::Real mass, sph::Real inertia, py::object path) {
                Spec s;
                s.motion = motionFromName(motion);
                sph::Index n = 0;
                const sph::Real* x = checkedPoints<D>(particles, "particles", n);
                s.particles.resize(std::size_t(n));
                for (sph::Index i = 0; i < n; ++i)
                    s.particles[std::size_t(i)] = Eigen::Map<const sph::Vec<D>>(x + std::size_t(i) * D);
                s.pose = poseFromFlat<D>(pose, "pose");
                s.mass = mass;
                s.inertia = inertia;
                if (!path.is_none()) {
                    if (!PyCallable_Check(path.ptr()))
                        throw std::invalid_argument("path: expected a callable of time");
                    s.path = PythonPath<D>(path);
                }
                return s;
            }),
            py::arg("motion"), py::arg("particles").noconvert(), py::arg("pose"), py::arg("mass") = 0,
            py::arg("inertia") = 0, py::arg("path") = py::none(),
            "motion: 'static', 'kinematic' or 'dynamic'; particles: (n, D) float32 world positions at t = 0; "
            "pose: the body frame at t = 0 as a flat pose (2D: x, y, angle, vx, vy, omega); mass [kg], "
            "inertia "
            "[kg m^2] about the frame origin (dynamic); path: t -> flat pose (kinematic)")
        .def_property_readonly("motion", [](const Spec& s) { return std::string(sph::motionName(s.motion)); })
        .def_property_readonly("count", [](const Spec& s) { return s.particles.size(); });

    py::class_<B>(m, bodyName, "A body's state in the solver (read-only; set_body_poses changes it).")
        .def_property_readonly("motion", [](const B& b) { return std::string(sph::motionName(b.motion)); })
        .def_readonly("first", &B::first, "its first particle row")
        .def_readonly("count", &B::count, "its number of particles")
        .def_readonly("mass", &B::mass)
        .def_readonly("inertia", &B::inertia)
        .def_property_readonly("position", [](const B& b) { return sph::Vec<D>(b.pose.position); })
        .def_property_readonly("angle", [](const B& b) { return b.pose.angle; })
        .def_property_readonly("rotation", [](const B& b) { return sph::Mat<D>(b.pose.rotation); })
        .def_property_readonly("velocity", [](const B& b) { return sph::Vec<D>(b.pose.velocity); })
        .def_property_readonly("angular_velocity",
                               [](const B& b) { return sph::Spin<D>(b.pose.angularVelocity); })
        .def_property_readonly("force", [](const B& b) { return sph::Vec<D>(b.force); })
        .def_property_readonly("torque", [](const B& b) { return sph::Spin<D>(b.torque); })
        .def_property_readonly(
            "pose",
            [](const B& b) {
                std::vector<double> v;
                for (int a = 0; a < D; ++a) v.push_back(b.pose.position[a]);
                if constexpr (D == 2) {
                    v.push_back(b.pose.angle);
                } else {
                    for (int r = 0; r < 3; ++r)
                        for (int c = 0; c < 3; ++c) v.push_back(b.pose.rotation(r, c));
                }
                for (int a = 0; a < D; ++a) v.push_back(b.pose.velocity[a]);
                for (int a = 0; a < sph::Spin<D>::RowsAtCompileTime; ++a)
                    v.push_back(b.pose.angularVelocity[a]);
                return v;
            },
            "the pose as a flat list (as set_body_poses takes it)")
        .def_property_readonly(
            "local",
            [](const B& b) {
                py::array_t<sph::Real> a({py::ssize_t(b.local.size()), py::ssize_t(D)});
                auto w = a.template mutable_unchecked<2>();
                for (std::size_t i = 0; i < b.local.size(); ++i)
                    for (int c = 0; c < D; ++c) w(py::ssize_t(i), c) = b.local[i][c];
                return a;
            },
            "its particles in the body frame [m] (a copy)");
}

}  // namespace

void bindBodies(py::module_& m)
{
    bindBodies<2>(m, "BodySpec2", "Body2");
    bindBodies<3>(m, "BodySpec3", "Body3");
}

}  // namespace sphpy_bindings

#include "bindings.hpp"

#include "sph/kernel.hpp"

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>

namespace py = pybind11;

namespace sphpy_bindings {

namespace {

template <int D>
void bindCubicSpline(py::module_& m, const char* name)
{
    using K = sph::CubicSpline<D>;
    using V = sph::Vec<D>;
    py::class_<K>(m, name, "The course's cubic spline kernel; h is the smoothing length, support 2h.")
        .def(py::init<sph::Real>(), py::arg("h") = 1)
        .def_property_readonly("smoothing_len", &K::smoothingLen)
        .def_property_readonly("support_radius", &K::supportRadius)
        .def_property_readonly("normalisation", &K::normalisation)
        .def(
            "f",
            [](const K& k, py::object l) { return py::vectorize([&k](sph::Real x) { return k.f(x); })(l); },
            py::arg("l"), "W as a function of the distance l (numbers or numpy arrays)")
        .def(
            "derivative_f",
            [](const K& k, py::object l) {
                return py::vectorize([&k](sph::Real x) { return k.derivative_f(x); })(l);
            },
            py::arg("l"), "dW/dl (numbers or numpy arrays)")
        .def(
            "w", [](const K& k, const V& r) { return k.w(r); }, py::arg("rij"))
        .def(
            "grad_w", [](const K& k, const V& r) { return V(k.grad_w(r)); }, py::arg("rij"))
        .def(
            "grad_w", [](const K& k, const V& r, sph::Real len) { return V(k.grad_w(r, len)); },
            py::arg("rij"), py::arg("len"));
}

}  // namespace

void bindKernel(py::module_& m)
{
    bindCubicSpline<2>(m, "CubicSpline2");
    bindCubicSpline<3>(m, "CubicSpline3");
}

}  // namespace sphpy_bindings

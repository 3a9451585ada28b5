// sphpy._core: the C++ SPH core as a Python module. The public API is the
// sphpy package; this module mirrors the C++ names.
#include "bindings.hpp"

#include "sph/parallel.hpp"

PYBIND11_MODULE(_core, m)
{
    m.doc() = "sphpy's C++17/Eigen SPH core (use the sphpy package's API)";
    m.attr("__version__") = SPHPY_VERSION;
    m.attr("has_openmp") = sph::haveOpenMP();
    sphpy_bindings::bindKernel(m);
    sphpy_bindings::bindParameters(m);
    sphpy_bindings::bindBodies(m);
    sphpy_bindings::bindSolver(m);
}

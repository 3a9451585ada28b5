// Declarations shared by the binding files; each binds one area of the core.
#pragma once

#include <pybind11/pybind11.h>

#include <string>

namespace sphpy_bindings {

void bindKernel(pybind11::module_& m);
void bindBodies(pybind11::module_& m);
void bindParameters(pybind11::module_& m);
void bindSolver(pybind11::module_& m);

// A Python whole number (an int or numpy integer, not a bool) in [lo, hi],
// or std::invalid_argument (ValueError) "name = <value as given>: <why>",
// the range and `note` in the why.
long long wholeNumber(const std::string& name, pybind11::handle value, long long lo, long long hi,
                      const char* note = "");

// Solver threads: at most 4 x the machine's cores and never over 1024, so
// that a typo does not crash OpenMP (100000 threads) or run for minutes.
int maxThreads();
int checkedThreads(pybind11::handle value);

}  // namespace sphpy_bindings

// What the build must contain for the other tests to mean what they say.
#include "check.hpp"
#include "helpers.hpp"

#include <cstdlib>
#include <cstring>

TEST("build/openmp-is-in-the-ci-build")
{
    // The "1 and 2 threads bit-identical" cases pass trivially on one thread;
    // CMake only warns when OpenMP is missing, so CI (CI=true) requires it.
    const char* ci = std::getenv("CI");
    if (ci != nullptr && std::strcmp(ci, "true") == 0) CHECK(sph::haveOpenMP());
}

// The cubic spline: normalisation, support, symmetry, derivative.
#include "check.hpp"

#include "sph/kernel.hpp"

#include <cmath>

using sph::CubicSpline;
using sph::Real;
using sph::Vec;

namespace {

// Midpoint rule of W over the cube [-2h, 2h]^D with n cells per axis.
// The cubic spline is C2, so the rule's error is O((4h/n)^2 W''), ~1e-5 at n = 200;
// the tolerance 1e-3 is the and leaves room for float evaluation.
template <int D>
double integralOfW(const CubicSpline<D>& k, int n)
{
    const double h = k.smoothingLen(), a = -2 * h, s = 4 * h / n;
    double sum = 0;
    Vec<D> r;
    if constexpr (D == 2) {
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                r << Real(a + (i + 0.5) * s), Real(a + (j + 0.5) * s);
                sum += k.w(r);
            }
    } else {
        for (int l = 0; l < n; ++l)
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i) {
                    r << Real(a + (i + 0.5) * s), Real(a + (j + 0.5) * s), Real(a + (l + 0.5) * s);
                    sum += k.w(r);
                }
    }
    return sum * std::pow(s, D);
}

template <int D>
void checkKernel(Real h)
{
    const CubicSpline<D> k(h);
    CHECK_NEAR(integralOfW(k, D == 2 ? 400 : 120), 1.0, 1e-3);
    CHECK_NEAR(k.supportRadius(), 2 * h, 0);

    // Non-negative inside the support, exactly zero on and beyond it.
    for (int i = 0; i <= 1000; ++i) {
        const Real l = 2 * h * i / 1000;
        CHECK(k.f(l) >= 0);
    }
    CHECK(k.f(2 * h) == 0);
    CHECK(k.f(2.0001f * h) == 0);
    CHECK(k.f(10 * h) == 0);
    CHECK(k.derivative_f(2 * h) == 0);
    CHECK(k.derivative_f(3 * h) == 0);

    // dW/dl against a central difference of f; step 1e-3 h, so the truncation
    // error is ~1e-6 of the slope and float rounding of f (1e-7 W / 1e-3 h)
    // dominates: tolerance 1e-3 of the peak slope.
    const double peak = std::fabs(k.derivative_f(Real(2.0 / 3.0) * h));  // |dW/dl| peaks at q = 2/3
    for (int i = 1; i < 200; ++i) {
        const Real l = 2 * h * i / 200;
        const Real e = Real(1e-3) * h;
        const double fd = (double(k.f(l + e)) - double(k.f(l - e))) / (2.0 * e);
        CHECK_NEAR(k.derivative_f(l), fd, 1e-3 * peak);
    }

    // grad W is antisymmetric, zero at r = 0, and points from j to i with W decreasing.
    Vec<D> r = Vec<D>::Zero();
    r[0] = Real(0.37) * h;
    r[1] = Real(-0.81) * h;
    const Vec<D> g = k.grad_w(r), gm = k.grad_w(Vec<D>(-r));
    CHECK((g + gm).norm() <= 1e-6f * g.norm());
    CHECK(g.dot(r) < 0);
    const Vec<D> g0 = k.grad_w(Vec<D>::Zero());
    CHECK(g0.allFinite());
    CHECK(g0.norm() == 0);
    CHECK(k.grad_w(Vec<D>::Zero(), 0).norm() == 0);
}

// sum_j V_j grad W(x - x_j) over a full lattice vanishes by symmetry, and
// sum_j V_j W approximates one (the lattice sum, not exactly one).
template <int D>
void checkLatticeMoments(Real h)
{
    const CubicSpline<D> k(h);
    const double V = std::pow(h, D);
    double w = 0;
    Vec<D> gsum = Vec<D>::Zero();
    const Real x0 = Real(0.3) * h;  // an off-lattice point, so no symmetry hides an error
    for (int l = (D == 3 ? -3 : 0); l <= (D == 3 ? 3 : 0); ++l)
        for (int j = -3; j <= 3; ++j)
            for (int i = -3; i <= 3; ++i) {
                Vec<D> r;
                if constexpr (D == 2)
                    r << x0 - i * h, -j * h;
                else
                    r << x0 - i * h, -j * h, -l * h;
                w += V * k.w(r);
                gsum += Real(V) * k.grad_w(r);
            }
    CHECK_NEAR(w, 1.0, 0.01);        // a lattice at spacing h samples W to ~0.1 %
    CHECK_NEAR(gsum[1], 0.0, 1e-5);  // exact zero by the mirror symmetry in y
    (void)gsum;
}

}  // namespace

TEST("kernel/2d")
{
    checkKernel<2>(0.5f);
    checkKernel<2>(0.013f);
    checkLatticeMoments<2>(0.5f);
}

TEST("kernel/3d")
{
    checkKernel<3>(0.5f);
    checkLatticeMoments<3>(0.5f);
}

TEST("kernel/2d-normalisation-constant")
{
    const Real h = 0.5f;
    CHECK_NEAR(CubicSpline<2>(h).normalisation(), 10.0 / (7.0 * M_PI * h * h), 1e-6);
    CHECK_NEAR(CubicSpline<3>(h).normalisation(), 1.0 / (M_PI * h * h * h), 1e-6);
    CHECK_NEAR(CubicSpline<2>(h).f(0), 10.0 / (7.0 * M_PI * h * h), 1e-6);
}

TEST("kernel/bad-h")
{
    CHECK_THROWS(CubicSpline<2>(0), std::invalid_argument, "h must be positive");
    CHECK_THROWS(CubicSpline<2>(-1), std::invalid_argument, "h must be positive");
    CHECK_THROWS(CubicSpline<2>(NAN), std::invalid_argument, "h must be positive");
}

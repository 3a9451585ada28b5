// Parameters and SphSolver. State arrays reach numpy as views over the
// solver's own memory, owned by the Python solver object (so the memory
// lives as long as any view). The arrays are sized once, in the
// constructor, and never reallocated, so a view never dangles.
#include "bindings.hpp"

#include "sph/solver.hpp"

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <memory>
#include <sstream>
#include <stdexcept>

namespace py = pybind11;

namespace sphpy_bindings {

namespace {

using Array = py::array_t<sph::Real, py::array::c_style>;

template <int D>
const sph::Real* checkedPoints(const Array& a, const char* name, sph::Index& n)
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

template <class T, class = void>
struct ScalarOf {
    using type = T;
};
template <class T>
struct ScalarOf<T, std::void_t<typename T::Scalar>> {
    using type = typename T::Scalar;
};

// An (n, D) float32 view of a vector of Vec<D>, or an (n,) view of scalars.
template <class T>
py::array view(std::vector<T>& v, py::ssize_t cols, py::handle owner, bool writable)
{
    using Scalar = typename ScalarOf<T>::type;
    const auto n = static_cast<py::ssize_t>(v.size());
    std::vector<py::ssize_t> shape{n}, strides{py::ssize_t(sizeof(T))};
    if (cols > 0) {
        shape.push_back(cols);
        strides.push_back(py::ssize_t(sizeof(Scalar)));
    }
    py::array a(py::dtype::of<Scalar>(), shape, strides, reinterpret_cast<Scalar*>(v.data()), owner);
    if (!writable) a.attr("setflags")(py::arg("write") = false);
    return a;
}

// --- bodies -----------------------------------------------------------------

// A pose as a flat list of numbers, the form Python paths return and
// set_body_poses takes:
//   2D: x, y, angle, vx, vy, omega                               (6)
//   3D: x, y, z, R (row by row, 9), vx, vy, vz, wx, wy, wz      (18)
template <int D>
constexpr std::size_t kPoseSize = D == 2 ? 6 : 18;

template <int D>
sph::Pose<D> poseFromFlat(const std::vector<double>& v, const std::string& what)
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

template <int D>
void bindParameters(py::module_& m, const char* name)
{
    using P = sph::Parameters<D>;
    py::class_<P>(m, name, "Physical and numerical parameters (SI units), with the course's defaults.")
        .def(py::init<>())
        .def_readwrite("h", &P::h, "smoothing length = particle spacing [m]; the support is 2h")
        .def_readwrite("rho0", &P::rho0, "rest density [kg/m^D]")
        .def_readwrite("g", &P::g, "gravity [m/s^2]")
        .def_readwrite("gravity_ramp", &P::gravityRamp, "gravity ramped in over this many seconds (0: off)")
        .def_readwrite("nu", &P::nu, "kinematic viscosity of eq. 5 [m^2/s]; 0 removes the viscosity pass")
        .def_readwrite("wall_friction", &P::wallFriction,
                       "viscosity against boundary particles / nu (1 no-slip, 0 free-slip)")
        .def_readwrite(
            "symmetric_viscosity", &P::symmetricViscosity,
            "eq. 5 weighted by m_j (1/rho_i + 1/rho_j) / 2 instead of m_j / rho_j: conserves momentum")
        .def_readwrite("eta", &P::eta, "compressibility: c0 = |g| / eta")
        .def_readwrite("k", &P::k, "EOS stiffness [Pa]; 0 derives it from eta")
        .def_readwrite("gamma", &P::gamma, "Tait exponent")
        .def_readwrite("dt", &P::dt, "time step [s]")
        .def_readwrite("clamp_pressure", &P::clampPressure, "clamp the EOS at p >= 0")
        .def_readwrite("domain_min", &P::domainMin, "lower corner of the domain [m]")
        .def_readwrite("domain_max", &P::domainMax, "upper corner of the domain [m]")
        .def_readwrite("walls", &P::walls, "the course's push-back walls, half a spacing inside the domain")
        .def_readwrite("periodic", &P::periodic, "periodic axes (no push-back walls along them)")
        .def_readwrite("adaptive", &P::adaptive, "choose dt from the stability conditions each step")
        .def_readwrite("cfl", &P::cfl, "lambda of the acoustic condition dt <= lambda h / (c0 + |v|max)")
        .def_readwrite("viscous_factor", &P::viscousFactor,
                       "factor of the viscous condition dt <= f h^2 / nu")
        .def_readwrite("force_factor", &P::forceFactor,
                       "factor of the force condition dt <= f sqrt(h / |a|max)")
        .def_readwrite("dt_min", &P::dtMin, "smallest adaptive dt [s]")
        .def_readwrite("dt_max", &P::dtMax, "largest adaptive dt [s]")
        .def_readwrite("max_density_error", &P::maxDensityError, "health check: largest rho/rho0 - 1")
        .def_readwrite("check_every", &P::checkEvery, "health checks every this many steps (0: off)")
        .def_readwrite("sort_every", &P::sortEvery,
                       "reorder fluid rows by cell every this many steps (0: never)")
        .def_property(
            "solver", [](const P& p) { return std::string(sph::solverName(p.solver)); },
            [](P& p, const std::string& name) {
                if (name == "wcsph")
                    p.solver = sph::Solver::WCSPH;
                else if (name == "dfsph")
                    p.solver = sph::Solver::DFSPH;
                else
                    throw std::invalid_argument("solver = '" + name + "': expected 'wcsph' or 'dfsph'");
            },
            "pressure solver: 'wcsph' (the course's Tait EOS) or 'dfsph' (divergence-free SPH)")
        .def_readwrite("density_tolerance", &P::densityTolerance, "DFSPH: average density error to stop at")
        .def_readwrite("peak_density_tolerance", &P::peakDensityTolerance,
                       "DFSPH: largest density error to stop at")
        .def_readwrite("divergence_tolerance", &P::divergenceTolerance,
                       "DFSPH: average divergence error (D rho/Dt) dt / rho0 to stop at")
        .def_readwrite("max_iterations", &P::maxIterations,
                       "DFSPH: sweeps of the constant-density solve at most")
        .def_readwrite("max_divergence_iterations", &P::maxDivergenceIterations,
                       "DFSPH: sweeps of the divergence solve at most (0: no divergence solve)")
        .def("validate", &P::validate)
        .def("stiffness", &P::stiffness)
        .def("sound_speed", &P::soundSpeed)
        .def("particle_mass", &P::particleMass);
}

template <int D>
void bindSphSolver(py::module_& m, const char* name)
{
    using S = sph::SphSolver<D>;
    py::class_<S> cls(m, name,
                      "The course's WCSPH solver. Fluid particles come first, then boundary particles.");
    cls.def(py::init([](const sph::Parameters<D>& p, const Array& fluid, const Array& boundary,
                        const std::vector<sph::BodySpec<D>>& bodies) {
                sph::Index nf = 0, nb = 0;
                const sph::Real* f = checkedPoints<D>(fluid, "fluid", nf);
                const sph::Real* b = checkedPoints<D>(boundary, "boundary", nb);
                auto s = std::make_unique<S>(p);
                s->setParticles(f, nf, b, nb, bodies);
                return s;
            }),
            py::arg("params"), py::arg("fluid").noconvert(), py::arg("boundary").noconvert(),
            py::arg("bodies") = std::vector<sph::BodySpec<D>>())
        .def("update", &S::update, py::call_guard<py::gil_scoped_release>(), "one time step")
        .def("advance_to", &S::advanceTo, py::arg("until"), py::call_guard<py::gil_scoped_release>(),
             "step until time reaches `until` (adaptive steps land on it exactly)")
        .def("step_toward", &S::stepToward, py::arg("until"), py::call_guard<py::gil_scoped_release>(),
             "one step toward `until`, an adaptive one shortened so as not to pass it")
        .def_property_readonly("dt", &S::dt, "the dt of the last step [s]")
        .def_property_readonly("dt_reason", [](const S& s) { return std::string(s.dtReason()); })
        .def_property_readonly("dt_min_hits", &S::dtMinHits)
        .def("set_time_step", &S::setTimeStep, py::arg("dt"))
        .def("set_adaptive", &S::setAdaptive, py::arg("adaptive"))
        .def("set_clock", &S::setClock, py::arg("time"), py::arg("steps"))
        .def("time_step_limits",
             [](const S& s) {
                 const auto l = s.timeStepLimits();
                 return py::dict(py::arg("acoustic") = l.acoustic, py::arg("viscous") = l.viscous,
                                 py::arg("force") = l.force);
             })
        .def_property_readonly(
            "last_failure",
            [](const S& s) -> py::object {
                const sph::Failure* f = s.lastFailure();
                if (!f) return py::none();
                return py::dict(py::arg("check") = f->check, py::arg("step") = f->step,
                                py::arg("time") = f->time, py::arg("particle") = f->particle,
                                py::arg("values") = f->values, py::arg("dt_allowed") = f->dtAllowed,
                                py::arg("good_step") = f->goodStep, py::arg("good_time") = f->goodTime);
            })
        .def("step", &S::step, py::arg("n") = 1, py::call_guard<py::gil_scoped_release>(), "n time steps")
        // the passes, one at a time, for teaching and testing
        .def("buildNeighbor", &S::buildNeighbor)
        .def("computeDensity", &S::computeDensity)
        .def("computePressure", &S::computePressure)
        .def("applyBodyForce", &S::applyBodyForce)
        .def("applyPressureForce", &S::applyPressureForce)
        .def("applyViscousForce", &S::applyViscousForce)
        .def("integrate", &S::integrate)
        .def("resolveCollision", &S::resolveCollision)
        .def_property_readonly("time", &S::time)
        .def_property_readonly("steps", &S::steps)
        .def_property_readonly("particle_count", &S::particleCount)
        .def_property_readonly("fluid_count", &S::fluidCount)
        .def_property_readonly("boundary_count", &S::boundaryCount)
        .def_property_readonly("mass", &S::mass)
        .def_property_readonly("stiffness", &S::stiffness)
        .def_property_readonly("sound_speed", &S::soundSpeed)
        .def_property_readonly("parameters", &S::parameters)
        .def_property("threads", &S::threads, &S::setThreads)
        .def("resX", &S::resX)
        .def("resY", &S::resY)
        .def_property_readonly(
            "pidx_in_grid",
            [](const S& s) {
                std::vector<std::vector<sph::Index>> cells(s.pidxInGrid().size());
                for (std::size_t c = 0; c < cells.size(); ++c) {
                    const auto run = s.pidxInGrid()[sph::Index(c)];
                    cells[c].assign(run.begin(), run.end());
                }
                return cells;
            },
            "fluid rows per cell, as of the last buildNeighbor (a copy)")
        .def_property_readonly(
            "ids",
            [](py::object self) {
                return view(const_cast<std::vector<sph::Index>&>(self.cast<S&>().ids()), 0, self, false);
            },
            "the particle each row holds (rows are reordered by cell every sort_every steps)")
        .def("set_ids", &S::setIds, py::arg("ids"))
        .def_property_readonly("pass_names", &S::passNames)
        .def_property_readonly("pass_seconds", &S::passSeconds)
        .def_property_readonly(
            "positions", [](py::object self) { return view(self.cast<S&>().positions(), D, self, true); })
        .def_property_readonly(
            "velocities", [](py::object self) { return view(self.cast<S&>().velocities(), D, self, true); })
        .def_property_readonly("accelerations",
                               [](py::object self) {
                                   return view(
                                       const_cast<std::vector<sph::Vec<D>>&>(self.cast<S&>().accelerations()),
                                       D, self, false);
                               })
        .def_property_readonly(
            "densities",
            [](py::object self) {
                return view(const_cast<std::vector<sph::Real>&>(self.cast<S&>().densities()), 0, self, false);
            })
        .def_property_readonly(
            "pressures",
            [](py::object self) {
                return view(const_cast<std::vector<sph::Real>&>(self.cast<S&>().pressures()), 0, self, false);
            })
        .def_property_readonly("kinds",
                               [](py::object self) {
                                   // 0 = fluid, 1 = boundary (sph::Kind, one byte per particle)
                                   auto& k = const_cast<std::vector<sph::Kind>&>(self.cast<S&>().kinds());
                                   py::array a(py::dtype::of<std::uint8_t>(), {py::ssize_t(k.size())},
                                               {py::ssize_t(1)}, reinterpret_cast<std::uint8_t*>(k.data()),
                                               self);
                                   a.attr("setflags")(py::arg("write") = false);
                                   return a;
                               })
        .def_property_readonly("boundary_volumes",
                               [](py::object self) {
                                   return view(
                                       const_cast<std::vector<sph::Real>&>(self.cast<S&>().boundaryVolumes()),
                                       0, self, false);
                               })
        .def_property_readonly("wall_count", &S::wallCount,
                               "boundary particles of the walls (before the bodies')")
        .def_property_readonly("body_count", &S::bodyCount)
        // The bodies are made once, with the particles: a reference stays valid as long as the solver.
        .def("body", &S::body, py::arg("k"), py::return_value_policy::reference_internal)
        .def_property_readonly(
            "body_particle_forces",
            [](py::object self) {
                return view(const_cast<std::vector<sph::Vec<D>>&>(self.cast<S&>().bodyParticleForces()), D,
                            self, false);
            },
            "the fluid's force on each body particle [N], from body 0's first particle on")
        .def(
            "set_body_poses",
            [](S& s, const std::vector<std::vector<double>>& poses) {
                std::vector<sph::Pose<D>> p;
                for (std::size_t k = 0; k < poses.size(); ++k)
                    p.push_back(poseFromFlat<D>(poses[k], "poses[" + std::to_string(k) + "]"));
                s.setBodyPoses(p);
            },
            py::arg("poses"), "every body's pose as a flat list (static bodies keep theirs)")
        .def_property_readonly(
            "solver_stats",
            [](const S& s) {
                const sph::SolverStats& t = s.solverStats();
                return py::dict(py::arg("pressure_iterations") = t.pressureIterations,
                                py::arg("divergence_iterations") = t.divergenceIterations,
                                py::arg("density_error") = t.densityError,
                                py::arg("peak_density_error") = t.peakDensityError,
                                py::arg("divergence_error") = t.divergenceError,
                                py::arg("converged") = t.converged, py::arg("steps") = t.steps,
                                py::arg("pressure_iterations_total") = t.pressureIterationsTotal,
                                py::arg("divergence_iterations_total") = t.divergenceIterationsTotal,
                                py::arg("unconverged_steps") = t.unconvergedSteps);
            },
            "DFSPH: the last step's sweeps and errors, and totals since the particles were set")
        .def_property(
            "warm_start", [](const S& s) { return s.warmStart(); },
            [](S& s, const std::vector<sph::Real>& k) { s.setWarmStart(k); },
            "DFSPH: the last step's kappa per fluid row (a copy), the next step's warm start")
        .def("computeAlpha", &S::computeAlpha)
        .def("divergenceSolve", &S::divergenceSolve)
        .def("pressureSolve", &S::pressureSolve)
        .def("computeBodyForces", &S::computeBodyForces)
        .def("integrateBodies", &S::integrateBodies)
        .def("moveBodies", &S::moveBodies);
    if constexpr (D == 2) {
        cls.def("idx1d", [](const S& s, int i, int j) { return s.idx1d(i, j); }, py::arg("i"), py::arg("j"));
    } else {
        cls.def("resZ", [](const S& s) { return s.resZ(); });
        cls.def(
            "idx1d", [](const S& s, int i, int j, int k) { return s.idx1d(i, j, k); }, py::arg("i"),
            py::arg("j"), py::arg("k"));
    }
}

}  // namespace

void bindSolver(py::module_& m)
{
    py::register_exception<sph::SimulationUnstable>(m, "SimulationUnstable", PyExc_RuntimeError);
    bindParameters<2>(m, "Parameters2");
    bindBodies<2>(m, "BodySpec2", "Body2");
    bindSphSolver<2>(m, "SphSolver2");
    bindParameters<3>(m, "Parameters3");
    bindBodies<3>(m, "BodySpec3", "Body3");
    bindSphSolver<3>(m, "SphSolver3");
}

}  // namespace sphpy_bindings

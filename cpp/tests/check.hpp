// A small test harness for the core, so that the C++ tests need nothing
// beyond the compiler: TEST(name) registers a case, CHECK* record failures
// with file and line, and main() runs the cases whose name starts with the
// first argument (all cases without one), ending in "N passed, N failed".
#pragma once

#include <cmath>
#include <functional>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace check {

struct Case {
    std::string name;
    std::function<void()> body;
};

inline std::vector<Case>& registry()
{
    static std::vector<Case> cases;  // test registry only: the core holds no global state
    return cases;
}

inline int& failures()
{
    static int n = 0;
    return n;
}

struct Register {
    Register(const char* name, std::function<void()> body) { registry().push_back({name, std::move(body)}); }
};

inline void fail(const char* file, int line, const std::string& what)
{
    ++failures();
    std::cerr << file << ":" << line << ": FAILED: " << what << "\n";
}

}  // namespace check

#define CHECK_CONCAT2(a, b) a##b
#define CHECK_CONCAT(a, b) CHECK_CONCAT2(a, b)
#define TEST(name)                                                                                     \
    static void CHECK_CONCAT(test_fn_, __LINE__)();                                                    \
    static check::Register CHECK_CONCAT(test_reg_, __LINE__)(name, &CHECK_CONCAT(test_fn_, __LINE__)); \
    static void CHECK_CONCAT(test_fn_, __LINE__)()

#define CHECK(cond)                                          \
    do {                                                     \
        if (!(cond)) check::fail(__FILE__, __LINE__, #cond); \
    } while (0)

// |a - b| <= tol, with both values printed on failure.
#define CHECK_NEAR(a, b, tol)                                                             \
    do {                                                                                  \
        const double check_a = (a), check_b = (b), check_t = (tol);                       \
        if (!(std::fabs(check_a - check_b) <= check_t)) {                                 \
            std::ostringstream check_s;                                                   \
            check_s.precision(10);                                                        \
            check_s << #a << " = " << check_a << ", " << #b << " = " << check_b           \
                    << ", |diff| = " << std::fabs(check_a - check_b) << " > " << check_t; \
            check::fail(__FILE__, __LINE__, check_s.str());                               \
        }                                                                                 \
    } while (0)

// The statement throws an exception of the given type whose message contains `needle`.
#define CHECK_THROWS(stmt, type, needle)                                                       \
    do {                                                                                       \
        bool check_thrown = false;                                                             \
        try {                                                                                  \
            stmt;                                                                              \
        } catch (const type& e) {                                                              \
            check_thrown = true;                                                               \
            if (std::string(e.what()).find(needle) == std::string::npos)                       \
                check::fail(__FILE__, __LINE__,                                                \
                            std::string("message '") + e.what() + "' lacks '" + needle + "'"); \
        } catch (...) {                                                                        \
            check_thrown = true;                                                               \
            check::fail(__FILE__, __LINE__, #stmt " threw another exception type");            \
        }                                                                                      \
        if (!check_thrown) check::fail(__FILE__, __LINE__, #stmt " did not throw " #type);     \
    } while (0)

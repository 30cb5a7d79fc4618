// Checks in two tiers (STYLE.md lesson 6).
//  - MARGINAL_ASSERT(cond): internal invariant, compiled out in release builds.
//  - MARGINAL_CHECK(cond, msg...): always on; for user input and run-time invariants.
//    Throws marginal::Error with a message a user understands (what was expected).
#pragma once

#include <cassert>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace marginal {

/// Every user-facing failure (bad input, impossible parameter, non-convergence).
/// The command line prints what() on one line and exits non-zero.
class Error : public std::runtime_error {
public:
    explicit Error(const std::string& what) : std::runtime_error(what) {}
};

/// A minimization that did not reach its tolerance: carries the diagnostics.
class ConvergenceError : public Error {
public:
    explicit ConvergenceError(const std::string& what) : Error(what) {}
};

}  // namespace marginal

#define MARGINAL_ASSERT(cond) assert(cond)
#define MARGINAL_CHECK(cond, ...)                                          \
    do {                                                                   \
        if (!(cond)) throw ::marginal::Error(fmt::format(__VA_ARGS__));    \
    } while (0)

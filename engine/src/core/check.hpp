// Invariant checks, after pbrt's CHECK and DCHECK: a broken invariant is a bug, so it stops the
// program loudly, printing the expression, both values and where it failed, rather than letting a
// wrong pixel or a wild write go on. TILECAST_CHECK* always run (use them off the per-sample path:
// per tile-level, per frame); TILECAST_DCHECK* run in debug builds and when TILECAST_DCHECKS is
// defined (the sanitizer build), and cost nothing otherwise, so they may sit in the hot loop.
#pragma once

#include <sstream>
#include <string>

namespace tilecast::detail {

// Prints "file:line: check failed: expression" (and the values, if any) to stderr, then aborts.
[[noreturn]] void checkFailed(const char* file, int line, const char* expression, const std::string& values);

// "a vs b", each printed as a stream prints it.
template <class A, class B> std::string checkValues(const A& a, const B& b) {
  std::ostringstream s;
  s << a << " vs " << b;
  return s.str();
}

}  // namespace tilecast::detail

#define TILECAST_CHECK(condition) \
  ((condition) ? (void)0 : ::tilecast::detail::checkFailed(__FILE__, __LINE__, #condition, std::string()))

#define TILECAST_CHECK_OP(a, op, b)                                                              \
  do {                                                                                           \
    const auto& tilecastCheckA_ = (a);                                                           \
    const auto& tilecastCheckB_ = (b);                                                           \
    if (!(tilecastCheckA_ op tilecastCheckB_))                                                   \
      ::tilecast::detail::checkFailed(__FILE__, __LINE__, #a " " #op " " #b,                     \
                                      ::tilecast::detail::checkValues(tilecastCheckA_, tilecastCheckB_)); \
  } while (false)

#define TILECAST_CHECK_EQ(a, b) TILECAST_CHECK_OP(a, ==, b)
#define TILECAST_CHECK_NE(a, b) TILECAST_CHECK_OP(a, !=, b)
#define TILECAST_CHECK_LT(a, b) TILECAST_CHECK_OP(a, <, b)
#define TILECAST_CHECK_LE(a, b) TILECAST_CHECK_OP(a, <=, b)
#define TILECAST_CHECK_GT(a, b) TILECAST_CHECK_OP(a, >, b)
#define TILECAST_CHECK_GE(a, b) TILECAST_CHECK_OP(a, >=, b)

#if !defined(NDEBUG) || defined(TILECAST_DCHECKS)
#define TILECAST_DCHECK(condition) TILECAST_CHECK(condition)
#define TILECAST_DCHECK_OP(a, op, b) TILECAST_CHECK_OP(a, op, b)
#else
// Not evaluated, but still compiled, so a DCHECK cannot rot into something that does not build.
#define TILECAST_DCHECK(condition) \
  do {                             \
    if (false) (void)(condition);  \
  } while (false)
#define TILECAST_DCHECK_OP(a, op, b)   \
  do {                                 \
    if (false) (void)((a) op (b));     \
  } while (false)
#endif

#define TILECAST_DCHECK_EQ(a, b) TILECAST_DCHECK_OP(a, ==, b)
#define TILECAST_DCHECK_NE(a, b) TILECAST_DCHECK_OP(a, !=, b)
#define TILECAST_DCHECK_LT(a, b) TILECAST_DCHECK_OP(a, <, b)
#define TILECAST_DCHECK_LE(a, b) TILECAST_DCHECK_OP(a, <=, b)
#define TILECAST_DCHECK_GT(a, b) TILECAST_DCHECK_OP(a, >, b)
#define TILECAST_DCHECK_GE(a, b) TILECAST_DCHECK_OP(a, >=, b)

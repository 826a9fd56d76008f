#include "core/check.hpp"

#include <cstdio>
#include <cstdlib>

namespace tilecast::detail {

void checkFailed(const char* file, int line, const char* expression, const std::string& values) {
  if (values.empty()) std::fprintf(stderr, "%s:%d: check failed: %s\n", file, line, expression);
  else std::fprintf(stderr, "%s:%d: check failed: %s (%s)\n", file, line, expression, values.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace tilecast::detail

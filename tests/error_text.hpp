// The message a call throws, for tests that check what an error says.
#pragma once

#include <exception>
#include <functional>
#include <string>

namespace tilecast::test {

// What f throws (std::exception::what()), or "(no error)" when it returns.
inline std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace tilecast::test

// What every benchmark prints about where it ran and which data it read, and the statistics they share.
#pragma once

#include <algorithm>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace tilecast::bench {

// The shared data folder: TILECAST_DATA, or the one beside the repository.
inline std::filesystem::path dataFolder() {
  const char* env = std::getenv("TILECAST_DATA");
  return std::filesystem::path(env && *env ? env : TILECAST_SHARED_DATA).lexically_normal();
}

inline std::string cpuModel() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line)) {
    // x86 says "model name"; some ARM kernels only say "Hardware".
    if (line.rfind("model name", 0) == 0 || line.rfind("Hardware", 0) == 0) {
      auto colon = line.find(':');
      if (colon != std::string::npos) {
        auto first = line.find_first_not_of(" \t", colon + 1);
        if (first != std::string::npos) return line.substr(first);
      }
    }
  }
  return "unknown";
}

// The first line of /proc/loadavg: a busy machine is visible in the output.
inline std::string loadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string line;
  std::getline(in, line);
  return line;
}

inline std::string utcNow() {
  std::time_t now = std::time(nullptr);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&now));
  return text;
}

// The median (the mean of the middle two for an even count); `ifEmpty` for no values.
inline double median(std::vector<double> v, double ifEmpty = 0) {
  if (v.empty()) return ifEmpty;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace tilecast::bench

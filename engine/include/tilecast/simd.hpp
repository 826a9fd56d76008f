/// @file
/// The instruction set the ray caster's sample loop uses. One build carries several (Google
/// Highway's run-time dispatch); by default the best the CPU supports is used. Every target gives
/// the same image bit for bit: the vector code performs the scalar code's operations in its order.
#pragma once

#include <string>
#include <vector>

namespace tilecast {

/// The targets this build can run on this CPU, best first, then "scalar" (no vector code),
/// e.g. {"avx3", "avx2", "sse4", "ssse3", "scalar"} (Highway's names, lower case). "avx3" is
/// AVX-512.
std::vector<std::string> simdTargets();

/// The target frames started from now on use.
std::string simdTarget();

/// Chooses the target by name: one of simdTargets(), "avx512" (= "avx3") or "best". Applies to
/// frames started afterwards; call it between frames. Throws std::invalid_argument for a target
/// this build or CPU does not have, naming the ones it has. The environment variable TILECAST_SIMD
/// sets the initial choice the same way (one the CPU lacks is reported on stderr and the best
/// target used instead).
void setSimdTarget(const std::string& name);

}  // namespace tilecast

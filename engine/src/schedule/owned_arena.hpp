// A task arena of a given size that the engine creates for itself.
#pragma once

#include <cstddef>
#include <optional>

#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/task_arena.h>

namespace tilecast::detail {

// threads = 0: all hardware threads. More threads than cores is allowed (thread-count sweeps need
// it): TBB caps its workers at the core count unless told otherwise, so the cap is lifted while
// the arena lives.
struct OwnedArena {
  explicit OwnedArena(int threads)
      : concurrency(threads > 0 ? threads : tbb::info::default_concurrency()),
        allowMore(concurrency > tbb::info::default_concurrency()
                      ? std::optional<tbb::global_control>(std::in_place, tbb::global_control::max_allowed_parallelism,
                                                           std::size_t(concurrency))
                      : std::nullopt),
        arena(concurrency) {}

  int concurrency;
  std::optional<tbb::global_control> allowMore;
  tbb::task_arena arena;
};

}  // namespace tilecast::detail

// Internals of the scheduling simulator shared by its policies.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <queue>
#include <vector>

#include "tilecast/schedule_sim.hpp"

namespace tilecast::sim {

inline constexpr double kUsPerMs = 1000.0;

struct Item {
  int tile = 0, level = 0;
};

// Collects one simulation's completed tile-levels and charged overheads, then builds the result.
class Run {
 public:
  Run(const SimWorkload& work, bool keepSchedule) : m_work(work), m_keepSchedule(keepSchedule) {
    m_done.reserve(std::size_t(work.tasks()));
  }
  std::size_t index(Item item) const { return std::size_t(item.tile) * std::size_t(m_work.levels) + std::size_t(item.level); }
  double costUs(Item item) const { return m_work.costMs[index(item)] * kUsPerMs; }
  void overhead(double us) { m_overheadUs += us; }
  void stealAttempt(bool succeeded) {
    ++m_stealAttempts;
    if (succeeded) ++m_steals;
  }
  void done(Item item, int processor, double startUs, double endUs);
  SimResult finish(Scheduler policy, int processors);

 private:
  struct Done {
    Item item;
    int processor;
    double startUs, endUs;
  };
  const SimWorkload& m_work;
  bool m_keepSchedule;
  std::vector<Done> m_done;
  double m_overheadUs = 0;
  std::int64_t m_steals = 0, m_stealAttempts = 0;
};

// What happens to a processor at a time. Events at equal times run in the order they were posted,
// which keeps the simulation deterministic.
struct Event {
  enum class Kind { TaskDone, StealDone, StealFailed };
  double timeUs = 0;
  std::uint64_t order = 0;
  int processor = 0;
  Kind kind = Kind::TaskDone;
  Item item;
  double startUs = 0;  // TaskDone: when the task started
};

class EventQueue {
 public:
  void post(double timeUs, int processor, Event::Kind kind, Item item = {}, double startUs = 0) {
    m_events.push({timeUs, m_next++, processor, kind, item, startUs});
  }
  bool empty() const { return m_events.empty(); }
  Event pop() {
    Event e = m_events.top();
    m_events.pop();
    return e;
  }

 private:
  struct Later {
    bool operator()(const Event& a, const Event& b) const {
      return a.timeUs != b.timeUs ? a.timeUs > b.timeUs : a.order > b.order;
    }
  };
  std::priority_queue<Event, std::vector<Event>, Later> m_events;
  std::uint64_t m_next = 0;
};

SimResult simulateLevels(const SimWorkload& work, int processors, const SimOptions& options);
SimResult simulateQueues(const SimWorkload& work, int processors, const SimOptions& options);
SimResult simulateFlowGraph(const SimWorkload& work, int processors, const SimOptions& options);
// One policy, with speedup and efficiency left at their defaults.
SimResult simulateRaw(const SimWorkload& work, Scheduler policy, int processors, const SimOptions& options);

}  // namespace tilecast::sim

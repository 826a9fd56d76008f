// The event-driven policies of the scheduling simulator: Queues (Hancock & Hubbold) and FlowGraph
// (per-processor ready heaps). A processor is either running a task, making a steal attempt, or
// waiting; a waiting processor is woken whenever there may be work for it again.
#include <algorithm>
#include <deque>
#include <optional>
#include <stdexcept>

#include "analysis/schedule_sim_run.hpp"
#include "schedule/ready_heaps.hpp"

namespace tilecast::sim {

namespace {

// The shared skeleton: the event loop, the task count, waking of waiting processors.
// Policy supplies dispatch(p, now), taskDone(p, item, now), stealDone(p, now) and stealable().
template <class Policy> void runEvents(Policy& policy, EventQueue& events, int processors, std::int64_t tasks) {
  std::vector<char> waiting(std::size_t(processors), 0);
  policy.remaining = tasks;
  policy.waiting = &waiting;
  for (int p = 0; p < processors; ++p) policy.dispatch(p, 0.0);
  while (!events.empty()) {
    Event e = events.pop();
    switch (e.kind) {
      case Event::Kind::TaskDone: policy.taskDone(e.processor, e.item, e.startUs, e.timeUs); break;
      case Event::Kind::StealDone: policy.stealDone(e.processor, e.timeUs); break;
      case Event::Kind::StealFailed: policy.dispatch(e.processor, e.timeUs); break;
    }
    if (policy.remaining > 0 && policy.stealable()) {
      for (int p = 0; p < processors; ++p) {
        if (!waiting[std::size_t(p)]) continue;
        waiting[std::size_t(p)] = 0;
        policy.dispatch(p, e.timeUs);
      }
    }
  }
  if (policy.remaining != 0) throw std::logic_error("simulator: the event loop stopped with tile-levels left");
}

struct QueuesPolicy {
  const SimWorkload& work;
  const CostModel& cost;
  Run& run;
  EventQueue& events;
  int queueCount;
  std::vector<std::deque<Item>> queues, inTransit;
  std::int64_t remaining = 0;
  std::vector<char>* waiting = nullptr;

  bool stealable() const {
    return std::any_of(queues.begin(), queues.end(), [](const std::deque<Item>& q) { return !q.empty(); });
  }
  void startTask(int p, double nowUs) {
    Item item = queues[std::size_t(p)].front();
    queues[std::size_t(p)].pop_front();
    run.overhead(cost.queuePopUs);
    const double startUs = nowUs + cost.queuePopUs;
    events.post(startUs + run.costUs(item), p, Event::Kind::TaskDone, item, startUs);
  }
  void dispatch(int p, double nowUs) {
    if (remaining == 0) return;
    if (!queues[std::size_t(p)].empty()) return startTask(p, nowUs);
    if (!stealable()) {
      (*waiting)[std::size_t(p)] = 1;
      return;
    }
    // Take ceil(n/N) tiles from the front of the fullest queue (ties: the lowest index), as runQueues.
    int victim = -1;
    std::size_t most = 0;
    for (int q = 0; q < queueCount; ++q) {
      if (q != p && queues[std::size_t(q)].size() > most) {
        most = queues[std::size_t(q)].size();
        victim = q;
      }
    }
    run.overhead(cost.stealUs);
    run.stealAttempt(true);
    auto& from = queues[std::size_t(victim)];
    const std::size_t n = (most + std::size_t(queueCount) - 1) / std::size_t(queueCount);
    for (std::size_t i = 0; i < n; ++i) {
      inTransit[std::size_t(p)].push_back(from.front());
      from.pop_front();
    }
    events.post(nowUs + cost.stealUs, p, Event::Kind::StealDone);
  }
  void stealDone(int p, double nowUs) {
    auto& own = queues[std::size_t(p)];
    own.insert(own.end(), inTransit[std::size_t(p)].begin(), inTransit[std::size_t(p)].end());
    inTransit[std::size_t(p)].clear();
    dispatch(p, nowUs);
  }
  void taskDone(int p, Item item, double startUs, double nowUs) {
    run.done(item, p, startUs, nowUs);
    --remaining;
    // One level of the front tile, then the tile goes to the back: round-robin over levels.
    if (item.level + 1 < work.tileLevels[std::size_t(item.tile)])
      queues[std::size_t(p)].push_back({item.tile, item.level + 1});
    dispatch(p, nowUs);
  }
};

// runFlowGraph: the same ReadyHeaps, one per processor. A processor takes the best item of its
// own heap (flowGraphTaskUs of its own time: nothing is shared, so nothing is serialised); an idle
// one takes the most urgent top of any other heap (stealUs) and runs it. A tile's next level goes
// into the heap of the processor that finished the level, ranked by that level's sample count
// (by its measured cost in nanoseconds where the workload has no sample counts).
struct FlowGraphPolicy {
  const SimWorkload& work;
  const CostModel& cost;
  Run& run;
  EventQueue& events;
  detail::ReadyHeaps heaps;
  std::int64_t remaining = 0;
  std::vector<char>* waiting = nullptr;

  bool stealable() { return heaps.anyReady(); }
  void start(int p, Item item, double atUs) {
    events.post(atUs + run.costUs(item), p, Event::Kind::TaskDone, item, atUs);
  }
  void dispatch(int p, double nowUs) {
    if (remaining == 0) return;
    if (std::optional<detail::ReadyItem> own = heaps.popOwn(p)) {
      run.overhead(cost.flowGraphTaskUs);
      return start(p, {own->tile, own->level}, nowUs + cost.flowGraphTaskUs);
    }
    std::optional<detail::ReadyItem> stolen = heaps.steal(p);
    if (!stolen) {
      (*waiting)[std::size_t(p)] = 1;
      return;
    }
    run.overhead(cost.stealUs);
    run.stealAttempt(true);
    start(p, {stolen->tile, stolen->level}, nowUs + cost.stealUs);
  }
  void stealDone(int p, double nowUs) { dispatch(p, nowUs); }
  void taskDone(int p, Item item, double startUs, double nowUs) {
    run.done(item, p, startUs, nowUs);
    --remaining;
    if (item.level + 1 < work.tileLevels[std::size_t(item.tile)]) {
      const std::size_t i = run.index(item);
      const auto samples = work.samples.empty() ? std::uint64_t(work.costMs[i] * 1e6) : work.samples[i];
      heaps.push(p, {item.tile, item.level + 1, detail::costClassOf(samples)});
    }
    dispatch(p, nowUs);
  }
};

}  // namespace

SimResult simulateQueues(const SimWorkload& work, int processors, const SimOptions& options) {
  Run run(work, options.keepSchedule);
  EventQueue events;
  // As runQueues: never more queues than tiles; the extra processors have nothing to do.
  const int queueCount = std::max(1, std::min(processors, work.tiles()));
  QueuesPolicy policy{work, options.cost, run, events, queueCount,
                      std::vector<std::deque<Item>>(std::size_t(queueCount)),
                      std::vector<std::deque<Item>>(std::size_t(queueCount))};
  // Dealt round-robin, so neighbouring (similarly expensive) tiles go to different processors.
  for (int t = 0; t < work.tiles(); ++t) policy.queues[std::size_t(t % queueCount)].push_back({t, 0});
  runEvents(policy, events, queueCount, work.tasks());
  return run.finish(Scheduler::Queues, processors);
}

SimResult simulateFlowGraph(const SimWorkload& work, int processors, const SimOptions& options) {
  Run run(work, options.keepSchedule);
  EventQueue events;
  FlowGraphPolicy policy{work, options.cost, run, events, detail::ReadyHeaps(processors)};
  // Dealt round-robin, as runFlowGraph deals them.
  for (int t = 0; t < work.tiles(); ++t) policy.heaps.push(t % processors, {t, 0, 0});
  runEvents(policy, events, processors, work.tasks());
  return run.finish(Scheduler::FlowGraph, processors);
}

}  // namespace tilecast::sim

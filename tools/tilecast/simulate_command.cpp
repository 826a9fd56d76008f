// `tilecast simulate`: how a measured frame would scale, per scheduler, on more processors than the
// machine has. Reads a trace written by `tilecast render --trace`.
#include "simulate_command.hpp"

#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "cli_common.hpp"
#include "tilecast/schedule_sim.hpp"
#include "tilecast/trace.hpp"

namespace tilecast::cli {

namespace {

struct SimulateOptions {
  std::vector<std::string> traces;
  std::vector<int> procs{kSweepProcessors.begin(), kSweepProcessors.end()};
  std::string csv;
  bool noOverhead = false;
};

const char* policyTitle(Scheduler s) {
  switch (s) {
    case Scheduler::Levels: return "levels: a shared tile counter per level, barrier between levels";
    case Scheduler::Queues: return "queues (Hancock & Hubbold): per-processor tile queues, round-robin over levels, steal 1/N";
    case Scheduler::FlowGraph: return "flowgraph: per-processor ready heaps, coarsest level then most expensive first, steal the most urgent";
  }
  return "?";
}

void printCostModel(const CostModel& c) {
  std::printf("cost model (microseconds of one processor's time):\n");
  std::printf("  flowgraph task %.2f | queue pop %.2f | counter take %.2f | steal attempt %.2f | "
              "barrier %.2f x ceil(log2 P)\n",
              c.flowGraphTaskUs, c.queuePopUs, c.counterTakeUs, c.stealUs, c.barrierUsPerRound);
  std::printf("  tile-level costs are the measured ones whatever P is: memory bandwidth, caches and SMT are\n"
              "  not modelled, so these speed-ups are upper bounds.\n");
}

void printTable(Scheduler policy, const std::vector<SimResult>& rows) {
  std::printf("\n%s\n", policyTitle(policy));
  std::printf("%5s %12s %9s %7s %12s %10s %10s %12s %8s\n", "P", "makespan ms", "speed-up", "eff %", "level-0 ms",
              "t(25%) ms", "t(30%) ms", "overhead ms", "steals");
  for (const SimResult& r : rows) {
    if (r.policy != policy) continue;
    std::printf("%5d %12.3f %9.2f %7.1f %12.3f %10.3f %10.3f %12.3f %8lld\n", r.processors, r.makespanMs, r.speedup,
                100 * r.efficiency, r.level0DoneMs, r.timeToFractionMs(0.25), r.timeToFractionMs(0.30), r.overheadMs,
                static_cast<long long>(r.steals));
  }
}

void writeCsv(const std::string& file, const std::vector<SimResult>& rows) {
  std::ofstream out(file);
  if (!out) throw std::runtime_error("cannot create '" + file + "'");
  out << "policy,processors,makespan_ms,speedup,efficiency,level0_done_ms,t25_ms,t30_ms,overhead_ms,steals,"
         "steal_attempts\n";
  char line[256];
  for (const SimResult& r : rows) {
    std::snprintf(line, sizeof line, "%s,%d,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%lld,%lld\n", toString(r.policy),
                  r.processors, r.makespanMs, r.speedup, r.efficiency, r.level0DoneMs, r.timeToFractionMs(0.25),
                  r.timeToFractionMs(0.30), r.overheadMs, static_cast<long long>(r.steals),
                  static_cast<long long>(r.stealAttempts));
    out << line;
  }
  out.close();
  if (!out) throw std::runtime_error("cannot write '" + file + "'");
}

void run(const SimulateOptions& o) {
  for (int p : o.procs)
    if (p < 1 || p > 4096) throw UsageError("--procs: processor counts must be in 1..4096, got " + std::to_string(p));
  std::vector<SimWorkload> runs;
  FrameStats frame;
  for (const std::string& trace : o.traces) {
    frame = readChromeTraceFrame(trace);
    try {
      runs.push_back(SimWorkload::fromTrace(frame.trace));
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(trace + ": " + e.what());
    }
  }
  SimWorkload work;
  try {
    work = SimWorkload::medianOf(runs);
  } catch (const std::invalid_argument& e) {
    std::string names;
    for (const std::string& trace : o.traces) names += (names.empty() ? "" : ", ") + trace;
    throw std::runtime_error(names + ": " + e.what());
  }
  SimOptions options;
  if (o.noOverhead) options.cost = CostModel::zero();

  for (const std::string& trace : o.traces) std::printf("trace: %s\n", trace.c_str());
  if (o.traces.size() > 1)
    std::printf("each tile-level costs the median of its %zu measurements; the last trace's frame:\n", o.traces.size());
  std::printf("frame: %d x %d tiles, %d levels, %d tile-levels; measured %.3f ms on %d threads "
              "(level 0 done at %.3f ms)\n",
              work.tilesX, work.tilesY, work.levels, work.tasks(), frame.totalMs, frame.threads, frame.level0Ms);
  std::printf("work: %.3f ms of tile-levels in all, longest tile %.3f ms (no schedule beats that)\n",
              work.totalCostMs(), work.criticalPathMs());
  printCostModel(options.cost);

  std::vector<SimResult> rows = sweepSchedules(work, o.procs, options);
  for (Scheduler policy : kSimPolicies) printTable(policy, rows);
  if (!o.csv.empty()) {
    writeCsv(o.csv, rows);
    std::printf("\nwrote %s\n", o.csv.c_str());
  }
}

}  // namespace

void addSimulateCommand(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "simulate", "Replay a frame trace on P virtual processors under each scheduler (speed-up, response time)");
  cmd->add_option("TRACE", o->traces,
                  "Chrome trace JSON written by `tilecast render --trace`; several traces of the same frame: "
                  "each tile-level costs the median of its measurements")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--procs", o->procs, "Processor counts, comma-separated")->delimiter(',')->capture_default_str();
  cmd->add_option("--csv", o->csv, "Also write every row to this CSV file");
  cmd->add_flag("--no-overhead", o->noOverhead, "Scheduling costs nothing (the ideal of each policy)");
  cmd->callback([o] { run(*o); });
}

}  // namespace tilecast::cli

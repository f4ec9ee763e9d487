// Hiccup detector: how long does this machine itself hold a CPU away from a process that wants
// it? One thread per CPU, pinned to it, either spins on the monotonic clock (`--mode spin`: any
// jump between two reads is time the thread lost) or sleeps 1 ms at a time under SCHED_FIFO
// (`--mode sleep`, the default beside another program: real-time priority preempts every normal
// thread, so a late wake-up is time that no process could have run on that CPU). Used to tell
// the viewer's own slow frames from the virtual machine's pauses (docs/performance.md, "Viewer").
//
//   bench_hiccup [--seconds S] [--mode spin|sleep] [--threshold-ms T] [--log FILE]
//
// Prints, per CPU, the gaps over T ms (count, total, worst) and the hypervisor's steal time over
// the run (/proc/stat), then the gaps that every CPU saw at once (the whole machine paused).
// --log writes every gap as CSV "cpu,end_s,gap_ms" (end_s on CLOCK_MONOTONIC, the clock of
// std::chrono::steady_clock, so it lines up with the viewer's --frame-log).
#include <sched.h>
#include <unistd.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/util/check.h"
#include "core/util/file.h"

namespace {

double MonotonicSeconds() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) * 1e-9;
}

// One gap: [end_s − gap_ms, end_s] on `cpu` had no time for the thread.
struct Gap {
  int cpu = 0;
  double end_s = 0.0;
  double gap_ms = 0.0;
};

// Steal time of each CPU since boot, ms (/proc/stat "cpuN" field 8, in USER_HZ ticks).
std::vector<double> StealMs(int cpus) {
  std::vector<double> steal(static_cast<size_t>(cpus), 0.0);
  std::ifstream in("/proc/stat");
  std::string line;
  const double tick_ms = 1000.0 / static_cast<double>(sysconf(_SC_CLK_TCK));
  while (std::getline(in, line)) {
    int cpu = -1;
    if (std::sscanf(line.c_str(), "cpu%d", &cpu) != 1 || cpu < 0 || cpu >= cpus) continue;
    std::istringstream fields(line.substr(line.find(' ')));
    unsigned long long v[8] = {};
    for (auto& x : v) fields >> x;
    steal[static_cast<size_t>(cpu)] = static_cast<double>(v[7]) * tick_ms;
  }
  return steal;
}

struct Options {
  double seconds = 60.0;
  bool spin = false;
  double threshold_ms = 5.0;
  std::string log;
};

bool ParseArgs(int argc, char** argv, Options* o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    if (a == "--seconds" && v) {
      o->seconds = std::atof(v), ++i;
    } else if (a == "--mode" && v) {
      o->spin = std::strcmp(v, "spin") == 0, ++i;
      if (!o->spin && std::strcmp(v, "sleep") != 0) return false;
    } else if (a == "--threshold-ms" && v) {
      o->threshold_ms = std::atof(v), ++i;
    } else if (a == "--log" && v) {
      o->log = v, ++i;
    } else {
      return false;
    }
  }
  return o->seconds > 0 && o->threshold_ms > 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (!ParseArgs(argc, argv, &o)) {
    std::fprintf(stderr,
                 "usage: bench_hiccup [--seconds S > 0] [--mode spin|sleep] [--threshold-ms T > 0] "
                 "[--log FILE]\n");
    return 2;
  }
  const int cpus = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::vector<Gap>> gaps(static_cast<size_t>(cpus));
  std::vector<long> loops(static_cast<size_t>(cpus), 0);
  std::atomic<int> realtime_failures{0};
  const std::vector<double> steal0 = StealMs(cpus);
  const double t_start = MonotonicSeconds();
  std::vector<std::thread> threads;
  for (int c = 0; c < cpus; ++c) {
    threads.emplace_back([&, c] {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(c, &set);
      sched_setaffinity(0, sizeof(set), &set);
      if (!o.spin) {
        sched_param p{};
        p.sched_priority = sched_get_priority_max(SCHED_FIFO);
        if (sched_setscheduler(0, SCHED_FIFO, &p) != 0) ++realtime_failures;
      }
      const double expected_ms = o.spin ? 0.0 : 1.0;
      double last = MonotonicSeconds();
      auto& mine = gaps[static_cast<size_t>(c)];
      long n = 0;
      while (last - t_start < o.seconds) {
        if (!o.spin) {
          const timespec d{0, 1000000};
          nanosleep(&d, nullptr);
        }
        const double now = MonotonicSeconds();
        const double gap_ms = (now - last) * 1e3 - expected_ms;
        if (gap_ms > o.threshold_ms) mine.push_back({c, now, gap_ms});
        last = now;
        ++n;
      }
      loops[static_cast<size_t>(c)] = n;
    });
  }
  for (auto& t : threads) t.join();
  const std::vector<double> steal1 = StealMs(cpus);
  if (realtime_failures > 0) {
    std::printf("note: SCHED_FIFO refused on %d CPU(s) (needs root or CAP_SYS_NICE): late wake-ups "
                "there include ordinary scheduling\n",
                realtime_failures.load());
  }
  std::printf("bench_hiccup: %.0f s, mode %s, gaps over %.1f ms, %d CPUs\n", o.seconds,
              o.spin ? "spin" : "sleep (SCHED_FIFO)", o.threshold_ms, cpus);
  std::vector<Gap> all;
  for (int c = 0; c < cpus; ++c) {
    const auto& g = gaps[static_cast<size_t>(c)];
    double total = 0.0, worst = 0.0;
    for (const Gap& x : g) total += x.gap_ms, worst = std::max(worst, x.gap_ms);
    std::printf("  cpu%d: %ld loops, %zu gaps, %.1f ms in gaps, worst %.1f ms, steal %.0f ms\n", c,
                loops[static_cast<size_t>(c)], g.size(), total, worst,
                steal1[static_cast<size_t>(c)] - steal0[static_cast<size_t>(c)]);
    all.insert(all.end(), g.begin(), g.end());
  }
  // Machine-wide pauses: gaps of cpu0 that overlap a gap on every other CPU.
  int machine_wide = 0;
  double machine_wide_ms = 0.0;
  for (const Gap& g0 : gaps[0]) {
    const double a0 = g0.end_s - g0.gap_ms * 1e-3;
    bool everywhere = true;
    double common = g0.gap_ms;
    for (int c = 1; c < cpus && everywhere; ++c) {
      bool found = false;
      for (const Gap& g : gaps[static_cast<size_t>(c)]) {
        const double a = g.end_s - g.gap_ms * 1e-3;
        const double overlap = std::min(g0.end_s, g.end_s) - std::max(a0, a);
        if (overlap > 0) {
          found = true;
          common = std::min(common, overlap * 1e3);
          break;
        }
      }
      everywhere = found;
    }
    if (!everywhere) continue;
    ++machine_wide;
    machine_wide_ms += common;
    std::printf("  all CPUs at t = %.3f s: %.1f ms in common\n", g0.end_s - t_start, common);
  }
  std::printf("  machine-wide pauses: %d, %.1f ms in all\n", machine_wide, machine_wide_ms);
  if (!o.log.empty()) {
    std::sort(all.begin(), all.end(), [](const Gap& a, const Gap& b) { return a.end_s < b.end_s; });
    std::string csv = "cpu,end_s,gap_ms\n";
    char row[64];
    for (const Gap& g : all) {
      std::snprintf(row, sizeof(row), "%d,%.6f,%.3f\n", g.cpu, g.end_s, g.gap_ms);
      csv += row;
    }
    try {
      plantnerf::WriteFileAtomic(o.log, csv);
    } catch (const plantnerf::UserError& e) {
      std::fprintf(stderr, "bench_hiccup: %s\n", e.what());
      return 1;
    }
  }
  return 0;
}

#pragma once
// What every bench program shares: the load average it reports beside its timings, the plot
// script it calls, and its main() that turns any exception into a message and exit status 1.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>

namespace efg::bench {

/// The 1, 5 and 15 minute load averages, as /proc/loadavg gives them.
inline std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string one, five, fifteen;
  in >> one >> five >> fifteen;
  return one + " " + five + " " + fifteen;
}

/// Runs bench/<script> with Debian's python3 (which has python3-matplotlib; a venv's python3
/// first in PATH may not) on `arguments` (already quoted); false when it failed.
inline bool run_plot(const std::string& script, const std::string& arguments) {
  const std::string command = "/usr/bin/python3 '" + std::string(EFG_BENCH_SOURCE_DIR) + "/" + script + "' " + arguments;
  std::fflush(stdout);
  if (std::system(command.c_str()) == 0) return true;
  std::printf("plot: %s failed\n", command.c_str());
  return false;
}

/// main() of a bench: `run(argc, argv)`, with an exception reported as "<name>: <what>".
template <class Run>
int guarded_main(const char* name, Run run, int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", name, e.what());
    return 1;
  }
}

}  // namespace efg::bench

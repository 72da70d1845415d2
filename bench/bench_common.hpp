#pragma once
// What every bench program shares: the command-line options of every program (--out, --threads,
// progress lines), the load average it reports beside its timings, the plot script it calls, and
// its main() that turns any exception into a message and exit status 1.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "program_options.hpp"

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

/// The command line of a Google Benchmark program: show_defaults, --out and --threads (only 1:
/// `why_one_thread`) added to `app` and parsed first; the words they do not take (the
/// --benchmark_* flags) go on to benchmark::Initialize. The exit status when the program stops
/// here (--help, a rejected option or flag).
inline std::optional<int> parse_benchmark_command_line(CLI::App& app, std::string& out, const std::string& why_one_thread,
                                                       int argc, char** argv) {
  static int threads = 0;
  programs::show_defaults(app);
  programs::add_output_option(app, out, "the CSV");
  programs::add_single_thread_option(app, threads, why_one_thread);
  app.allow_extras();
  app.footer("Google Benchmark's own --benchmark_* flags (e.g. --benchmark_filter=REGEX, --benchmark_list_tests) "
             "are passed on to it.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  // Kept for the whole run: Google Benchmark may hold on to its argv.
  static std::vector<std::string> words;
  static std::vector<char*> pointers;
  words = app.remaining();
  words.insert(words.begin(), argv[0]);
  for (std::string& word : words) pointers.push_back(word.data());
  pointers.push_back(nullptr);
  int count = static_cast<int>(words.size());
  benchmark::Initialize(&count, pointers.data());
  if (benchmark::ReportUnrecognizedArguments(count, pointers.data())) return 1;
  return std::nullopt;
}

}  // namespace efg::bench

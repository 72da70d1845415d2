#pragma once
// What every example and bench program shares on its command line (issue 12): --help that shows
// the defaults and does nothing else, --out DIR for every file written, one --threads option
// with one default, and "k of N, ~S s left" lines for long loops.
#include <dlfcn.h>

#include <chrono>
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>
#include <utility>

#include <CLI/CLI.hpp>

namespace efg::programs {

/// The --threads default of every program: one thread, so timings repeat on shared cores.
inline constexpr int default_threads = 1;
/// The largest --threads value (efg's own limit, see detail::require_threads).
inline constexpr int max_threads = 1024;

/// Makes --help show every option's default; call before adding options.
inline void show_defaults(CLI::App& app) { app.option_defaults()->always_capture_default(); }

/// --out DIR (default: the working directory): the folder for the program's files, `what`
/// naming them. The folder is made after a successful parse, by the app's final callback, so
/// --help and a rejected command line create nothing; failing to make it is a parse error
/// naming the folder. Takes the app's final callback slot.
inline CLI::Option* add_output_option(CLI::App& app, std::string& folder, const std::string& what) {
  folder = ".";
  app.final_callback([&folder] {
    std::error_code error;
    std::filesystem::create_directories(folder, error);
    if (error || !std::filesystem::is_directory(folder))
      throw CLI::ValidationError("--out", "cannot create the folder '" + folder + "'" +
                                              (error ? ": " + error.message() : ": a file of that name exists"));
  });
  return app.add_option("--out", folder, "folder for " + what + " (created if missing)")->capture_default_str();
}

/// --threads N, the same name, default and range check in every program; `what` says what the
/// threads run. A program that runs single-threaded by design passes `limit` = 1 (and says so),
/// so other values are rejected instead of ignored.
inline CLI::Option* add_threads_option(CLI::App& app, int& threads, const std::string& what, int limit = max_threads) {
  threads = default_threads;
  return app.add_option("--threads", threads, what)->check(CLI::Range(1, limit))->capture_default_str();
}

/// --threads for a program that runs on one thread by design (`why`): the same option as
/// add_threads_option's, so a script can pass it everywhere, accepting only 1.
inline CLI::Option* add_single_thread_option(CLI::App& app, int& threads, const std::string& why) {
  return add_threads_option(app, threads, "threads (only 1: " + why + ")", 1);
}

/// Sets OpenBLAS's thread count (CHOLMOD's BLAS on Debian); looked up at run time so a program
/// need not link OpenBLAS by name. False when OpenBLAS is not loaded.
inline bool set_blas_threads(int threads) {
  using SetThreads = void (*)(int);
  void* symbol = dlsym(RTLD_DEFAULT, "openblas_set_num_threads");
  if (!symbol) return false;
  reinterpret_cast<SetThreads>(symbol)(threads);
  return true;
}

/// "<what>: k of N, ~S s left" on stderr as the items of a loop finish, S being the mean time
/// of the finished items times the items left. Nothing in the first `quiet_seconds` (a quick
/// loop prints nothing), then at most a line a second (every item when items are slower).
class Progress {
public:
  using Clock = std::chrono::steady_clock;

  Progress(std::string what, std::size_t total, double quiet_seconds = 2.0)
      : what_(std::move(what)), total_(total), quiet_seconds_(quiet_seconds), start_(Clock::now()) {}

  /// Counts as finished when it goes out of scope, by whatever path (continue, an exception).
  class Item {
  public:
    explicit Item(Progress& progress) : progress_(progress) {}
    Item(const Item&) = delete;
    Item& operator=(const Item&) = delete;
    ~Item() { progress_.step(); }

  private:
    Progress& progress_;
  };

  /// The next item: `const auto item = progress.item();` at the top of the loop body.
  [[nodiscard]] Item item() { return Item(*this); }

  /// One more item finished.
  void step() {
    ++done_;
    const Clock::time_point now = Clock::now();
    const double elapsed = seconds(start_, now);
    const bool last = done_ >= total_;
    if (elapsed < quiet_seconds_ && !(last && printed_)) return;
    if (printed_ && !last && seconds(last_print_, now) < 1.0) return;
    std::fflush(stdout);  // keeps the lines in order when both streams go to one log
    if (last)
      std::fprintf(stderr, "%s: %zu of %zu, done in %.0f s\n", what_.c_str(), done_, total_, elapsed);
    else
      std::fprintf(stderr, "%s: %zu of %zu, ~%.0f s left\n", what_.c_str(), done_, total_,
                   elapsed / static_cast<double>(done_) * static_cast<double>(total_ - done_));
    printed_ = true;
    last_print_ = now;
  }

private:
  static double seconds(Clock::time_point from, Clock::time_point to) {
    return std::chrono::duration<double>(to - from).count();
  }

  std::string what_;
  std::size_t total_, done_ = 0;
  double quiet_seconds_;
  Clock::time_point start_, last_print_;
  bool printed_ = false;
};

}  // namespace efg::programs

// Mutation campaign against efg::io::read_node_data (not part of the test suite; see README.md).
// Writes a node file, then reads `count` mutants of it (1..max_bytes random bytes overwritten,
// std::mt19937(seed)), each in a forked child so a crash is counted instead of ending the run.
// Mutants that neither read back nor raise efg::Error are kept in out_dir as crash_<i>.h5.
//   campaign count seed max_bytes nodes points out_dir   (points < 0: nodes and supports only)
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <random>
#include <string>

#include "efg/io/hdf5.hpp"

namespace {

Eigen::MatrixXd random_values(Eigen::Index rows, Eigen::Index cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-10, 10);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index k = 0; k < m.size(); ++k) m(k) = u(rng);
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 7) {
    std::fprintf(stderr, "usage: %s count seed max_bytes nodes points out_dir\n", argv[0]);
    return 2;
  }
  const int count = std::atoi(argv[1]), nodes = std::atoi(argv[4]), points = std::atoi(argv[5]);
  const unsigned seed = static_cast<unsigned>(std::strtoul(argv[2], nullptr, 10));
  const unsigned max_bytes = static_cast<unsigned>(std::atoi(argv[3]));
  const std::filesystem::path dir = argv[6];
  std::filesystem::create_directories(dir);
  efg::io::NodeData data;
  data.nodes = random_values(2, nodes, 1);
  data.supports = random_values(1, nodes, 2).cwiseAbs().array() + 0.5;
  if (points >= 0) {
    data.fields["displacement"] = random_values(2, nodes, 3);
    data.fields["von_mises"] = random_values(1, nodes, 4);
  }
  if (points > 0) {
    data.points = random_values(2, points, 5);
    data.point_fields["stress"] = random_values(3, points, 6);
  }
  efg::io::write_node_data(dir / "base.h5", data);
  std::ifstream in(dir / "base.h5", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  std::mt19937 rng(seed);
  int read = 0, errors = 0, other = 0, crashes = 0;
  for (int i = 0; i < count; ++i) {
    std::string mutant = bytes, what;
    for (unsigned k = 0, changed = 1 + rng() % max_bytes; k < changed; ++k) {
      const std::size_t at = rng() % mutant.size();
      const unsigned value = rng() % 256;
      mutant[at] = static_cast<char>(value);
      what += " " + std::to_string(at) + "=" + std::to_string(value);
    }
    const std::filesystem::path path = dir / ("mutant" + std::to_string(i) + ".h5");
    std::ofstream(path, std::ios::binary) << mutant;
    const pid_t child = fork();
    if (child == 0) {
      alarm(60);
      int code = 0;
      try {
        efg::io::read_node_data(path);
      } catch (const efg::Error&) {
        code = 1;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "mutant %d: %s\n", i, e.what());
        code = 2;
      }
      std::fflush(stderr);
      _exit(code);
    }
    int status = 0;
    waitpid(child, &status, 0);
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
    read += code == 0;
    errors += code == 1;
    other += code == 2;
    crashes += code != 0 && code != 1 && code != 2;
    if (code == 0 || code == 1) {
      std::filesystem::remove(path);
    } else {
      std::filesystem::rename(path, dir / ("crash_" + std::to_string(i) + ".h5"));
      const std::string kind = code == 2 ? "other exception" : "crash, signal " + std::to_string(-code);
      std::printf("mutant %d (%s):%s\n", i, kind.c_str(), what.c_str());
    }
  }
  std::printf("%d mutants of a %zu-byte file: %d read back, %d efg::Error, %d other exceptions, %d crashes\n", count,
              bytes.size(), read, errors, other, crashes);
  return other + crashes > 0;
}

// Every command that writes, killed (SIGKILL: no handler, no destructor runs) at any moment,
// leaves every input and any earlier output intact. Outputs go to a temporary beside them and are
// renamed into place once whole (formats/atomic_file.h), so at every instant an output path holds
// the earlier run's file or the new, complete one; the commands here are deterministic, so either
// way its bytes must equal the earlier run's. What a kill may leave is its temporaries, named
// "<output>.tmp-<pid>" (never read as an output, replaced by nothing).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "integration/cli_fixture.h"

namespace sphstream::test {
namespace {

namespace fs = std::filesystem;

std::string bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Starts build/sphstream with `args` (no shell), its output to /dev/null.
pid_t spawn(const std::vector<std::string>& args) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<char*> argv{const_cast<char*>(SPHSTREAM_BINARY)};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const int null = ::open("/dev/null", O_RDWR);
    ::dup2(null, 0);
    ::dup2(null, 1);
    ::dup2(null, 2);
    ::execv(SPHSTREAM_BINARY, argv.data());
    ::_exit(127);
  }
  return pid;
}

// Runs to the end; returns the exit status and the wall time.
std::pair<int, double> run(const std::vector<std::string>& args) {
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = spawn(args);
  int status = 0;
  ::waitpid(pid, &status, 0);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, s};
}

struct Command {
  std::string name;
  std::vector<std::string> args;
  std::vector<std::string> inputs, outputs;  // outputs compared byte for byte
  std::string store;  // a store output: its provenance has the time it was made, so it must
                      // verify and describe the same tree (`info` but its "created" line)
};

// `info` of a store without the provenance's creation time, or "" when it does not verify.
std::string store_content(const std::string& path) {
  if (run_sphstream("verify '" + path + "'").exit_code != 0) return "";
  std::istringstream info(run_sphstream("info '" + path + "'").out);
  std::string out, line;
  while (std::getline(info, line))
    if (line.find("created ") == std::string::npos) out += line + "\n";
  return out;
}

TEST(KillAtAnyMoment, InputsAndEarlierOutputsSurvive) {
  TempDir dir;
  const std::string snap = dir.file("plummer.hdf5"), store = dir.file("plummer.sph");
  ASSERT_EQ(run({"generate", "plummer", "--n", "20000", "-o", snap}).first, 0);
  ASSERT_EQ(run({"preprocess", snap, "-o", store}).first, 0);
  const std::vector<Command> commands = {
      {"generate",
       {"generate", "plummer", "--n", "20000", "--seed", "3", "-o", dir.file("g.hdf5")},
       {},
       {dir.file("g.hdf5")},
       ""},
      {"preprocess", {"preprocess", snap, "-o", dir.file("p.sph")}, {snap}, {}, dir.file("p.sph")},
      {"render",
       {"render", snap, "--width", "160", "--height", "120", "--mode", "dvr", "-o",
        dir.file("r.png"), "--raw", dir.file("r.npy"), "--stats", dir.file("r.json")},
       {snap},
       {dir.file("r.png"), dir.file("r.npy")},
       ""},
      {"render a store",
       {"render", store, "--width", "160", "--height", "120", "-o", dir.file("s.png"), "--raw",
        dir.file("s.npy")},
       {store},
       {dir.file("s.png"), dir.file("s.npy")},
       ""},
      {"fly",
       {"fly", snap, "--orbit", "--frames", "4", "--width", "96", "--height", "72", "-o",
        dir.file("f%02d.png")},
       {snap},
       {dir.file("f00.png"), dir.file("f01.png"), dir.file("f02.png"), dir.file("f03.png")},
       ""},
  };
  for (const Command& c : commands) {
    const auto [code, first_seconds] = run(c.args);
    ASSERT_EQ(code, 0) << c.name;
    std::map<std::string, std::string> before;
    for (const auto& f : c.inputs) before[f] = bytes_of(f);
    for (const auto& f : c.outputs) before[f] = bytes_of(f);
    // Deterministic: a second full run writes the same bytes.
    const auto [code2, second_seconds] = run(c.args);
    ASSERT_EQ(code2, 0) << c.name;
    // The shorter run's time: on a loaded machine a run varies by 2x or more.
    const double seconds = std::min(first_seconds, second_seconds);
    for (const auto& f : c.outputs)
      ASSERT_TRUE(bytes_of(f) == before[f]) << c.name << ": " << f << " differs between runs";
    for (const auto& [f, b] : before) ASSERT_FALSE(b.empty()) << c.name << ": " << f;
    const std::string store = c.store.empty() ? "" : store_content(c.store);
    if (!c.store.empty()) {
      ASSERT_FALSE(store.empty()) << c.name;
    }
    // Kills spread over the whole run, from its first instant to its end.
    constexpr int kKills = 10;
    int killed_running = 0;
    for (int k = 0; k < kKills; ++k) {
      const double delay = seconds * k / kKills;
      const pid_t pid = spawn(c.args);
      std::this_thread::sleep_for(std::chrono::duration<double>(delay));
      killed_running += ::kill(pid, SIGKILL) == 0 && ::waitpid(pid, nullptr, WNOHANG) == 0;
      int status = 0;
      ::waitpid(pid, &status, 0);
      for (const auto& [f, b] : before)
        ASSERT_TRUE(bytes_of(f) == b) << c.name << " killed after " << delay << " s: " << f
                                      << " is not the earlier run's file";
      if (!c.store.empty()) {
        ASSERT_EQ(store_content(c.store), store) << c.name << " killed after " << delay << " s";
      }
    }
    std::printf("%s (%.2f s): %d of %d kills hit it running\n", c.name.c_str(), seconds,
                killed_running, kKills);
    EXPECT_GE(killed_running, kKills / 3) << c.name;  // the kills did land mid-run
  }
  // Nothing but the outputs and the kills' temporaries is left in the directory.
  for (const std::string& e : dir.entries()) {
    bool known = e.find(".tmp-") != std::string::npos;
    for (const Command& c : commands) {
      known = known || dir.file(e) == c.store;
      for (const auto& f : c.outputs) known = known || dir.file(e) == f;
    }
    for (const char* f : {"plummer.hdf5", "plummer.sph", "r.json"}) known = known || e == f;
    EXPECT_TRUE(known) << e;
  }
}

}  // namespace
}  // namespace sphstream::test

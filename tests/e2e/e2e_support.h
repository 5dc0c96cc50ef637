#pragma once
// Helpers of the end-to-end tests that run the real `facecap` binary as child processes.
#include <sys/types.h>

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/take.h"
#include "tests/test_support.h"  // Quote, RunCommand

namespace facecap::test {


// One run of a program under an address-space limit (RLIMIT_AS, as `ulimit -v`), for the tests
// that feed facecap hostile input: how it ended, what it printed and its peak resident memory.
struct BoundedRun {
  int exit_code = -1;    // -1 when it did not exit normally
  int signal = 0;        // the signal that ended it, if one did
  std::string output;    // stdout and stderr
  long peak_rss_kib = 0;  // ru_maxrss of the child
};
// Runs `argv` (argv[0] a path, no shell) with its address space limited to `address_space_mib`.
BoundedRun RunBounded(const std::vector<std::string>& argv, std::size_t address_space_mib);
// The built `facecap` CLI with `args`, bounded the same way (2 GiB: far above what any command
// needs for the tests' inputs, so an unbounded allocation shows as a failed run, not a swap storm).
BoundedRun RunFacecap(std::vector<std::string> args, std::size_t address_space_mib = 2048);

// `facecap tracker-sim` in the background on an ephemeral port, read from its log once it
// listens. SIGTERM and reaped on destruction.
class TrackerProcess {
 public:
  TrackerProcess(const std::string& cli, const std::string& args, const std::filesystem::path& log);
  ~TrackerProcess();
  TrackerProcess(const TrackerProcess&) = delete;
  TrackerProcess& operator=(const TrackerProcess&) = delete;
  int port() const { return port_; }

 private:
  pid_t pid_ = -1;
  int port_ = 0;
};

using core::SamePositions;

}  // namespace facecap::test

#pragma once
// Helpers of the end-to-end tests that run the real `facecap` binary as child processes.
#include <sys/types.h>

#include <filesystem>
#include <string>
#include <utility>

#include "core/take.h"

namespace facecap::test {

std::string Quote(const std::filesystem::path& path);
// Runs a shell command to completion; returns its exit status and output (stdout and stderr).
std::pair<int, std::string> RunCommand(const std::string& command);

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

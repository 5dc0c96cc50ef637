#include "tests/e2e/e2e_support.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <regex>
#include <thread>

#include "tests/test_support.h"

namespace facecap::test {

namespace fs = std::filesystem;

BoundedRun RunBounded(const std::vector<std::string>& argv, std::size_t address_space_mib) {
  BoundedRun run;
  char output_template[] = "/tmp/facecap-bounded-XXXXXX";
  const int output_fd = mkstemp(output_template);
  if (output_fd < 0 || argv.empty()) return run;
  std::vector<char*> args;
  for (const std::string& arg : argv) args.push_back(const_cast<char*>(arg.c_str()));
  args.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    const rlimit limit{address_space_mib << 20, address_space_mib << 20};
    setrlimit(RLIMIT_AS, &limit);
    dup2(output_fd, STDOUT_FILENO);
    dup2(output_fd, STDERR_FILENO);
    const int null_fd = open("/dev/null", O_RDONLY);
    if (null_fd >= 0) dup2(null_fd, STDIN_FILENO);
    execv(args[0], args.data());
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  if (pid > 0 && wait4(pid, &status, 0, &usage) == pid) {
    if (WIFEXITED(status)) run.exit_code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) run.signal = WTERMSIG(status);
    run.peak_rss_kib = usage.ru_maxrss;
  }
  close(output_fd);
  run.output = ReadText(output_template);
  std::remove(output_template);
  return run;
}

TrackerProcess::TrackerProcess(const std::string& cli, const std::string& args, const fs::path& log) {
  pid_ = fork();
  if (pid_ == 0) {
    const std::string command = "exec '" + cli + "' tracker-sim --port 0 " + args + " > " + Quote(log) + " 2>&1";
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // The log says where it listens once it does (or why it could not start).
  const std::regex listening("on 127\\.0\\.0\\.1:([0-9]+)");
  for (int i = 0; i < 800 && port_ == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    std::smatch match;
    const std::string text = fs::exists(log) ? ReadText(log) : "";
    if (std::regex_search(text, match, listening)) port_ = std::stoi(match[1]);
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {  // it ended: no port will come
      pid_ = -1;
      break;
    }
  }
}

TrackerProcess::~TrackerProcess() {
  if (pid_ > 0) {
    kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
  }
}

BoundedRun RunFacecap(std::vector<std::string> args, std::size_t address_space_mib) {
  args.insert(args.begin(), FACECAP_CLI);
  return RunBounded(args, address_space_mib);
}

}  // namespace facecap::test

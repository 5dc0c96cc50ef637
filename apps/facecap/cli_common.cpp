#include "apps/facecap/cli_common.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <sstream>

namespace facecap::cli {

std::function<void(const ProgressEvent&)> ProgressPrinter(std::string job_name) {
  // Redraws one line on a terminal; in a log (not a TTY) prints one line per stage instead.
  struct State {
    std::string stage;
    int percent = -1;
  };
  auto state = std::make_shared<State>();
  const bool terminal = isatty(fileno(stderr)) != 0;
  return [job_name = std::move(job_name), state, terminal](const ProgressEvent& event) {
    const int percent = event.fraction >= 0 ? static_cast<int>(100 * event.fraction) : -1;
    const bool new_stage = event.stage != state->stage;
    if (!new_stage && (percent == state->percent || !terminal)) return;
    state->stage = std::string(event.stage);
    state->percent = percent;
    if (terminal)
      std::fprintf(stderr, "\r%s %3d%% %-30s", job_name.c_str(), std::max(percent, 0), state->stage.c_str());
    else
      std::fprintf(stderr, "%s: %s\n", job_name.c_str(), state->stage.c_str());
    std::fflush(stderr);
  };
}

void EndProgressLine() {
  if (isatty(fileno(stderr))) std::fprintf(stderr, "\n");
}

CLI::Option* AddForceFlag(CLI::App* command, bool& force) {
  return command->add_flag("--force", force,
                           "Replace outputs that already exist (never an input, never a session's recorded data)");
}

void PrintJson(const nlohmann::json& json) { std::printf("%s\n", json.dump(2).c_str()); }

std::string FormatDescription(const nlohmann::json& description) {
  std::ostringstream out;
  for (const auto& [key, value] : description.items()) {
    out << key << ":";
    out << std::string(key.size() < 16 ? 16 - key.size() : 1, ' ');
    if (value.is_string()) {
      out << value.get<std::string>() << "\n";
    } else if (value.is_array() && !value.empty() && value.front().is_object()) {
      out << value.size() << "\n";
      for (const auto& item : value) out << "  - " << item.dump() << "\n";
    } else if (value.is_array() && value.size() > 12) {
      out << value.size() << " [";
      for (std::size_t i = 0; i < 12; ++i)
        out << (i ? ", " : "") << (value[i].is_string() ? value[i].get<std::string>() : value[i].dump());
      out << ", …]\n";
    } else {
      out << value.dump() << "\n";
    }
  }
  return out.str();
}

}  // namespace facecap::cli

#include "apps/facecap/cli_common.h"

#include <cstdio>
#include <sstream>

namespace facecap::cli {

std::function<void(const ProgressEvent&)> ProgressPrinter(std::string job_name) {
  return [job_name = std::move(job_name)](const ProgressEvent& event) {
    if (event.fraction >= 0)
      std::fprintf(stderr, "\r%s %3.0f%% %-30.*s", job_name.c_str(), 100 * event.fraction,
                   static_cast<int>(event.stage.size()), event.stage.data());
    else
      std::fprintf(stderr, "\r%s %-30.*s", job_name.c_str(), static_cast<int>(event.stage.size()), event.stage.data());
    std::fflush(stderr);
  };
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

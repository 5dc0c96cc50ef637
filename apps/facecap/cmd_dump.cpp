// facecap dump FILE --frame N [--json]: one frame of a marker file, with names, residuals and the
// analog samples recorded during that frame.
#include <cmath>
#include <cstdio>

#include "apps/facecap/cli_common.h"
#include "core/error.h"
#include "core/io/registry.h"

namespace facecap::cli {
namespace {

nlohmann::json DumpFrame(const core::Take& take, std::int64_t frame) {
  nlohmann::json json;
  json["frame_index"] = frame;
  json["frame_number"] = take.first_frame + frame;
  json["time_s"] = take.rate_hz > 0 ? frame / take.rate_hz : 0.0;
  json["markers"] = nlohmann::json::array();
  for (int m = 0; m < take.marker_count(); ++m) {
    nlohmann::json marker{{"name", take.marker_names[static_cast<size_t>(m)]}};
    if (take.IsPresent(frame, m)) {
      const auto p = take.Position(frame, m);
      marker["x"] = p.x();
      marker["y"] = p.y();
      marker["z"] = p.z();
      const float residual = take.residuals(frame, m);
      marker["residual"] = residual >= 0 ? nlohmann::json(residual) : nlohmann::json(nullptr);
      marker["camera_mask"] = take.camera_masks(frame, m);
    } else {
      marker["x"] = marker["y"] = marker["z"] = marker["residual"] = nullptr;
    }
    marker["flags"] = take.flags(frame, m);
    json["markers"].push_back(marker);
  }
  json["analog"] = nlohmann::json::array();
  for (const auto& channel : take.analog) {
    // Samples whose time falls within [frame, frame + 1) / rate.
    const double per_frame = take.rate_hz > 0 ? channel.rate_hz / take.rate_hz : 0.0;
    const auto begin = static_cast<std::size_t>(std::llround(frame * per_frame));
    const auto end = static_cast<std::size_t>(std::llround((frame + 1) * per_frame));
    nlohmann::json samples = nlohmann::json::array();
    for (std::size_t i = begin; i < end && i < channel.samples.size(); ++i) samples.push_back(channel.samples[i]);
    json["analog"].push_back({{"name", channel.name}, {"unit", channel.unit}, {"samples", samples}});
  }
  return json;
}

void PrintFrame(const nlohmann::json& json) {
  std::printf("frame %lld (number %lld, %.6f s)\n", json["frame_index"].get<long long>(),
              json["frame_number"].get<long long>(), json["time_s"].get<double>());
  for (const auto& marker : json["markers"]) {
    if (marker["x"].is_null()) {
      std::printf("  %-20s missing\n", marker["name"].get<std::string>().c_str());
      continue;
    }
    std::printf("  %-20s %12.4f %12.4f %12.4f", marker["name"].get<std::string>().c_str(), marker["x"].get<double>(),
                marker["y"].get<double>(), marker["z"].get<double>());
    if (!marker["residual"].is_null()) std::printf("  residual %.3f", marker["residual"].get<double>());
    std::printf("\n");
  }
  for (const auto& channel : json["analog"]) {
    std::printf("  analog %-16s", channel["name"].get<std::string>().c_str());
    for (const auto& sample : channel["samples"]) std::printf(" %g", sample.get<double>());
    std::printf("\n");
  }
}

}  // namespace

void AddDumpCommand(CLI::App& app) {
  auto* command = app.add_subcommand("dump", "Print one frame of a marker file (positions, residuals, analog)");
  auto file = std::make_shared<std::string>();
  auto frame = std::make_shared<std::int64_t>(0);
  auto json = std::make_shared<bool>(false);
  command->add_option("FILE", *file, "A marker file (.c3d, .trc, .tsv)")->required()->check(CLI::ExistingFile);
  command->add_option("--frame", *frame, "0-based frame index in the file")->required();
  command->add_flag("--json", *json, "Print JSON; missing markers have null coordinates");
  command->callback([file, frame, json] {
    const core::Take take = io::ReadTake(*file);
    if (*frame < 0 || *frame >= take.frame_count())
      throw Error("--frame " + std::to_string(*frame) + " is outside " + *file + ", which has " +
                  std::to_string(take.frame_count()) + " frames (0.." + std::to_string(take.frame_count() - 1) + ")");
    const nlohmann::json dumped = DumpFrame(take, *frame);
    if (*json) PrintJson(dumped);
    else PrintFrame(dumped);
  });
}

}  // namespace facecap::cli

// facecap info FILE [--json]: what a file holds, for any supported format.
#include <cstdio>

#include "apps/facecap/cli_common.h"
#include "core/io/audio_file.h"
#include "core/io/c3d.h"
#include "core/io/fap_file.h"
#include "core/io/registry.h"

namespace facecap::cli {
namespace {

// `frames` and `present_fraction` are the take's own unless a summary read counted them instead.
nlohmann::json DescribeTake(const core::Take& take, std::int64_t frames, double present_fraction) {
  nlohmann::json json;
  json["frames"] = frames;
  json["markers"] = take.marker_count();
  json["rate_hz"] = take.rate_hz;
  json["first_frame"] = take.first_frame;
  json["duration_s"] = take.rate_hz > 0 ? static_cast<double>(frames) / take.rate_hz : 0.0;
  json["labels"] = take.marker_names;
  json["present_fraction"] = present_fraction;
  json["analog_channels"] = take.analog.size();
  json["analog_rate_hz"] = take.analog.empty() ? 0.0 : take.analog.front().rate_hz;
  json["analog_labels"] = nlohmann::json::array();
  for (const auto& channel : take.analog) json["analog_labels"].push_back(channel.name);
  json["events"] = nlohmann::json::array();
  for (const auto& event : take.events)
    json["events"].push_back({{"name", event.name}, {"time_s", event.time_s}, {"context", event.context}});
  return json;
}

nlohmann::json DescribeAnnotation(const core::Annotation& annotation) {
  nlohmann::json json;
  json["start_s"] = annotation.start_s;
  json["end_s"] = annotation.end_s;
  json["tiers"] = nlohmann::json::array();
  for (const auto& tier : annotation.tiers)
    json["tiers"].push_back({{"name", tier.name}, {"kind", core::ToString(tier.kind)}, {"count", tier.size()},
                             {"start_s", tier.start_s}, {"end_s", tier.end_s}});
  return json;
}

nlohmann::json DescribeAudio(const core::AudioTrack& audio) {
  return {{"channels", audio.channel_count()}, {"rate_hz", audio.rate_hz}, {"frames", audio.frame_count()},
          {"seconds", audio.duration_s()}};
}

nlohmann::json DescribeFaps(const core::FapSequence& faps) {
  nlohmann::json sent = nlohmann::json::array();
  for (int fap = 1; fap <= core::kFapCount; ++fap)
    if (faps.mask.col(fap - 1).any()) sent.push_back(fap);
  return {{"name", faps.name}, {"frames", faps.frame_count()}, {"rate_hz", faps.fps}, {"faps_sent", sent}};
}

}  // namespace

nlohmann::json DescribeFile(const std::filesystem::path& path) {
  const io::FormatInfo& format = io::DetectFormat(path);
  nlohmann::json json;
  switch (format.kind) {
    case io::DataKind::kMarkers:
      if (format.id == std::string_view("c3d")) {  // C3D says what it had to repair, and whether it ends early
        // Counted from the file's pages, not decoded into a take (a gigabyte file in well under 1.5 s).
        const io::C3dSummary summary = io::SummariseC3d(path);
        const io::C3dReadResult& read = summary.read;
        io::LogC3dRepairs(path.string(), read);  // on stderr as every reader of the file says them
        json = DescribeTake(read.take, summary.samples.frames, summary.samples.PresentFraction());
        json["truncated"] = read.truncated;
        // Only when there are any: a sound file's description says nothing of warnings.
        for (const std::string& repair : read.repairs) json["warnings"].push_back(repair);
        for (const std::string& warning : read.warnings) json["warnings"].push_back(warning);
      } else {
        const core::Take take = io::ReadTake(path);
        json = DescribeTake(take, take.frame_count(), take.PresentFraction());
      }
      break;
    case io::DataKind::kLabels: json = DescribeAnnotation(io::ReadAnnotation(path)); break;
    case io::DataKind::kAudio: json = DescribeAudio(io::ReadAudio(path)); break;
    case io::DataKind::kFap: json = DescribeFaps(io::ReadFap(path)); break;
  }
  json["file"] = path.string();
  json["format"] = std::string(format.id);
  json["kind"] = io::ToString(format.kind);
  return json;
}

void AddInfoCommand(CLI::App& app) {
  auto* command = app.add_subcommand("info", "Describe a marker, label, audio or FAP file (format detected from content)");
  auto file = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  command->add_option("FILE", *file, "The file to describe")->required()->check(CLI::ExistingFile);
  command->add_flag("--json", *json, "Print JSON (keys: format, frames, markers, rate_hz, first_frame, labels, "
                                     "analog_channels, analog_rate_hz, events; truncated for C3D, and warnings when it has any; tiers for labels; channels, rate_hz, "
                                     "seconds for audio)");
  command->callback([file, json] {
    const nlohmann::json description = DescribeFile(*file);
    if (*json) PrintJson(description);
    else std::printf("%s", FormatDescription(description).c_str());
  });
}

}  // namespace facecap::cli

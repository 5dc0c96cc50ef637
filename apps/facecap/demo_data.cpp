#include "apps/facecap/demo_data.h"

#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/c3d.h"
#include "core/io/file_util.h"
#include "core/io/textgrid.h"
#include "core/mpeg4/fap_table.h"

namespace facecap::cli {
namespace {

constexpr int kAnalogPerFrame = 10;

core::FapSequence ReadFapsCsv(const std::filesystem::path& path, double rate_hz) {
  const std::string text = io::ReadFileBytes(path);
  io::LineReader reader(text);
  std::string_view line;
  std::vector<std::string_view> fields;
  reader.Next(line);  // header: frame,fap3,…
  const std::vector<int> ids = core::MarkerFapIds();
  std::vector<std::vector<double>> rows;
  while (reader.Next(line)) {
    if (line.empty()) continue;
    io::SplitInto(line, ',', fields);
    if (fields.size() != ids.size() + 1) throw FormatError::AtLine(path.string(), reader.line_number(), "frame + 38 FAPs");
    std::vector<double> row;
    for (std::size_t k = 1; k < fields.size(); ++k) {
      double value = 0;
      if (!io::ParseDouble(fields[k], value)) throw FormatError::AtLine(path.string(), reader.line_number(), "a number");
      row.push_back(value);
    }
    rows.push_back(std::move(row));
  }
  core::FapSequence faps(static_cast<std::int64_t>(rows.size()), rate_hz);
  faps.name = path.parent_path().filename().string();
  faps.comments = {"true FAPs of simulated take " + faps.name + " (FAPU, rounded)"};
  for (std::size_t f = 0; f < rows.size(); ++f)
    for (std::size_t k = 0; k < ids.size(); ++k) faps.Set(static_cast<std::int64_t>(f), ids[k], std::round(rows[f][k]));
  return faps;
}

}  // namespace

DemoRecording LoadDemoRecording(const std::filesystem::path& session_dir, const std::string& take_id) {
  DemoRecording demo;
  demo.take_id = take_id;
  const auto take_dir = session_dir / "takes" / take_id, truth_dir = session_dir / "truth" / take_id;
  demo.take = io::ReadC3d(take_dir / "markers.c3d");
  demo.labels = io::ReadTextGrid(truth_dir / "phones.TextGrid");
  demo.faps = ReadFapsCsv(truth_dir / "faps.csv", demo.take.rate_hz);

  const auto sync = nlohmann::json::parse(io::ReadFileBytes(truth_dir / "sync.json"));
  const core::AudioTrack session = io::ReadAudio(session_dir / sync.at("audio_file").get<std::string>());
  // The take's stretch of the recording: from its first frame to its last.
  const auto first = static_cast<std::int64_t>(std::llround(sync.at("offset_s").get<double>() * session.rate_hz));
  const auto count = std::min<std::int64_t>(static_cast<std::int64_t>(std::llround(demo.take.duration_s() * session.rate_hz)),
                                            session.frame_count() - first);
  demo.audio = core::AudioTrack(session.channel_count(), count, session.rate_hz);
  demo.audio.samples = session.samples.middleRows(first, count);
  demo.audio.channel_names = session.channel_names;

  core::AnalogChannel channel{"Sync", "V", "tracker sync output", demo.take.rate_hz * kAnalogPerFrame, {}, 1.0, 0.0};
  const double step = session.rate_hz / channel.rate_hz;
  const auto samples = static_cast<std::size_t>(demo.take.frame_count() * kAnalogPerFrame);
  for (std::size_t s = 0; s < samples; ++s) {
    const auto i = std::min<std::int64_t>(count - 1, std::llround(static_cast<double>(s) * step));
    channel.samples.push_back(demo.audio.samples(i, 1));
  }
  demo.take.analog = {std::move(channel)};
  demo.take.events = {{"SpeechStart", demo.labels.FindTier("phones")->intervals.front().end_s, "General", ""},
                      {"SpeechEnd", demo.labels.FindTier("phones")->intervals.back().start_s, "General", ""}};
  return demo;
}

}  // namespace facecap::cli

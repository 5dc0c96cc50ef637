// RunSync: the per-take half of the sync stage (sync_stage.h), cutting each take's audio from its
// recording through the session's clock fit.
#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "prep/sync_audio_cache.h"
#include "prep/sync_stage.h"

namespace facecap::prep {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void Fail(const std::string& take_id, const std::string& what) {
  throw Error("take " + take_id + ", sync: " + what);
}

}  // namespace

SyncSummary RunSync(PrepTake& take, const SessionContext& session, const SyncOptions& options) {
  options.Check();
  if (!take.audio_offset_s || take.audio_file.empty())
    Fail(take.id, "no audio offset fitted yet (run FitSessionSync over the session's takes first)");
  struct {
    std::int64_t frames;
    double rate_hz;
  } const info{take.info.frames, take.info.rate_hz};
  if (info.frames <= 0 || !(info.rate_hz > 0)) Fail(take.id, "take.json needs frames > 0 and rate_hz > 0");
  const fs::path source = session.session_dir / take.audio_file;
  if (!fs::exists(source)) Fail(take.id, "audio file " + take.audio_file + " not found (looked for " + source.string() + ")");
  std::shared_ptr<const core::AudioTrack> audio;
  try {
    audio = CachedSyncAudio(source);
  } catch (const Error& e) {
    Fail(take.id, std::string("cannot read ") + take.audio_file + ": " + e.what());
  }
  const double rate = audio->rate_hz;
  SyncSummary summary;
  summary.take_id = take.id;
  summary.audio_file = take.audio_file;
  summary.offset_s = *take.audio_offset_s;
  summary.drift_ppm = take.drift_ppm;
  summary.first_sample = std::llround(*take.audio_offset_s * rate);
  summary.samples = std::llround(static_cast<double>(info.frames) / info.rate_hz * (1.0 + 1e-6 * take.drift_ppm) * rate);

  core::AudioTrack cut(audio->channel_count(), summary.samples, rate);
  cut.samples.setZero();
  cut.channel_names = audio->channel_names;
  const std::int64_t from = std::max<std::int64_t>(summary.first_sample, 0);
  const std::int64_t to = std::min<std::int64_t>(summary.first_sample + summary.samples, audio->frame_count());
  if (to > from)
    cut.samples.middleRows(from - summary.first_sample, to - from) = audio->samples.middleRows(from, to - from);
  summary.padded_samples = summary.samples - std::max<std::int64_t>(to - from, 0);

  const fs::path dir = take.take_dir.empty() ? session.session_dir / "takes" / take.id : take.take_dir;
  summary.output = dir / "audio.wav";
  std::error_code same_error;
  if (fs::equivalent(source, summary.output, same_error))
    Fail(take.id, "the take's audio_file " + take.audio_file + " is where prep writes its cut (takes/<id>/audio.wav); "
                  "prep never writes over a recording: move it (e.g. to audio/" + take.id + ".wav) and change audio_file");
  try {
    fs::create_directories(dir);
    // Through a temp file + rename; not fsync'd one by one: the pipeline syncs the file system once.
    io::WriteAudio(cut, summary.output, io::AudioEncoding::kFloat32, /*durable=*/false);
  } catch (const std::exception& e) {
    Fail(take.id, "cannot write " + summary.output.string() + ": " + e.what());
  }
  take.audio = std::move(cut);
  const double start_error_ms = 1e3 * std::abs(static_cast<double>(summary.first_sample) / rate - *take.audio_offset_s);
  take.AddHistory(core::Stage::kSync,
                  {{"step", "cut"},
                   {"audio_file", take.audio_file},
                   {"output", "audio.wav"},
                   {"first_sample", summary.first_sample},
                   {"samples", summary.samples},
                   {"padded_samples", summary.padded_samples},
                   {"start_rounding_ms", start_error_ms},
                   {"resampled", false},
                   {"drift_over_take_ms", 1e-3 * std::abs(take.drift_ppm) * static_cast<double>(info.frames) / info.rate_hz}});
  (void)options;  // nothing per take to configure yet; checked so a bad set fails the same way
  return summary;
}

}  // namespace facecap::prep

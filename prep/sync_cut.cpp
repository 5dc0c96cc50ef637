// RunSync: the per-take half of the sync stage (sync_stage.h), cutting each take's audio from its
// recording through the session's clock fit.
#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "core/error.h"
#include "core/io/audio_stream.h"
#include "prep/sync_stage.h"

namespace facecap::prep {
namespace {

namespace fs = std::filesystem;

constexpr std::int64_t kCopyBytes = 256 * 1024;  // per read and write of a cut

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
  std::optional<io::AudioReader> recording;
  try {
    recording.emplace(source);
  } catch (const Error& e) {
    Fail(take.id, std::string("cannot read ") + take.audio_file + ": " + e.what());
  }
  const double rate = recording->rate_hz();
  const int channels = recording->channel_count();
  SyncSummary summary;
  summary.take_id = take.id;
  summary.audio_file = take.audio_file;
  summary.offset_s = *take.audio_offset_s;
  summary.drift_ppm = take.drift_ppm;
  summary.first_sample = std::llround(*take.audio_offset_s * rate);
  summary.samples = std::llround(static_cast<double>(info.frames) / info.rate_hz * (1.0 + 1e-6 * take.drift_ppm) * rate);

  const fs::path dir = take.take_dir.empty() ? session.session_dir / "takes" / take.id : take.take_dir;
  summary.output = dir / "audio.wav";
  std::error_code same_error;
  if (fs::equivalent(source, summary.output, same_error))
    Fail(take.id, "the take's audio_file " + take.audio_file + " is where prep writes its cut (takes/<id>/audio.wav); "
                  "prep never writes over a recording: move it (e.g. to audio/" + take.id + ".wav) and change audio_file");
  // The cut keeps the recording's own encoding where it is stored plainly (WAV PCM 16/24, float):
  // its bytes are copied, not decoded; a FLAC or other recording is cut to float 32.
  const std::optional<io::AudioEncoding> stored = recording->stored_encoding();
  const io::AudioEncoding encoding = stored.value_or(io::AudioEncoding::kFloat32);
  const std::int64_t frame_bytes = static_cast<std::int64_t>(channels) * (stored ? io::StoredSampleBytes(*stored) : 4);
  const std::int64_t block = std::max<std::int64_t>(1, kCopyBytes / frame_bytes);
  const std::int64_t lead = std::clamp<std::int64_t>(-summary.first_sample, 0, summary.samples);
  std::int64_t copied = 0;
  try {
    fs::create_directories(dir);
    io::AudioWriter out(summary.output, channels, rate, encoding);
    out.WriteSilence(lead);
    // One buffer per thread, reused: a fresh one per take would be fresh pages to fault in.
    thread_local std::vector<std::uint8_t> buffer;
    buffer.resize(static_cast<std::size_t>(kCopyBytes));
    for (std::int64_t at = summary.first_sample + lead; copied < summary.samples - lead;) {
      const std::int64_t want = std::min(block, summary.samples - lead - copied);
      const std::int64_t got = stored ? recording->ReadStored(at, want, buffer.data())
                                      : recording->ReadFloat(at, want, reinterpret_cast<float*>(buffer.data()));
      if (got <= 0) break;  // the take runs past the end of the recording
      if (stored) out.WriteStored(buffer.data(), got);
      else out.WriteFloat(reinterpret_cast<const float*>(buffer.data()), got);
      copied += got, at += got;
    }
    out.WriteSilence(summary.samples - lead - copied);
    // Not fsync'd one by one: the pipeline syncs the file system once.
    out.Commit(/*durable=*/false);
  } catch (const std::exception& e) {
    Fail(take.id, "cutting " + take.audio_file + " into " + summary.output.string() + ": " + e.what());
  }
  summary.padded_samples = summary.samples - copied;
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

#include "acquisition/audio/session_audio_player.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/file_util.h"
#include "core/io/json_text.h"
#include "core/options.h"
#include "core/take_info.h"

namespace facecap::acq {
namespace {

namespace fs = std::filesystem;

}  // namespace

std::vector<ServedTakeAudio> ServedSessionAudio(const fs::path& session_dir, const std::vector<std::string>& take_ids) {
  std::vector<ServedTakeAudio> out;
  for (const std::string& id : take_ids) {
    const core::TakeInfo info = core::TakeInfo::Load(core::TakeInfoPath(session_dir, id));
    ServedTakeAudio take;
    take.take_id = id;
    double drift_ppm = 0.0;
    std::string audio_file = info.audio_file.value_or("");
    const fs::path truth = session_dir / "truth" / id / "sync.json";
    if (fs::exists(truth)) {
      const nlohmann::json sync = io::ParseJson(io::ReadFileBytes(truth), truth.string());
      if (!sync.is_object() || !sync.contains("offset_s") || !sync["offset_s"].is_number())
        throw FormatError(truth.string(), {}, "a sync object with a number \"offset_s\"");
      take.frame0_s = sync["offset_s"].get<double>();
      drift_ppm = sync.value("drift_ppm", 0.0);
      audio_file = sync.value("audio_file", audio_file);
    } else if (const core::HistoryEntry* fit = info.LastEntry(core::Stage::kSync, "offset_s")) {
      take.frame0_s = fit->details.value("offset_s", 0.0);
      drift_ppm = fit->details.value("drift_ppm", 0.0);
      audio_file = fit->details.value("audio_file", audio_file);
    } else {
      throw Error(fmt::format("take {}: where its frame 0 lies in its audio is not known (no truth/{}/sync.json and no "
                              "prep sync): serve a simulated session, or run `facecap prep` on this one first",
                              id, id));
    }
    if (audio_file.empty()) throw Error("take " + id + " has no audio_file: there is no audio to play for it");
    take.file = session_dir / audio_file;
    take.duration_s = info.duration_s() * (1.0 + drift_ppm * 1e-6);
    out.push_back(std::move(take));
  }
  return out;
}

void SessionAudioPlayerOptions::Check() const {
  CheckOption(std::isfinite(lead_s) && lead_s >= 0 && lead_s <= 1, "SessionAudioPlayerOptions", "lead_s", lead_s,
              "must be in [0, 1] s");
  CheckOption(std::isfinite(tail_s) && tail_s >= 0 && tail_s <= 5, "SessionAudioPlayerOptions", "tail_s", tail_s,
              "must be in [0, 5] s");
  CheckOption(std::isfinite(chunk_ms) && chunk_ms >= 1 && chunk_ms <= 100, "SessionAudioPlayerOptions", "chunk_ms",
              chunk_ms, "must be in [1, 100] ms");
}

SessionAudioPlayer::SessionAudioPlayer(std::vector<ServedTakeAudio> takes, const SinkOpener& open_sink,
                                       SessionAudioPlayerOptions options)
    : takes_(std::move(takes)), options_(options) {
  options_.Check();
  if (takes_.empty()) throw Error("no takes with audio to play");
  AudioFormat format;
  for (const auto& take : takes_) {
    if (files_.count(take.file)) continue;
    auto audio = std::make_shared<const core::AudioTrack>(io::ReadAudio(take.file));
    const int rate = static_cast<int>(std::lround(audio->rate_hz));
    if (!files_.empty() && (rate != format.rate_hz || audio->channel_count() != format.channels))
      throw Error(fmt::format("{} is {} Hz with {} channels but {} is {} Hz with {}: one sound card plays one format",
                              take.file.string(), rate, audio->channel_count(), files_.begin()->first.string(),
                              format.rate_hz, format.channels));
    format.rate_hz = rate;
    format.channels = audio->channel_count();
    format.channel_names = audio->channel_names;
    files_[take.file] = std::move(audio);
  }
  sink_ = open_sink(format);
  FACECAP_CHECK(sink_ != nullptr);
}

SessionAudioPlayer::~SessionAudioPlayer() { Stop(); }

void SessionAudioPlayer::Start() {
  if (thread_.joinable()) return;
  stop_ = false;
  thread_ = std::thread([this] { Loop(); });
}

void SessionAudioPlayer::Stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void SessionAudioPlayer::CaptureStarted(std::size_t index, std::optional<std::chrono::steady_clock::time_point> frame0) {
  if (index >= takes_.size()) return;
  // The sink's timing is on the same clock (CLOCK_MONOTONIC).
  pending_frame0_ns_.store(
      frame0 ? std::chrono::duration_cast<std::chrono::nanoseconds>(frame0->time_since_epoch()).count() : 0);
  pending_.store(static_cast<std::int64_t>(index));
}

AudioSinkOptions SessionAudioPlayer::SoundCardSinkOptions(const std::string& server) {
  AudioSinkOptions options;
  options.server = server;
  options.buffer_ms = kSoundCardBufferMs;
  return options;
}

std::string SessionAudioPlayer::error() const {
  std::lock_guard lock(error_mutex_);
  return error_;
}

void SessionAudioPlayer::Loop() {
  const AudioFormat format = sink_->format();
  const int channels = format.channels;
  const auto chunk = static_cast<std::int64_t>(std::lround(options_.chunk_ms * 1e-3 * format.rate_hz));
  std::vector<float> buffer(static_cast<std::size_t>(chunk * channels));
  const core::AudioTrack* playing = nullptr;
  std::int64_t position = 0, end = 0;  // samples of `playing`
  try {
    while (!stop_) {
      if (const std::int64_t index = pending_.exchange(-1); index >= 0) {
        const ServedTakeAudio& take = takes_[static_cast<std::size_t>(index)];
        playing = files_.at(take.file).get();
        position = std::llround((take.frame0_s - options_.lead_s) * format.rate_hz);
        // The next sample written is heard at `heard_ns`; with frame 0 announced for later,
        // start that much earlier in the file, so frame 0 is heard when it is due.
        const std::int64_t frame0_ns = pending_frame0_ns_.load();
        const std::int64_t heard_ns = sink_->status().next_sample_host_ns;
        const double early_s = static_cast<double>(frame0_ns - heard_ns) * 1e-9 - options_.lead_s;
        if (frame0_ns > 0 && heard_ns > 0 && early_s > 0) position -= std::llround(early_s * format.rate_hz);
        end = std::llround((take.frame0_s + take.duration_s + options_.tail_s) * format.rate_hz);
        ++takes_started_;
      }
      std::fill(buffer.begin(), buffer.end(), 0.0f);
      if (playing) {
        // Parts before the file's start or after its end play as silence.
        for (std::int64_t s = 0; s < chunk && position + s < end; ++s) {
          const std::int64_t at = position + s;
          if (at < 0 || at >= playing->frame_count()) continue;
          std::copy_n(playing->samples.row(at).data(), channels, buffer.data() + s * channels);
        }
        position += chunk;
        if (position >= end) playing = nullptr;
      }
      sink_->Write(buffer);  // blocks at real-time pace once the sink's buffer is full
    }
  } catch (const std::exception& e) {
    std::lock_guard lock(error_mutex_);
    error_ = e.what();
  }
}

}  // namespace facecap::acq

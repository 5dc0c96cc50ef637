#include "acquisition/recorder/recorder.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <system_error>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/options.h"

namespace facecap::acq {
namespace {

namespace fs = std::filesystem;

std::int64_t MonotonicNowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// The new take folder's entry in takes/ is durable only once takes/ itself is synced.
void SyncDirectory(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

double Percentile(std::vector<float>& values, double q) {
  const auto k = static_cast<std::size_t>(std::llround(q * static_cast<double>(values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

// Finalised: markers.c3d and take.json exist and take.json was built from the journal as it is
// now (closed by Finish, or an interrupted journal already recovered). Anything else is rebuilt.
bool IsFinal(const fs::path& take_dir) {
  std::error_code ec;
  const fs::path journal = take_dir / kJournalFileName;
  if (!fs::exists(take_dir / "markers.c3d", ec) || !fs::exists(take_dir / "take.json", ec)) return false;
  try {
    const core::TakeInfo info = core::TakeInfo::Load(take_dir / "take.json");
    const auto size = fs::file_size(journal, ec);
    return !ec && info.recording && info.recording->journal_bytes == size &&
           (info.recording->recovered || JournalIsClosed(journal));
  } catch (const std::exception&) {
    return false;
  }
}

// Bytes a record adds to the journal (journal.h's layout: type, length, payload, CRC).
std::uint64_t FrameRecordBytes(const Frame& f) {
  std::uint64_t bytes = 12 + 20 + 4 + 4 * f.positions.size() + 4 + 4 * f.residuals.size() + 4 + 20 * f.unlabelled.size() +
                        4 + 4 + 12 * f.timecodes.size();
  for (const AnalogBlock& block : f.analog) bytes += 20 + 4 * block.samples.size();
  return bytes;
}

std::uint64_t AudioRecordBytes(const AudioBlock& block) { return 12 + 24 + 4 * block.samples.size(); }

}  // namespace

void RecorderOptions::Check() const {
  journal.Check();
  audio.Check();
  CheckOption(max_gap_frames >= 0, "RecorderOptions", "max_gap_frames", max_gap_frames,
              "must be >= 0 (0 = ten seconds of frames)");
  CheckOption(max_take_bytes >= (1u << 20), "RecorderOptions", "max_take_bytes", max_take_bytes, "must be >= 1 MiB");
}

TakeRecorder::TakeRecorder(RecorderOptions options) : options_(std::move(options)) { options_.Check(); }

TakeRecorder::~TakeRecorder() = default;  // JournalWriter's destructor syncs an unfinished take

void TakeRecorder::Begin(const fs::path& session_dir, const TakeInfo& take, const StreamDescription& description,
                         const std::optional<JournalAudio>& audio) {
  if (journal_) throw OptionsError(fmt::format("take \"{}\" is still being recorded; Finish() it first", take_id_));
  core::CheckTakeId(take.take_id);
  if (const std::string why = DescriptionProblem(description); !why.empty())
    throw OptionsError("cannot record this stream: StreamDescription." + why + ". Nothing was recorded.");
  TakeInfo info = take;
  info.rate_hz = description.rate_hz;
  info.frames = 0;
  info.Check();
  const fs::path takes_dir = session_dir / "takes";
  const fs::path take_dir = takes_dir / info.take_id;
  std::error_code ec;
  fs::create_directories(takes_dir, ec);
  if (ec) throw IoError(fmt::format("cannot create {}: {}", takes_dir.string(), ec.message()));
  for (const char* name : {kJournalFileName, "markers.c3d", "take.json"})
    if (fs::exists(take_dir / name, ec))
      throw IoError(fmt::format("take \"{}\" already exists in {} ({} is there): a take is never overwritten; record "
                                "it under the next take number",
                                info.take_id, session_dir.string(), name));
  fs::create_directory(take_dir, ec);
  if (ec) throw IoError(fmt::format("cannot create the take folder {}: {}", take_dir.string(), ec.message()));
  SyncDirectory(takes_dir);
  journal_ = std::make_unique<JournalWriter>(take_dir / kJournalFileName, description, info.ToJson(),
                                             options_.journal, audio);
  has_audio_ = audio.has_value();
  journal_bytes_ = 0;
  session_dir_ = session_dir;
  take_dir_ = take_dir;
  take_id_ = info.take_id;
  latencies_ms_.clear();
  // Ten minutes of frames up front, so growing the vector does not show up as latency.
  latencies_ms_.reserve(static_cast<std::size_t>(std::min(description.rate_hz * 600.0, 4.0e6)));
}

void TakeRecorder::CountJournalBytes(std::uint64_t record_bytes) {
  if (journal_bytes_ + record_bytes > options_.max_take_bytes)
    throw Error(fmt::format("take \"{}\" stopped at the per-take limit: its journal would pass max_take_bytes = {} "
                            "bytes; the take keeps the {} frames before",
                            take_id_, options_.max_take_bytes, journal_->frames_appended()));
  journal_bytes_ += record_bytes;
}

void TakeRecorder::Add(const Frame& frame) {
  FACECAP_CHECK(journal_ != nullptr);  // Add() before Begin() is a programming error
  CountJournalBytes(FrameRecordBytes(frame));
  journal_->Append(frame);
  // received_ns comes from the same clock (CLOCK_MONOTONIC); 0 means the source did not stamp it.
  if (frame.received_ns > 0)
    latencies_ms_.push_back(static_cast<float>(static_cast<double>(MonotonicNowNs() - frame.received_ns) * 1e-6));
}

void TakeRecorder::AddAudio(const AudioBlock& block) {
  FACECAP_CHECK(journal_ != nullptr && has_audio_);  // AddAudio() without an audio take is a programming error
  CountJournalBytes(AudioRecordBytes(block));
  journal_->AppendAudio(block);
}

void TakeRecorder::AddEvent(const SourceEvent& event) {
  FACECAP_CHECK(journal_ != nullptr);
  if (event.received_ns != 0) return journal_->AppendEvent(event);
  // Unstamped: the recorder's arrival time is the best clock the event can get.
  SourceEvent stamped = event;
  stamped.received_ns = MonotonicNowNs();
  journal_->AppendEvent(stamped);
}

TakeSummary TakeRecorder::Finish() {
  FACECAP_CHECK(journal_ != nullptr);
  // Whatever happens next, this recorder is done with the take: a failed Close leaves the journal
  // with every complete record for RecoverSession.
  std::unique_ptr<JournalWriter> journal = std::move(journal_);
  journal->Close();
  journal.reset();
  TakeSummary summary = FinaliseTake(session_dir_, take_dir_, /*recovered=*/false, options_);
  summary.stats = stats();
  return summary;
}

bool TakeRecorder::Discard() {
  FACECAP_CHECK(journal_ != nullptr);
  if (journal_->frames_appended() > 0) return false;
  try {
    journal_->Close();
  } catch (const Error&) {
    // The journal is going away; a failed close changes nothing.
  }
  journal_.reset();  // releases the journal's lock before its file goes
  std::error_code ec;
  fs::remove(take_dir_ / kJournalFileName, ec);
  if (ec) return false;
  fs::remove(take_dir_, ec);  // only if empty: anything else in it is not ours to delete
  SyncDirectory(take_dir_.parent_path());
  return !ec;
}

std::uint64_t TakeRecorder::frames() const { return journal_ ? journal_->frames_appended() : 0; }

std::uint64_t TakeRecorder::durable_frames() const { return journal_ ? journal_->durable_frames() : 0; }

std::uint64_t TakeRecorder::audio_samples() const { return journal_ ? journal_->audio_samples_appended() : 0; }

std::uint64_t TakeRecorder::durable_audio_samples() const { return journal_ ? journal_->durable_audio_samples() : 0; }

RecorderStats TakeRecorder::stats() const {
  RecorderStats stats;
  stats.frames = latencies_ms_.size();
  if (latencies_ms_.empty()) return stats;
  std::vector<float> values = latencies_ms_;
  stats.max_ms = *std::max_element(values.begin(), values.end());
  stats.p50_ms = Percentile(values, 0.50);
  stats.p99_ms = Percentile(values, 0.99);
  return stats;
}

RecoverySummary RecoverSession(const fs::path& session_dir, const RecorderOptions& options, const JobControl& job) {
  options.Check();
  RecoverySummary summary;
  const fs::path takes_dir = session_dir / "takes";
  std::error_code ec;
  if (!fs::is_directory(session_dir, ec))
    throw IoError(fmt::format("cannot recover: session folder {} does not exist", session_dir.string()));
  std::vector<fs::path> take_dirs;
  if (fs::is_directory(takes_dir, ec)) {
    for (const auto& entry : fs::directory_iterator(takes_dir, ec))
      if (entry.is_directory(ec) && fs::exists(entry.path() / kJournalFileName, ec)) take_dirs.push_back(entry.path());
    if (ec) throw IoError(fmt::format("cannot list {}: {}", takes_dir.string(), ec.message()));
  }
  std::sort(take_dirs.begin(), take_dirs.end());
  for (std::size_t i = 0; i < take_dirs.size(); ++i) {
    job.ThrowIfCancelled();
    const fs::path& dir = take_dirs[i];
    const std::string id = dir.filename().string();
    job.Report(fmt::format("take {}/{}", i + 1, take_dirs.size()), static_cast<double>(i) / take_dirs.size());
    const fs::path journal = dir / kJournalFileName;
    if (JournalIsInUse(journal)) {
      summary.failures.push_back(id + ": still being recorded by a running recorder; left alone");
      continue;
    }
    if (IsFinal(dir)) {
      ++summary.already_final;
      continue;
    }
    try {
      summary.takes.push_back(FinaliseTake(session_dir, dir, /*recovered=*/true, options));
    } catch (const FormatError& e) {
      // Only the journal's own content (its header, its take record, its stream) sets it aside;
      // any other file's error is reported and retried next time.
      if (e.path().rfind(journal.string(), 0) != 0) {
        summary.failures.push_back(id + ": " + e.what());
        continue;
      }
      // The journal's content can never make a take: trying again at every recovery (and every
      // `facecap record`, which recovers first) would fail the same way for ever.
      const fs::path aside = dir / kSetAsideJournalFileName;
      std::error_code rename_ec;
      if (fs::exists(aside, rename_ec)) rename_ec = std::make_error_code(std::errc::file_exists);
      else fs::rename(journal, aside, rename_ec);
      if (rename_ec)
        summary.failures.push_back(fmt::format("{}: {} (could not set the journal aside as {}: {})", id, e.what(),
                                               aside.string(), rename_ec.message()));
      else
        summary.set_aside.push_back(fmt::format(
            "{}: {}; the journal cannot make a take and was renamed to {} (kept as it was; recovery no longer tries it)",
            id, e.what(), aside.string()));
    } catch (const Error& e) {
      summary.failures.push_back(id + ": " + e.what());
    }
  }
  job.Report("done", 1.0);
  return summary;
}

}  // namespace facecap::acq

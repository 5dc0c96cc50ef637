#include "viewer/cleaning_ops.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/registry.h"
#include "viewer/label_document.h"
#include "viewer/label_history.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

namespace {

void CheckRange(const TakeData& take, std::initializer_list<int> markers, std::int64_t first, std::int64_t end) {
  for (int m : markers)
    if (m < 0 || m >= take.lab.marker_count()) throw Error(fmt::format("no marker {} in take {}", m, take.id));
  if (first < 0 || end > take.frames() || first >= end)
    throw Error(fmt::format("frames [{}, {}) are not a range inside take {} (0 to {})", first, end, take.id, take.frames()));
}

// Requests that prep can fill in one run: the same method and donors.
bool SameChoice(const FillRequest& a, const FillRequest& b) { return a.method == b.method && a.donors == b.donors; }

}  // namespace

prep::PrepTake AsPrepTake(const TakeData& take) {
  prep::PrepTake work;
  work.id = take.id;
  work.take_dir = take.dir;
  work.lab = take.lab;
  if (take.head) {
    work.head = *take.head;
    work.head_pose = take.head_pose;
  }
  return work;
}

FillsResult ComputeFills(const TakeData& take, const prep::SessionContext& context, const std::vector<FillRequest>& requests,
                         const prep::GapFillOptions& options, const JobControl& job) {
  if (requests.empty()) throw Error("nothing to fill: choose a gap or a range first");
  for (const FillRequest& request : requests) CheckRange(take, {request.marker}, request.first, request.end);
  FillsResult result;
  result.outcomes.resize(requests.size());
  // The filled samples per request, until the block that holds them all is known.
  std::vector<std::vector<std::pair<std::int64_t, Eigen::Vector3f>>> filled(requests.size());
  // One prep run per distinct choice, each from the take as it is.
  std::vector<bool> done(requests.size(), false);
  for (std::size_t i = 0; i < requests.size(); ++i) {
    if (done[i]) continue;
    job.ThrowIfCancelled();
    job.Report("gap fill", static_cast<double>(i) / static_cast<double>(requests.size()));
    std::vector<std::size_t> group;
    prep::GapFillOptions run = options;
    run.method = requests[i].method;
    run.donors = requests[i].donors;
    run.markers.clear();
    for (std::size_t k = i; k < requests.size(); ++k)
      if (!done[k] && SameChoice(requests[i], requests[k])) {
        group.push_back(k);
        done[k] = true;
        const std::string& name = take.lab.marker_names[requests[k].marker];
        if (std::find(run.markers.begin(), run.markers.end(), name) == run.markers.end()) run.markers.push_back(name);
      }
    prep::PrepTake work = AsPrepTake(take);
    result.summaries.push_back(prep::RunGapFill(work, context, run));
    const prep::GapFillSummary& summary = result.summaries.back();
    for (std::size_t k : group) {
      const FillRequest& request = requests[k];
      FillOutcome& outcome = result.outcomes[k];
      for (std::int64_t f = request.first; f < request.end; ++f) {
        if (take.lab.IsPresent(f, request.marker)) continue;  // present samples are never changed by a fill
        if (work.lab.IsPresent(f, request.marker)) filled[k].emplace_back(f, work.lab.Position(f, request.marker));
        else ++outcome.still_missing;
      }
      outcome.filled = static_cast<std::int64_t>(filled[k].size());
      const std::string& name = take.lab.marker_names[request.marker];
      for (const prep::GapReport& report : summary.reports)
        if (report.marker == name && report.first < request.end && report.first + report.frames > request.first)
          outcome.reports.push_back(report);
    }
  }
  // The block spans only the requests that filled something (an undo then rewrites no more of
  // the take than the fill changed); all of them when none did.
  std::int64_t first = take.frames(), end = 0;
  std::vector<int> markers;
  for (std::size_t k = 0; k < requests.size(); ++k) {
    result.filled += result.outcomes[k].filled;
    result.still_missing += result.outcomes[k].still_missing;
  }
  for (std::size_t k = 0; k < requests.size(); ++k) {
    if (result.filled > 0 && filled[k].empty()) continue;
    first = std::min(first, requests[k].first);
    end = std::max(end, requests[k].end);
    if (std::find(markers.begin(), markers.end(), requests[k].marker) == markers.end()) markers.push_back(requests[k].marker);
  }
  std::sort(markers.begin(), markers.end());
  result.block = ReadBlock(take.lab, markers, first, end - first);
  for (std::size_t k = 0; k < requests.size(); ++k) {
    const int column = static_cast<int>(std::find(markers.begin(), markers.end(), requests[k].marker) - markers.begin());
    for (const auto& [f, position] : filled[k]) {
      result.block.positions.row(f - first).segment<3>(3 * column) = position.transpose();
      result.block.flags(f - first, column) = core::kFilled | core::kEdited;
    }
  }
  job.Report("gap fill", 1.0);
  return result;
}

std::string DescribeUnfilled(const prep::GapReport& report, std::int64_t take_frames, double max_gap_s) {
  if (report.first == 0) return "at the take's start (no sample before it)";
  if (report.first + report.frames >= take_frames) return "at the take's end (no sample after it)";
  // prep's rule (gap_fill.cpp): a gap of n frames is filled when n <= floor(max_gap_s · rate).
  const double rate = report.seconds > 0 ? static_cast<double>(report.frames) / report.seconds : 0.0;
  if (rate > 0 && report.frames > static_cast<std::int64_t>(std::floor(max_gap_s * rate + 1e-6)))
    return fmt::format("{} frames = {:.3g} s, longer than the maximum {:g} s", report.frames, report.seconds, max_gap_s);
  return report.reason.empty() ? std::string("not filled") : report.reason;
}

FillResult ComputeFill(const TakeData& take, const prep::SessionContext& context, int marker, std::int64_t first,
                       std::int64_t end, prep::GapFillOptions::Method method, const JobControl& job) {
  prep::GapFillOptions options;
  // The user chose this stretch: allow a gap as long as the take rather than prep's 1 s default.
  options.max_gap_s = std::max(options.max_gap_s, take.lab.duration_s());
  FillsResult fills = ComputeFills(take, context, {FillRequest{marker, first, end, method, {}}}, options, job);
  FillResult result;
  result.block = std::move(fills.block);
  result.filled = fills.filled;
  result.still_missing = fills.still_missing;
  result.reports = std::move(fills.outcomes.front().reports);
  for (const prep::GapReport& report : result.reports)
    if (!report.filled) result.unfilled.push_back(DescribeUnfilled(report, take.frames(), options.max_gap_s));
  result.summary = std::move(fills.summaries.front());
  return result;
}

SampleBlock ComputeDelete(const TakeData& take, int marker, std::int64_t first, std::int64_t end) {
  CheckRange(take, {marker}, first, end);
  SampleBlock block = ReadBlock(take.lab, {marker}, first, end - first);
  block.positions.setConstant(std::numeric_limits<float>::quiet_NaN());
  block.flags.setZero();
  return block;
}

SampleBlock ComputeSwap(const TakeData& take, int a, int b, std::int64_t first, std::int64_t end) {
  CheckRange(take, {a, b}, first, end);
  if (a == b) throw Error("a marker cannot be swapped with itself");
  SampleBlock block = ReadBlock(take.lab, {a, b}, first, end - first);
  for (std::int64_t f = 0; f < block.frames; ++f) {
    const Eigen::Vector3f pa = block.positions.row(f).segment<3>(0).transpose();
    block.positions.row(f).segment<3>(0) = block.positions.row(f).segment<3>(3);
    block.positions.row(f).segment<3>(3) = pa.transpose();
    std::swap(block.flags(f, 0), block.flags(f, 1));
    for (int k = 0; k < 2; ++k)
      if (std::isfinite(block.positions(f, 3 * k))) block.flags(f, k) |= core::kEdited;
  }
  return block;
}

std::int64_t CountOverlap(const core::Take& source_take, int source, const core::Take& target_take, int target,
                          std::int64_t first, std::int64_t end) {
  std::int64_t both = 0;
  for (std::int64_t f = first; f < end; ++f) both += source_take.IsPresent(f, source) && target_take.IsPresent(f, target);
  return both;
}

SampleBlock ComputeRelabel(const TakeData& take, int source, int target, std::int64_t first, std::int64_t end,
                           bool overwrite) {
  CheckRange(take, {source, target}, first, end);
  if (source == target) throw Error(fmt::format("{} cannot be relabelled as itself: choose another marker", take.lab.marker_names[source]));
  if (const std::int64_t both = CountOverlap(take.lab, source, take.lab, target, first, end); both > 0 && !overwrite)
    throw Error(fmt::format("{} already has samples in {} of frames {}–{} where {} has them too: confirm overwriting them",
                            take.lab.marker_names[target], both, first, end - 1, take.lab.marker_names[source]));
  SampleBlock block = ReadBlock(take.lab, {source, target}, first, end - first);
  for (std::int64_t f = 0; f < block.frames; ++f) {
    if (!std::isfinite(block.positions(f, 0))) continue;
    block.positions.row(f).segment<3>(3) = block.positions.row(f).segment<3>(0);
    block.flags(f, 1) = core::kEdited;
    block.positions.row(f).segment<3>(0).setConstant(std::numeric_limits<float>::quiet_NaN());
    block.flags(f, 0) = 0;
  }
  return block;
}

std::vector<UnlabelledTrack> UnlabelledTracksIn(const TakeData& take, std::int64_t first, std::int64_t end) {
  std::vector<UnlabelledTrack> tracks;
  if (!take.unlabelled) return tracks;
  const core::Take& stream = *take.unlabelled;
  first = std::max<std::int64_t>(first, 0);
  end = std::min(end, stream.frame_count());
  for (int t = 0; t < stream.marker_count(); ++t) {
    UnlabelledTrack track{t, stream.marker_names[t], -1, -1, 0};
    for (std::int64_t f = first; f < end; ++f) track.samples_in_range += stream.IsPresent(f, t);
    if (track.samples_in_range == 0) continue;
    for (std::int64_t f = 0; f < stream.frame_count() && track.first < 0; ++f)
      if (stream.IsPresent(f, t)) track.first = f;
    for (std::int64_t f = stream.frame_count() - 1; f >= 0 && track.last < 0; --f)
      if (stream.IsPresent(f, t)) track.last = f;
    tracks.push_back(std::move(track));
  }
  std::stable_sort(tracks.begin(), tracks.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return tracks;
}

SampleBlock ComputeAssign(const TakeData& take, int track, int target, std::int64_t first, std::int64_t end,
                          bool overwrite) {
  if (!take.unlabelled) throw Error("take " + take.id + " has no unlabelled trajectories (" + take.unlabelled_note + ")");
  CheckRange(take, {target}, first, end);
  const core::Take& stream = *take.unlabelled;
  if (track < 0 || track >= stream.marker_count()) throw Error(fmt::format("no unlabelled track {} in take {}", track, take.id));
  const std::string& name = stream.marker_names[track];
  std::int64_t samples = 0;
  for (std::int64_t f = first; f < end; ++f) samples += stream.IsPresent(f, track);
  if (samples == 0) throw Error(fmt::format("track {} has no samples in frames {}–{}", name, first, end - 1));
  if (const std::int64_t both = CountOverlap(stream, track, take.lab, target, first, end); both > 0 && !overwrite)
    throw Error(fmt::format("{} already has samples in {} of frames {}–{} where track {} has them: confirm overwriting them",
                            take.lab.marker_names[target], both, first, end - 1, name));
  SampleBlock block = ReadBlock(take.lab, {target}, first, end - first);
  for (std::int64_t f = 0; f < block.frames; ++f) {
    if (!stream.IsPresent(first + f, track)) continue;
    block.positions.row(f).segment<3>(0) = stream.Position(first + f, track).transpose();
    block.flags(f, 0) = core::kEdited;
  }
  return block;
}

namespace {

// The first rewrite of a recorded file keeps it as `original` (what a trim removed stays on disk).
void KeepOriginal(const fs::path& file, const fs::path& original) {
  if (fs::exists(original)) return;
  std::error_code error;
  fs::copy_file(file, original, error);
  if (error) throw IoError(fmt::format("cannot keep the recorded file as {}: {}", original.string(), error.message()));
}

// The take's other files in take rows or take time, cut like its markers (atomic rewrites).
void SaveTrimmedSideFiles(const TakeData& take, TrimRange trim) {
  const fs::path unlabelled = take.dir / take.info.markers_unlabelled.value_or("markers_unlabelled.c3d");
  if (take.unlabelled && fs::exists(unlabelled)) {
    KeepOriginal(unlabelled, take.dir / "markers_unlabelled_original.c3d");
    io::WriteTake(*take.unlabelled, unlabelled);  // already cut in memory with the markers
  }
  const fs::path labels = take.dir / "labels.TextGrid";
  if (fs::exists(labels)) {
    // Kept like every label file the studio rewrites (label_history.h: studio_originals/).
    const fs::path backup = KeepLabelBackup(labels);
    core::Annotation annotation = io::ReadAnnotation(labels);
    WriteLabelFile(ShiftAnnotation(annotation, trim.first / take.rate_hz(), take.lab.duration_s()), labels);  // in its own form
    NoteStudioLabelWrite(labels, backup);
  }
}

}  // namespace

void SaveTakeEdits(TakeData& take, const std::vector<std::string>& edits, const std::vector<TrimRange>& trims) {
  const fs::path file = take.dir / take.info.markers;
  const fs::path original = take.dir / "markers_original.c3d";
  std::error_code error;
  if (!fs::exists(original)) {
    fs::copy_file(file, original, error);
    if (error) throw IoError(fmt::format("cannot keep the recorded markers as {}: {}", original.string(), error.message()));
  }
  core::TakeInfo info = take.info;
  if (!trims.empty()) {
    // take.json is written last: until then it still describes the files as they were.
    const TrimRange total = ComposeTrims(trims);
    info = TrimTakeInfo(info, total, info.frames, take.rate_hz());
    SaveTrimmedSideFiles(take, total);
  }
  io::WriteTake(take.lab, file);
  std::int64_t filled = 0, edited = 0;
  for (std::int64_t f = 0; f < take.frames(); ++f)
    for (int m = 0; m < take.lab.marker_count(); ++m) {
      filled += (take.lab.flags(f, m) & core::kFilled) != 0;
      edited += (take.lab.flags(f, m) & core::kEdited) != 0;
    }
  info.frames = take.frames();
  info.studio = core::StudioState{original.filename().string(), core::FlagRunsOf(take.lab)};
  info.AddHistory(core::Stage::kStudioEdit, {{"edits", edits}, {"edited_samples", edited}, {"filled_samples", filled}});
  info.Save(take.dir / "take.json");
  take.info = std::move(info);
}

}  // namespace facecap::viewer

#include "viewer/cleaning_ops.h"

#include <filesystem>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/registry.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

namespace {

void CheckRange(const TakeData& take, std::initializer_list<int> markers, std::int64_t first, std::int64_t end) {
  for (int m : markers)
    if (m < 0 || m >= take.lab.marker_count()) throw Error(fmt::format("no marker {} in take {}", m, take.id));
  if (first < 0 || end > take.frames() || first >= end)
    throw Error(fmt::format("frames [{}, {}) are not a range inside take {} (0 to {})", first, end, take.id, take.frames()));
}

}  // namespace

FillResult ComputeFill(const TakeData& take, const prep::SessionContext& context, int marker, std::int64_t first,
                       std::int64_t end, prep::GapFillOptions::Method method, const JobControl& job) {
  CheckRange(take, {marker}, first, end);
  prep::PrepTake work;
  work.id = take.id;
  work.take_dir = take.dir;
  work.lab = take.lab;
  if (take.head) {
    work.head = *take.head;
    work.head_pose = take.head_pose;
  }
  job.Report("gap fill", 0.1);
  prep::GapFillOptions options;
  options.method = method;
  // The user chose this stretch: allow a gap as long as the take rather than prep's 1 s default.
  options.max_gap_s = std::max(options.max_gap_s, take.lab.duration_s());
  FillResult result;
  result.summary = prep::RunGapFill(work, context, options);
  job.ThrowIfCancelled();
  result.block = ReadBlock(work.lab, {marker}, first, end - first);
  for (std::int64_t f = 0; f < end - first; ++f) {
    const bool was = take.lab.IsPresent(first + f, marker);
    const bool now = work.lab.IsPresent(first + f, marker);
    if (!was && now) {
      result.block.flags(f, 0) = core::kFilled | core::kEdited;
      ++result.filled;
    } else if (was) {
      // Present samples are never changed by a fill.
      result.block.positions.row(f) = take.lab.Position(first + f, marker).transpose();
      result.block.flags(f, 0) = take.lab.flags(first + f, marker);
    } else {
      ++result.still_missing;
    }
  }
  job.Report("gap fill", 1.0);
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

void SaveTakeEdits(TakeData& take, const std::vector<std::string>& edits) {
  std::string markers = take.take_json.value("markers", std::string("markers.c3d"));
  const fs::path file = take.dir / markers;
  const fs::path original = take.dir / "markers_original.c3d";
  std::error_code error;
  if (!fs::exists(original)) {
    fs::copy_file(file, original, error);
    if (error) throw IoError(fmt::format("cannot keep the recorded markers as {}: {}", original.string(), error.message()));
  }
  io::WriteTake(take.lab, file);
  nlohmann::json json = take.take_json;
  std::int64_t filled = 0, edited = 0;
  for (std::int64_t f = 0; f < take.frames(); ++f)
    for (int m = 0; m < take.lab.marker_count(); ++m) {
      filled += (take.lab.flags(f, m) & core::kFilled) != 0;
      edited += (take.lab.flags(f, m) & core::kEdited) != 0;
    }
  json["studio"] = {{"original_markers", original.filename().string()}, {"flags", StudioFlagsJson(take.lab)}};
  if (!json.contains("history") || !json["history"].is_array()) json["history"] = nlohmann::json::array();
  json["history"].push_back({{"stage", "studio edit"}, {"edits", edits}, {"edited_samples", edited}, {"filled_samples", filled}});
  io::WriteFileAtomically(take.dir / "take.json", json.dump(2) + "\n");
  take.take_json = std::move(json);
}

}  // namespace facecap::viewer

#include "viewer/take_document.h"

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "core/data_dir.h"
#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/registry.h"
#include "prep/head_frame.h"
#include "viewer/session_document.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

bool TakeData::PoseValid(std::int64_t f) const {
  return head_pose.rows() > f && f >= 0 && std::isfinite(head_pose(f, 0));
}

void TakeData::UpdateHead(int marker, std::int64_t first, std::int64_t end) {
  if (!head) return;
  for (std::int64_t f = std::max<std::int64_t>(first, 0); f < std::min(end, frames()); ++f) {
    head->flags(f, marker) = lab.flags(f, marker);
    if (!PoseValid(f) || !lab.IsPresent(f, marker)) {
      head->SetMissing(f, marker);
      if (!PoseValid(f)) head->flags(f, marker) = core::kInvalid;
      continue;
    }
    Eigen::Matrix3d r;
    for (int i = 0; i < 9; ++i) r(i / 3, i % 3) = head_pose(f, i);
    const Eigen::Vector3d t(head_pose(f, 9), head_pose(f, 10), head_pose(f, 11));
    const Eigen::Vector3d in_head = r.transpose() * (lab.Position(f, marker).cast<double>() - t);
    head->Position(f, marker) = in_head.cast<float>();
  }
}

namespace {

std::vector<SampleRun> Runs(const core::Take& take, int marker, auto&& predicate) {
  std::vector<SampleRun> runs;
  const std::int64_t frames = take.frame_count();
  std::int64_t start = -1;
  for (std::int64_t f = 0; f <= frames; ++f) {
    const bool in = f < frames && predicate(f);
    if (in && start < 0) start = f;
    if (!in && start >= 0) {
      runs.push_back({marker, start, f - start});
      start = -1;
    }
  }
  return runs;
}

// The head frame through prep's own stage; a failure leaves the lab view working and says why.
void AddHeadFrame(const prep::SessionContext& context, const JobControl& job, TakeData& data) {
  job.Report("head frame", 0.5);
  prep::PrepTake prep_take;
  prep_take.id = data.id;
  prep_take.take_dir = data.dir;
  prep_take.lab = data.lab;
  try {
    prep::RunHeadFrame(prep_take, context, prep::HeadFrameOptions{});
    data.head = std::move(prep_take.head);
    data.head_pose = std::move(prep_take.head_pose);
  } catch (const CancelledError&) {
    throw;
  } catch (const Error& error) {
    data.head_note = error.what();
  }
}

// takes/<id>/markers_unlabelled.c3d (take.json "markers_unlabelled" names it) when it exists.
void LoadUnlabelled(TakeData& data) {
  const std::string name = data.info.markers_unlabelled.value_or("markers_unlabelled.c3d");
  const fs::path file = data.dir / name;
  if (!fs::exists(file)) {
    data.unlabelled_note = "no unlabelled trajectories: the take was recorded from a labelled stream (no " + name + ")";
    return;
  }
  core::Take unlabelled = io::ReadTake(file);
  // Assigning copies rows one to one, which is only right when both files hold the same frames.
  if (unlabelled.frame_count() != data.lab.frame_count() || unlabelled.first_frame != data.lab.first_frame) {
    data.unlabelled_note = fmt::format("{} has frames {}–{}, the take {}–{}: not the same rows, not offered", name,
                                       unlabelled.first_frame, unlabelled.first_frame + unlabelled.frame_count() - 1,
                                       data.lab.first_frame, data.lab.first_frame + data.lab.frame_count() - 1);
    return;
  }
  data.unlabelled = std::move(unlabelled);
}

}  // namespace

std::vector<SampleRun> MissingRuns(const core::Take& take, int marker) {
  return Runs(take, marker, [&](std::int64_t f) { return !take.IsPresent(f, marker); });
}

std::vector<SampleRun> FlagRuns(const core::Take& take, int marker, std::uint8_t mask) {
  return Runs(take, marker, [&](std::int64_t f) { return (take.flags(f, marker) & mask) != 0; });
}

TakeData LoadTakeData(const prep::SessionContext& context, const std::string& take_id,
                      const LoadTakeOptions& options, const JobControl& job) {
  TakeData data;
  data.id = take_id;
  data.dir = context.session_dir / "takes" / take_id;
  const fs::path json_path = data.dir / "take.json";
  if (!fs::exists(json_path)) throw IoError(fmt::format("{} is missing: the take folder is incomplete", json_path.string()));
  job.Report("take.json", 0.0);
  data.info = core::TakeInfo::Load(json_path);
  const std::string& markers = data.info.markers;
  job.Report("markers", 0.05);
  data.lab = io::ReadTake(data.dir / markers);
  if (!(data.lab.rate_hz > 0))
    throw FormatError((data.dir / markers).string(), {}, "a marker rate > 0 (the file gives none)");
  if (data.info.studio) core::ApplyFlagRuns(data.info.studio->flags, data.lab);
  job.ThrowIfCancelled();
  LoadUnlabelled(data);

  data.roles.assign(data.lab.marker_count(), core::MarkerRole::kOther);
  data.layout_index.assign(data.lab.marker_count(), -1);
  for (int m = 0; m < data.lab.marker_count(); ++m) {
    const int i = context.layout.Find(data.lab.marker_names[m]);
    data.layout_index[m] = i;
    if (i >= 0) data.roles[m] = context.layout.markers[i].role;
  }

  if (!options.head_frame) {
    data.head_note = "head frame not computed";
  } else if (!context.face_layout) {
    data.head_note = "not a face layout: no head frame";
  } else {
    AddHeadFrame(context, job, data);
  }
  job.Report("done", 1.0);
  return data;
}

TakeData LoadTakeFile(const fs::path& file, const JobControl& job) {
  TakeData data;
  data.id = file.filename().string();
  data.dir = file.parent_path();
  data.synthetic = true;
  job.Report("markers", 0.0);
  data.lab = io::ReadTake(file);
  if (!(data.lab.rate_hz > 0)) throw FormatError(file.string(), {}, "a marker rate > 0 (the file gives none)");
  // Never saved (synthetic): a record only so the take reads like any other.
  data.info.take_id = data.id;
  data.info.markers = data.id;
  data.info.rate_hz = data.lab.rate_hz;
  data.info.frames = data.lab.frame_count();
  data.info.extra["file"] = file.string();
  job.ThrowIfCancelled();
  prep::SessionContext context;
  context.session_dir = data.dir;
  try {
    context.layout = core::MarkerLayout::Load(core::DataFile("layouts/paper29.json"));
  } catch (const Error& error) {
    data.head_note = std::string("no layout to match: ") + error.what();
  }
  data.roles.assign(data.lab.marker_count(), core::MarkerRole::kOther);
  data.layout_index.assign(data.lab.marker_count(), -1);
  int references = 0, facial = 0;
  for (int m = 0; m < data.lab.marker_count(); ++m) {
    const int i = context.layout.Find(data.lab.marker_names[m]);
    data.layout_index[m] = i;
    if (i < 0) continue;
    data.roles[m] = context.layout.markers[i].role;
    references += data.roles[m] == core::MarkerRole::kReference;
    facial += data.roles[m] == core::MarkerRole::kFacial;
  }
  if (references < 3 || facial == 0) {
    if (data.head_note.empty())
      data.head_note = "the file's markers are not the paper29 face layout's (by name): lab frame only";
    std::fill(data.layout_index.begin(), data.layout_index.end(), -1);
    return data;
  }
  context.face_layout = true;
  data.own_layout = context.layout;
  AddHeadFrame(context, job, data);
  job.Report("done", 1.0);
  return data;
}

}  // namespace facecap::viewer

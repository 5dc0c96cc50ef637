#include "viewer/studio_context.h"

#include <algorithm>
#include <cmath>

#include <QUndoStack>

#include "acquisition/catalog/session_folder.h"
#include "core/error.h"
#include "viewer/background_job.h"
#include "prep/head_frame.h"
#include "viewer/error_report.h"
#include "viewer/unsaved_edits.h"

namespace facecap::viewer {

StudioContext::StudioContext(QObject* parent)
    : QObject(parent), undo_stack_(new QUndoStack(this)), unsaved_(new UnsavedEdits(this, undo_stack_)) {}

StudioContext::~StudioContext() {
  // The stack is cleared as it is destroyed: that must not look like the edits went away.
  unsaved_->Detach();
  for (BackgroundJob* job : {take_job_.data(), head_job_.data()})
    if (job) {
      job->Cancel();
      job->Wait();
    }
}

bool StudioContext::MayLeaveTake(const QString& action) {
  if (!take_ || undo_stack_->isClean() || !leave_guard_) return true;
  return leave_guard_(action);
}

QString StudioContext::EditsBlocked() const {
  if (saving_) return QStringLiteral("the take is being saved: edit again when the save has finished");
  if (loading_) return QStringLiteral("a take is being opened: edit when it is shown");
  return {};
}

bool StudioContext::PushEdit(QUndoCommand* command) {
  if (const QString blocked = EditsBlocked(); !blocked.isEmpty()) {
    delete command;
    emit Status("not done: " + blocked);
    return false;
  }
  undo_stack_->push(command);
  return true;
}

void StudioContext::Undo() {
  if (const QString blocked = EditsBlocked(); !blocked.isEmpty()) emit Status("not undone: " + blocked);
  else undo_stack_->undo();
}

void StudioContext::Redo() {
  if (const QString blocked = EditsBlocked(); !blocked.isEmpty()) emit Status("not redone: " + blocked);
  else undo_stack_->redo();
}

void StudioContext::SetSaving(bool saving) {
  if (saving == saving_) return;
  saving_ = saving;
  emit SavingChanged(saving);
}

bool StudioContext::OpenSession(const std::filesystem::path& dir) {
  if (!MayLeaveTake(QStringLiteral("opening the session %1").arg(QString::fromStdString(dir.string())))) return false;
  try {
    auto session = SessionDocument::Open(dir);
    CloseTake();
    session_ = std::move(session);
  } catch (...) {
    ReportError(nullptr, QStringLiteral("Cannot open session"),
                DescribeCurrentException(QString::fromStdString(dir.string())));
    return false;
  }
  for (const auto& problem : session_->problems()) emit Status(QString::fromStdString(problem));
  emit SessionOpened();
  return true;
}

bool StudioContext::UpdateSessionDetails(const acq::SessionDetails& details, QString* error) {
  if (!session_) return false;
  try {
    session_->SetInfo(acq::UpdateSessionDetails(session_->dir(), details));
  } catch (...) {
    const QString message = DescribeCurrentException(QString::fromStdString(session_->dir().string()));
    if (error)
      *error = message;
    else
      ReportError(nullptr, QStringLiteral("Cannot change the session's details"), message);
    return false;
  }
  emit SessionDetailsChanged();
  emit Status(QStringLiteral("session details saved to %1").arg(QString::fromStdString((session_->dir() / "session.json").string())));
  return true;
}

bool StudioContext::CreateSession(const std::filesystem::path& dir, const core::SessionInfo& info,
                                  const std::filesystem::path& prompt_file, QString* error) {
  if (!MayLeaveTake(QStringLiteral("creating the session %1").arg(QString::fromStdString(dir.string())))) {
    if (error) *error = QStringLiteral("Not created: the open take's unsaved changes were kept (Cancel).");
    return false;
  }
  try {
    acq::CreateSession(dir, info, prompt_file);
  } catch (...) {
    const QString message = DescribeCurrentException(QString::fromStdString(dir.string()));
    if (error)
      *error = message;
    else
      ReportError(nullptr, QStringLiteral("Cannot create the session"), message);
    return false;
  }
  if (!OpenSession(dir)) return false;
  emit Status(QStringLiteral("new session %1: record takes into it from the Recording panel").arg(QString::fromStdString(dir.string())));
  return true;
}

namespace {

struct OpenedTake {
  TakeData data;
  std::optional<TakeLabels> labels;
  std::optional<TakeAudio> audio;
  QString notes;
  std::vector<BaseFile> base;  // the files as they were read, for the crash journal
  JournalProbe journal;
};

}  // namespace

BackgroundJob* StudioContext::OpenTake(const std::string& take_id) {
  if (!session_) return nullptr;
  if (!MayLeaveTake(QStringLiteral("opening take %1").arg(QString::fromStdString(take_id)))) return nullptr;
  if (take_job_) take_job_->Cancel();
  if (head_job_) head_job_->Cancel();
  // The worker reads only the context, which stays alive and unchanged while the session is open
  // (opening another session cancels and waits for this job first, in CloseTake).
  const prep::SessionContext* context = &session_->context();
  const std::uint64_t generation = ++load_generation_;
  loading_ = true;
  auto* job = BackgroundJob::Start(this, QStringLiteral("open take %1").arg(QString::fromStdString(take_id)),
                                   [this, context, take_id, generation](const JobControl& control) -> std::function<void()> {
    auto opened = std::make_shared<OpenedTake>();
    opened->data = LoadTakeData(*context, take_id, {.head_frame = false}, control);
    QStringList notes;
    std::string note;
    try {
      opened->labels = TakeLabels::Load(*context, opened->data, &note);
    } catch (const std::exception& error) {
      note = std::string("labels not shown: ") + error.what();
    }
    if (!note.empty()) notes << QString::fromStdString(note);
    note.clear();
    control.ThrowIfCancelled();
    control.Report("audio", 0.8);
    try {
      opened->audio = LoadTakeAudio(*context, opened->data, &note);
    } catch (const std::exception& error) {
      note = std::string("audio not shown: ") + error.what();
    }
    if (!note.empty()) notes << QString::fromStdString(note);
    opened->notes = notes.join("; ");
    control.ThrowIfCancelled();
    // What the files held when they were read: a crash journal of this take must match it.
    opened->base = FingerprintFiles(context->session_dir, TakeBaseFiles(opened->data, opened->labels ? &*opened->labels : nullptr));
    opened->journal = ProbeEditJournal(opened->data.dir);
    control.ThrowIfCancelled();
    return [this, opened, generation] {
      if (generation != load_generation_) return;  // a newer open was asked for meanwhile
      loading_ = false;
      undo_stack_->clear();
      take_ = std::make_unique<TakeData>(std::move(opened->data));
      labels_ = std::move(opened->labels);
      audio_ = std::move(opened->audio);
      take_notes_ = opened->notes;
      frame_ = 0;
      const bool reselected = ReselectMarkerByName();
      ResetTimeRanges();
      emit TakeOpened();
      emit FrameChanged(frame_);
      if (reselected) emit MarkerSelected(selected_marker_);
      if (!take_notes_.isEmpty()) emit Status(take_notes_);
      unsaved_->TakeLoaded(std::move(opened->base), std::move(opened->journal));
      StartHeadFrame();
    };
  });
  take_job_ = job;
  connect(job, &BackgroundJob::Finished, this, [this, take_id, generation](bool ok, const QString& error) {
    if (!ok && generation == load_generation_) loading_ = false;
    if (ok || error == QStringLiteral("cancelled")) return;
    ReportError(nullptr, QStringLiteral("Cannot open take %1").arg(QString::fromStdString(take_id)), error);
    emit TakeFailed(error);
  });
  return job;
}

bool StudioContext::head_pending() const { return !head_job_.isNull(); }

void StudioContext::StartHeadFrame() {
  const prep::SessionContext& context = session_->context();
  if (!context.face_layout) {
    take_->head_note = "not a face layout: no head frame";
    return;
  }
  // The worker gets its own copy of the markers; edits made meanwhile are mapped afterwards.
  auto input = std::make_shared<prep::PrepTake>();
  input->id = take_->id;
  input->take_dir = take_->dir;
  input->lab = take_->lab;
  const std::string id = take_->id;
  const prep::SessionContext* session = &context;
  const std::uint64_t generation = ++head_generation_;
  head_job_ = BackgroundJob::Start(this, "head frame", [=, this](const JobControl& control) -> std::function<void()> {
    std::string note;
    try {
      prep::RunHeadFrame(*input, *session, prep::HeadFrameOptions{});
    } catch (const CancelledError&) {
      throw;
    } catch (const Error& error) {
      note = error.what();  // the lab view still works; the 3D view says why there is no head frame
    }
    control.ThrowIfCancelled();
    return [=, this] {
      if (!take_ || take_->id != id || generation != head_generation_) return;  // an older job's result
      // No longer pending for those who react to HeadFrameReady (the job object goes later).
      head_job_ = nullptr;
      take_->head_note = note;
      if (input->head) {
        take_->head = std::move(input->head);
        take_->head_pose = std::move(input->head_pose);
        for (int m = 0; m < take_->lab.marker_count(); ++m)
          for (const SampleRun& run : FlagRuns(take_->lab, m, core::kEdited | core::kFilled))
            take_->UpdateHead(m, run.first, run.end());
      }
      emit HeadFrameReady();
    };
  });
}

BackgroundJob* StudioContext::OpenTakeFile(const std::filesystem::path& file) {
  if (!MayLeaveTake(QStringLiteral("opening %1").arg(QString::fromStdString(file.string())))) return nullptr;
  if (take_job_) take_job_->Cancel();
  if (head_job_) head_job_->Cancel();
  const std::uint64_t generation = ++load_generation_;
  loading_ = true;
  auto* job = BackgroundJob::Start(this, QStringLiteral("open %1").arg(QString::fromStdString(file.string())),
                                   [this, file, generation](const JobControl& control) -> std::function<void()> {
    auto data = std::make_shared<TakeData>(LoadTakeFile(file, control));
    control.ThrowIfCancelled();
    return [this, data, generation] {
      if (generation != load_generation_) return;
      loading_ = false;
      QString note = QStringLiteral("%1 opened on its own (no session: no labels or audio)").arg(QString::fromStdString(data->id));
      if (!data->HasHead()) note += QStringLiteral("; ") + QString::fromStdString(data->head_note);
      ShowTake(std::move(*data), std::nullopt, std::nullopt, note);
    };
  });
  take_job_ = job;
  connect(job, &BackgroundJob::Finished, this, [this, file, generation](bool ok, const QString& error) {
    if (!ok && generation == load_generation_) loading_ = false;
    if (ok || error == QStringLiteral("cancelled")) return;
    ReportError(nullptr, QStringLiteral("Cannot open %1").arg(QString::fromStdString(file.string())), error);
    emit TakeFailed(error);
  });
  return job;
}

bool StudioContext::ShowTake(TakeData take, std::optional<TakeLabels> labels, std::optional<TakeAudio> audio,
                             const QString& notes) {
  if (!MayLeaveTake(QStringLiteral("showing %1").arg(QString::fromStdString(take.id)))) return false;
  for (BackgroundJob* job : {take_job_.data(), head_job_.data()})
    if (job) {  // (a continuation's own job has already ended: Wait returns at once)
      job->Cancel();
      job->Wait();
    }
  ++load_generation_;
  loading_ = false;
  undo_stack_->clear();
  take_ = std::make_unique<TakeData>(std::move(take));
  labels_ = std::move(labels);
  audio_ = std::move(audio);
  take_notes_ = notes;
  frame_ = 0;
  const bool reselected = ReselectMarkerByName();
  ResetTimeRanges();
  emit TakeOpened();
  emit FrameChanged(frame_);
  if (reselected) emit MarkerSelected(selected_marker_);
  if (!take_notes_.isEmpty()) emit Status(take_notes_);
  unsaved_->TakeLoaded({}, {});
  if (take_->HasHead()) emit HeadFrameReady();
  return true;
}

void StudioContext::ReplaceTakeData(TakeData take) {
  if (!take_) return;
  take.info = std::move(take_->info);
  take_ = std::make_unique<TakeData>(std::move(take));
  frame_ = std::clamp<std::int64_t>(frame_, 0, std::max<std::int64_t>(take_->frames() - 1, 0));
  ResetTimeRanges();
  emit TakeOpened();
  emit FrameChanged(frame_);
  if (take_->HasHead()) emit HeadFrameReady();
}

void StudioContext::CloseTake() {
  for (BackgroundJob* job : {take_job_.data(), head_job_.data()})
    if (job) {
      job->Cancel();
      job->Wait();
    }
  ++load_generation_;  // a load that finished meanwhile must not install its take now
  loading_ = false;
  undo_stack_->clear();
  const bool had = take_ != nullptr;
  take_.reset();
  labels_.reset();
  audio_.reset();
  take_notes_.clear();
  frame_ = 0;
  ResetTimeRanges();
  if (had) emit TakeClosed();
}

double StudioContext::duration_s() const { return take_ ? take_->lab.duration_s() : 0.0; }

void StudioContext::ResetTimeRanges() {
  view_range_ = {0.0, duration_s()};
  time_selection_ = {};
}

void StudioContext::SetViewRange(double t0_s, double t1_s) {
  if (!take_ || !std::isfinite(t0_s) || !std::isfinite(t1_s)) return;
  const double d = duration_s();
  constexpr double kNarrowest_s = 0.05;
  const double width = std::clamp(t1_s - t0_s, kNarrowest_s, std::max(d, kNarrowest_s));
  TimeRange range;
  range.t0_s = std::clamp(t0_s, 0.0, std::max(0.0, d - width));
  range.t1_s = range.t0_s + width;
  if (range == view_range_) return;
  view_range_ = range;
  emit ViewRangeChanged();
}

void StudioContext::SetTimeSelection(double t0_s, double t1_s) {
  TimeRange range;
  if (take_ && std::isfinite(t0_s) && std::isfinite(t1_s)) {
    const double d = duration_s();
    range = {std::clamp(std::min(t0_s, t1_s), 0.0, d), std::clamp(std::max(t0_s, t1_s), 0.0, d)};
    if (range.empty()) range = {};
  }
  if (range == time_selection_) return;
  time_selection_ = range;
  emit TimeSelectionChanged();
}

double StudioContext::time_s() const { return take_ && take_->rate_hz() > 0 ? frame_ / take_->rate_hz() : 0.0; }

void StudioContext::SetFrame(std::int64_t frame) {
  if (!take_) return;
  frame = std::clamp<std::int64_t>(frame, 0, std::max<std::int64_t>(take_->frames() - 1, 0));
  if (frame == frame_) return;
  frame_ = frame;
  emit FrameChanged(frame_);
}

void StudioContext::SelectMarker(int marker) {
  if (take_ && marker >= take_->lab.marker_count()) marker = -1;
  // Without a take there is no name to keep: the row is kept as before.
  selected_marker_name_ = take_ && marker >= 0 ? take_->lab.marker_names[marker] : std::string();
  if (marker == selected_marker_) return;
  selected_marker_ = marker;
  emit MarkerSelected(marker);
}

bool StudioContext::ReselectMarkerByName() {
  // Set before TakeOpened, which every view answers by reading selected_marker().
  const int before = selected_marker_;
  if (!selected_marker_name_.empty()) selected_marker_ = take_->lab.FindMarker(selected_marker_name_);
  else if (selected_marker_ >= take_->lab.marker_count()) selected_marker_ = -1;
  return selected_marker_ != before;
}

void StudioContext::SetCoordinates(CoordinateFrame coordinates) {
  if (coordinates == coordinates_) return;
  coordinates_ = coordinates;
  emit CoordinatesChanged();
}

void StudioContext::NotifyTakeEdited() { emit TakeEdited(); }
void StudioContext::NotifyLabelsEdited() { emit LabelsEdited(); }

void StudioContext::SetSelectedTakes(std::vector<std::string> take_ids) {
  if (take_ids == selected_takes_) return;
  selected_takes_ = std::move(take_ids);
  emit TakeSelectionChanged();
}

}  // namespace facecap::viewer

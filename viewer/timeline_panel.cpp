#include "viewer/timeline_panel.h"

#include <cmath>

#include <QComboBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QShortcut>
#include <QSlider>
#include <QSpinBox>
#include <QStyle>
#include <QUndoStack>
#include <QVBoxLayout>

#include "viewer/audio_playback.h"
#include "viewer/error_report.h"
#include "viewer/playback_clock.h"
#include "viewer/studio_context.h"
#include "viewer/take_edits.h"
#include "viewer/timeline_tracks.h"

namespace facecap::viewer {

TimelinePanel::TimelinePanel(StudioContext* context, QWidget* parent)
    : QWidget(parent),
      context_(context),
      clock_(new PlaybackClock(this)),
      audio_(new AudioPlayback(this)),
      tracks_(new TimelineTracks(context, this)) {
  setObjectName("timeline");
  auto button = [this](QStyle::StandardPixmap icon, const QString& tip, const char* name) {
    auto* b = new QPushButton(style()->standardIcon(icon), QString(), this);
    b->setToolTip(tip);
    b->setObjectName(name);
    return b;
  };
  auto* start = button(QStyle::SP_MediaSkipBackward, "First frame (Home)", "first_frame");
  auto* back = button(QStyle::SP_MediaSeekBackward, "Previous frame (←)", "step_back");
  play_ = button(QStyle::SP_MediaPlay, "Play / pause (Space)", "play");
  auto* forward = button(QStyle::SP_MediaSeekForward, "Next frame (→)", "step_forward");
  auto* end = button(QStyle::SP_MediaSkipForward, "Last frame (End)", "last_frame");
  play_selection_ = new QPushButton("▶ Selection", this);
  play_selection_->setObjectName("play_selection");
  play_selection_->setToolTip("Play the time selection, or the view when nothing is selected (Tab in the tracks, Shift+Space)");
  speed_ = new QComboBox(this);
  speed_->setObjectName("speed");
  for (double s : {0.1, 0.25, 0.5, 1.0, 1.5, 2.0, 4.0}) speed_->addItem(QString("%1×").arg(s), s);
  speed_->setCurrentIndex(3);
  frame_ = new QSpinBox(this);
  frame_->setObjectName("frame");
  frame_->setRange(0, 0);
  frame_->setKeyboardTracking(false);
  time_ = new QLabel("0.000 s", this);
  time_->setMinimumWidth(120);
  slider_ = new QSlider(Qt::Horizontal, this);
  slider_->setObjectName("scrub");
  slider_->setRange(0, 0);
  mute_ = new QPushButton(style()->standardIcon(QStyle::SP_MediaVolume), QString(), this);
  mute_->setObjectName("mute");
  mute_->setToolTip("Mute the take's speech");
  mute_->setCheckable(true);
  audio_note_ = new QLabel(this);
  audio_note_->setObjectName("audio_note");
  audio_note_->setStyleSheet("color: gray");
  source_ = new QLabel(this);
  source_->setObjectName("timeline_sources");
  source_->setStyleSheet("color: gray");
  // A long note ("no labels: looked for …" and its paths) wraps inside the width it is given and
  // never widens the window (Ignored: no minimum width from the text); the tooltip has it whole.
  source_->setWordWrap(true);
  source_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);

  auto* bar = new QHBoxLayout;
  bar->setContentsMargins(4, 2, 4, 2);
  for (QWidget* w : {static_cast<QWidget*>(start), static_cast<QWidget*>(back), static_cast<QWidget*>(play_),
                     static_cast<QWidget*>(forward), static_cast<QWidget*>(end), static_cast<QWidget*>(play_selection_), static_cast<QWidget*>(speed_),
                     static_cast<QWidget*>(frame_), static_cast<QWidget*>(time_)})
    bar->addWidget(w);
  bar->addWidget(slider_, 1);
  bar->addWidget(mute_);
  bar->addWidget(audio_note_);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->setSpacing(0);
  layout->addLayout(bar);
  layout->addWidget(tracks_, 1);
  layout->addWidget(source_);

  connect(start, &QPushButton::clicked, this, &TimelinePanel::FirstFrame);
  connect(end, &QPushButton::clicked, this, &TimelinePanel::LastFrame);
  connect(back, &QPushButton::clicked, this, [this] { Step(-1); });
  connect(forward, &QPushButton::clicked, this, [this] { Step(1); });
  connect(play_, &QPushButton::clicked, this, [this] { clock_->playing() ? Pause() : Play(); });
  connect(speed_, &QComboBox::currentIndexChanged, this, [this] {
    clock_->SetSpeed(speed_->currentData().toDouble());
    SyncAudio();  // the audio follows the new speed from the frame shown now
  });
  connect(slider_, &QSlider::sliderPressed, this, &TimelinePanel::Pause);  // scrubbing stops playback and audio
  connect(slider_, &QSlider::valueChanged, this, [this](int value) { context_->SetFrame(value); });
  connect(mute_, &QPushButton::toggled, this, [this](bool muted) {
    audio_->SetMuted(muted);
    mute_->setIcon(style()->standardIcon(muted ? QStyle::SP_MediaVolumeMuted : QStyle::SP_MediaVolume));
    SyncAudio();
  });
  connect(audio_, &AudioPlayback::StateChanged, this, &TimelinePanel::ShowAudioState);
  connect(clock_, &PlaybackClock::FrameDue, this, [this](std::int64_t frame) {
    if (frame < last_played_frame_) SyncAudio();  // looped to the start
    last_played_frame_ = frame;
    const TakeData* take = context_->take();
    if (selection_end_s_ >= 0 && take && frame / take->rate_hz() >= selection_end_s_) Pause();  // the selection's end
  });
  connect(play_selection_, &QPushButton::clicked, this, &TimelinePanel::PlaySelection);
  connect(frame_, &QSpinBox::valueChanged, this, [this](int value) { context_->SetFrame(value); });
  connect(clock_, &PlaybackClock::FrameDue, context_, &StudioContext::SetFrame);
  connect(clock_, &PlaybackClock::PlayingChanged, this, [this](bool playing) {
    play_->setIcon(style()->standardIcon(playing ? QStyle::SP_MediaPause : QStyle::SP_MediaPlay));
    last_played_frame_ = -1;
    SyncAudio();
  });
  connect(tracks_, &TimelineTracks::FrameRequested, this, [this](std::int64_t frame) {
    Pause();
    context_->SetFrame(frame);
  });
  connect(tracks_, &TimelineTracks::BoundaryMoved, this, &TimelinePanel::MoveBoundary);
  connect(tracks_, &TimelineTracks::LabelEdited, this, &TimelinePanel::EditLabel);
  connect(tracks_, &TimelineTracks::BoundaryAdded, this, &TimelinePanel::AddBoundary);
  connect(tracks_, &TimelineTracks::BoundaryRemoved, this, &TimelinePanel::RemoveBoundary);
  connect(tracks_, &TimelineTracks::TierInserted, this, [this](int position, const QString& name, bool point) {
    InsertTier(position, name, point ? core::TierKind::kPoint : core::TierKind::kInterval);
  });
  connect(tracks_, &TimelineTracks::TierRemoved, this, &TimelinePanel::RemoveTier);
  connect(tracks_, &TimelineTracks::TierRenamed, this, &TimelinePanel::RenameTier);
  connect(tracks_, &TimelineTracks::PointAdded, this, &TimelinePanel::AddPoint);
  connect(tracks_, &TimelineTracks::PointRemoved, this, &TimelinePanel::RemovePoint);
  connect(tracks_, &TimelineTracks::PointMoved, this, &TimelinePanel::MovePoint);
  connect(tracks_, &TimelineTracks::PointLabelEdited, this, &TimelinePanel::EditPointLabel);
  connect(tracks_, &TimelineTracks::PlaySelectionRequested, this, &TimelinePanel::PlaySelection);
  connect(context_, &StudioContext::TakeOpened, this, &TimelinePanel::OnTakeOpened);
  connect(context_, &StudioContext::TakeClosed, this, &TimelinePanel::OnTakeOpened);
  connect(context_, &StudioContext::FrameChanged, this, &TimelinePanel::OnFrameChanged);
  connect(context_, &StudioContext::LabelsEdited, this, &TimelinePanel::OnTakeOpened);

  // Keyboard transport, active anywhere in the window except text fields.
  auto shortcut = [this](QKeySequence key, auto slot) {
    auto* s = new QShortcut(key, window() ? window() : this);
    s->setContext(Qt::WindowShortcut);
    connect(s, &QShortcut::activated, this, slot);
  };
  shortcut(QKeySequence(Qt::Key_Space), [this] { clock_->playing() ? Pause() : Play(); });
  shortcut(QKeySequence(Qt::ShiftModifier | Qt::Key_Space), [this] { clock_->playing() ? Pause() : PlaySelection(); });
  shortcut(QKeySequence(Qt::Key_Left), [this] { Step(-1); });
  shortcut(QKeySequence(Qt::Key_Right), [this] { Step(1); });
  // As the first/last buttons' tooltips say (a focused text or spin box keeps Home/End for itself).
  shortcut(QKeySequence(Qt::Key_Home), [this] { FirstFrame(); });
  shortcut(QKeySequence(Qt::Key_End), [this] { LastFrame(); });
  ShowAudioState();
}

void TimelinePanel::SyncAudio() {
  const TakeData* take = context_->take();
  if (!clock_->playing() || !take) return audio_->Stop();
  if (selection_end_s_ >= 0) {
    // From the selection's exact start, then (a speed change) from the frame shown, to its end.
    const double from = selection_start_pending_ ? selection_t0_s_ : clock_->CurrentFrame() / take->rate_hz();
    selection_start_pending_ = false;
    audio_->PlayRange(from, selection_end_s_, clock_->speed());
    return;
  }
  audio_->Start(clock_->CurrentFrame(), take->rate_hz(), clock_->speed());
}

void TimelinePanel::PlaySelection() {
  const TakeData* take = context_->take();
  if (!take) return;
  Pause();
  StudioContext::TimeRange range = context_->time_selection();
  if (range.empty()) range = context_->view_range();
  if (range.empty()) return;
  selection_t0_s_ = range.t0_s;
  selection_end_s_ = range.t1_s;
  selection_start_pending_ = true;
  clock_->Play(static_cast<std::int64_t>(std::floor(range.t0_s * take->rate_hz() + 0.5)));
  if (!clock_->playing()) selection_end_s_ = -1.0;
}

void TimelinePanel::ShowAudioState() {
  audio_note_->setText(audio_->note());
  mute_->setEnabled(audio_->device_available() && audio_->has_speech());
}

void TimelinePanel::SetSpeed(double speed) {
  const int index = speed_->findData(speed);
  if (index >= 0) speed_->setCurrentIndex(index);
  else clock_->SetSpeed(speed);
}

void TimelinePanel::Play() {
  selection_end_s_ = -1.0;
  if (context_->take()) clock_->Play(context_->frame());
}

void TimelinePanel::Pause() {
  selection_end_s_ = -1.0;
  clock_->Pause();
}

void TimelinePanel::FirstFrame() {
  Pause();
  context_->SetFrame(0);
}

void TimelinePanel::LastFrame() {
  Pause();
  if (context_->take()) context_->SetFrame(context_->take()->frames() - 1);
}

void TimelinePanel::Step(int frames) {
  Pause();
  context_->SetFrame(context_->frame() + frames);
}

void TimelinePanel::OnTakeOpened() {
  const TakeData* take = context_->take();
  const std::int64_t frames = take ? take->frames() : 0;
  if (take) clock_->SetTake(take->rate_hz(), frames);
  const TakeAudio* take_audio = context_->audio();
  audio_->SetSpeech(take_audio ? take_audio->speech : nullptr);
  const int last = static_cast<int>(std::max<std::int64_t>(frames - 1, 0));
  {
    const QSignalBlocker a(slider_), b(frame_);
    slider_->setRange(0, last);
    frame_->setRange(0, last);
  }
  QStringList sources;
  if (const TakeLabels* labels = context_->labels()) sources << "labels: " + QString::fromStdString(labels->source().origin);
  if (const TakeAudio* audio = context_->audio()) sources << "audio: " + QString::fromStdString(audio->source);
  if (!context_->take_notes().isEmpty()) sources << context_->take_notes();
  source_->setText(sources.join("  ·  "));
  source_->setToolTip(sources.join("\n"));
  OnFrameChanged();
}

void TimelinePanel::OnFrameChanged() {
  const TakeData* take = context_->take();
  const auto frame = static_cast<int>(context_->frame());
  const QSignalBlocker a(slider_), b(frame_);
  slider_->setValue(frame);
  frame_->setValue(frame);
  time_->setText(take ? QString("%1 s / %2 s").arg(context_->time_s(), 0, 'f', 3).arg(take->lab.duration_s(), 0, 'f', 2)
                      : QString());
}

bool TimelinePanel::PushLabelEdit(const std::function<LabelEdit(const TakeLabels&)>& plan, const QString& failure) {
  TakeLabels* labels = context_->labels();
  if (!labels) return false;
  try {
    const LabelEdit edit = plan(*labels);
    return context_->PushEdit(new LabelEditCommand(context_, edit, DescribeLabelEdit(edit)));
  } catch (...) {
    ReportError(this, failure, DescribeCurrentException());
    return false;
  }
}

void TimelinePanel::MoveBoundary(const QString& tier, int index, double t_s) {
  PushLabelEdit([&](const TakeLabels& labels) { return labels.PlanBoundaryMove(tier.toStdString(), index, t_s); },
                "Cannot move the boundary");
}

void TimelinePanel::EditLabel(const QString& tier, int index, const QString& label) {
  PushLabelEdit([&](const TakeLabels& labels) { return labels.PlanLabel(tier.toStdString(), index, label.toStdString()); },
                "Cannot change the label");
}

bool TimelinePanel::AddBoundary(const QString& tier, double t_s) {
  return PushLabelEdit([&](const TakeLabels& labels) { return labels.PlanAddBoundary(tier.toStdString(), t_s); },
                       "Cannot add the boundary");
}

bool TimelinePanel::RemoveBoundary(const QString& tier, int index) {
  return PushLabelEdit([&](const TakeLabels& labels) { return labels.PlanRemoveBoundary(tier.toStdString(), index); },
                       "Cannot remove the boundary");
}

bool TimelinePanel::InsertTier(int file_position, const QString& name, core::TierKind kind) {
  return PushLabelEdit([&](const TakeLabels& labels) { return labels.PlanInsertTier(file_position, name.toStdString(), kind); },
                       "Cannot insert the tier");
}

bool TimelinePanel::RemoveTier(const QString& tier) {
  return PushLabelEdit([&](const TakeLabels& labels) { return labels.PlanRemoveTier(tier.toStdString()); }, "Cannot remove the tier");
}

bool TimelinePanel::RenameTier(const QString& tier, const QString& new_name) {
  return PushLabelEdit([&](const TakeLabels& labels) { return labels.PlanRenameTier(tier.toStdString(), new_name.toStdString()); },
                       "Cannot rename the tier");
}

bool TimelinePanel::AddPoint(const QString& tier, double t_s, const QString& label) {
  return PushLabelEdit([&](const TakeLabels& labels) { return labels.PlanAddPoint(tier.toStdString(), t_s, label.toStdString()); },
                       "Cannot add the point");
}

bool TimelinePanel::RemovePoint(const QString& tier, int index) {
  return PushLabelEdit([&](const TakeLabels& labels) { return labels.PlanRemovePoint(tier.toStdString(), index); },
                       "Cannot remove the point");
}

bool TimelinePanel::MovePoint(const QString& tier, int index, double t_s) {
  return PushLabelEdit([&](const TakeLabels& labels) { return labels.PlanMovePoint(tier.toStdString(), index, t_s); },
                       "Cannot move the point");
}

bool TimelinePanel::EditPointLabel(const QString& tier, int index, const QString& label) {
  return PushLabelEdit([&](const TakeLabels& labels) { return labels.PlanPointLabel(tier.toStdString(), index, label.toStdString()); },
                       "Cannot change the point's label");
}

}  // namespace facecap::viewer

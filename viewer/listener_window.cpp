#include "viewer/listener_window.h"

#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QVBoxLayout>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "render/video_probe.h"
#include "viewer/audio_playback.h"
#include "viewer/error_report.h"
#include "viewer/playback_clock.h"
#include "viewer/waveform.h"

namespace facecap::viewer {

ListenerWindow::ListenerWindow(const std::filesystem::path& exp, const std::string& listener, QWidget* parent)
    : QWidget(parent),
      session_(std::make_unique<experiment::ListenerSession>(exp, listener)),
      clock_(new PlaybackClock(this)),
      audio_(new AudioPlayback(this)),
      title_(new QLabel(this)),
      picture_(new QLabel(this)),
      status_(new QLabel(this)),
      replay_(new QPushButton("Play again", this)) {
  setWindowTitle(QString("facecap listening test — listener %1").arg(QString::fromStdString(listener)));
  title_->setObjectName("trial");
  picture_->setObjectName("stimulus");
  picture_->setAlignment(Qt::AlignCenter);
  const auto& design = session_->experiment().design;
  picture_->setMinimumSize(design.width, design.height);
  status_->setObjectName("status");
  replay_->setObjectName("replay");
  replay_->setVisible(session_->replay_allowed());

  auto* layout = new QVBoxLayout(this);
  layout->addWidget(title_);
  layout->addWidget(picture_, 1);
  auto* question = new QLabel("Which emotion did the face show?", this);
  layout->addWidget(question);
  auto* buttons = new QHBoxLayout;
  for (const auto& category : session_->categories()) {
    auto* button = new QPushButton(QString::fromStdString(category), this);
    button->setObjectName(QString::fromStdString("answer_" + category));
    const QString name = QString::fromStdString(category);
    connect(button, &QPushButton::clicked, this, [this, name] { Choose(name); });
    buttons->addWidget(button);
    answer_buttons_.push_back(button);
  }
  layout->addLayout(buttons);
  auto* bottom = new QHBoxLayout;
  bottom->addWidget(replay_);
  bottom->addWidget(status_, 1);
  layout->addLayout(bottom);

  connect(clock_, &PlaybackClock::FrameDue, this, &ListenerWindow::ShowFrame);
  connect(clock_, &PlaybackClock::PlayingChanged, this, [this](bool playing) {
    if (!playing && playing_) PlaybackEnded();
  });
  connect(replay_, &QPushButton::clicked, this, [this] {
    if (answering_ && !playing_ && session_->replay_allowed()) Play();
  });
  // From the event loop, so a caller can connect to the signals first.
  QMetaObject::invokeMethod(this, [this] { LoadCurrent(); }, Qt::QueuedConnection);
}

ListenerWindow::~ListenerWindow() = default;

void ListenerWindow::LoadCurrent() {
  answering_ = false;
  playings_ = 0;
  frames_.clear();
  if (session_->finished()) {
    title_->setText(QString("All %1 trials answered — thank you.").arg(session_->trial_count()));
    status_->setText(QString::fromStdString("Answers: " + session_->exp().string() + "/answers/" + session_->listener() + ".csv"));
    picture_->clear();
    UpdateButtons();
    emit SessionFinished();
    return;
  }
  const experiment::Stimulus& stimulus = session_->current();
  title_->setText(QString("Trial %1 of %2").arg(trial()).arg(session_->trial_count()));
  try {
    // The whole stimulus is decoded before it plays, so playback never waits on the decoder
    // (a stimulus is seconds long: frames × width × height × 3 bytes).
    const render::VideoInfo info = render::ProbeVideo(session_->VideoPath(stimulus), [this](std::int64_t, const render::RgbImage& rgb) {
      frames_.push_back(QImage(rgb.pixels.data(), rgb.width, rgb.height, rgb.width * 3, QImage::Format_RGB888).copy());
    });
    fps_ = info.fps > 0 ? info.fps : stimulus.fps;
    std::shared_ptr<const SpeechPcm> speech;
    if (!stimulus.audio.empty()) {
      const core::AudioTrack audio = io::ReadAudio(session_->AudioPath(stimulus));
      speech = MakeSpeechPcm(audio.samples.data(), audio.frame_count(), audio.channel_count(), audio.rate_hz, 0.0);
    }
    audio_->SetSpeech(speech);
  } catch (const Error& error) {
    ReportError(this, "Cannot play the stimulus", QString::fromStdString(error.what()));
    status_->setText(QString::fromStdString(std::string("cannot play ") + stimulus.video + ": " + error.what()));
    UpdateButtons();
    return;
  }
  if (frames_.empty()) {
    status_->setText(QString::fromStdString(stimulus.video + " has no pictures"));
    UpdateButtons();
    return;
  }
  Play();
}

void ListenerWindow::Play() {
  playing_ = true;
  ++playings_;
  status_->setText(playings_ == 1 ? "Watch and listen…" : "Playing again…");
  UpdateButtons();
  clock_->SetTake(fps_, static_cast<std::int64_t>(frames_.size()));
  audio_->Start(0, fps_, 1.0);
  clock_->Play(0);
}

void ListenerWindow::ShowFrame(std::int64_t frame) {
  if (frame < 0 || frame >= static_cast<std::int64_t>(frames_.size())) return;
  shown_ = frames_[static_cast<std::size_t>(frame)];
  picture_->setPixmap(QPixmap::fromImage(shown_));
}

void ListenerWindow::PlaybackEnded() {
  playing_ = false;
  audio_->Stop();
  if (!answering_) {
    answering_ = true;
    since_end_.start();
    emit AnswersOpen();
  }
  status_->setText(session_->replay_allowed() ? "Choose the emotion (or play it again)." : "Choose the emotion.");
  UpdateButtons();
}

void ListenerWindow::Choose(const QString& category) {
  if (!answering_ || session_->finished()) return;
  const int answered_trial = trial();
  const double seconds = static_cast<double>(since_end_.nsecsElapsed()) * 1e-9;
  clock_->Pause();
  audio_->Stop();
  playing_ = false;
  try {
    session_->Answer(category.toStdString(), seconds, playings_ - 1);
  } catch (const Error& error) {
    // Nothing was counted: the listener can answer again once the disk is back.
    ReportError(this, "Cannot save the answer", QString::fromStdString(error.what()));
    return;
  }
  emit AnswerRecorded(answered_trial, category);
  LoadCurrent();
}

void ListenerWindow::UpdateButtons() {
  const bool open = answering_ && !session_->finished();
  for (auto* button : answer_buttons_) button->setEnabled(open);
  replay_->setEnabled(open && !playing_ && session_->replay_allowed());
}

}  // namespace facecap::viewer

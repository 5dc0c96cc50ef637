#include "viewer/recording_panel.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <QCheckBox>
#include <QFileDialog>
#include <QComboBox>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QPushButton>
#include <QVBoxLayout>

#include "core/emotion.h"
#include "viewer/background_job.h"
#include "viewer/error_report.h"
#include "viewer/marker_scene.h"
#include "viewer/source_finder.h"
#include "viewer/studio_context.h"
#include "viewer/vtk_gl_widget.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

constexpr const char* kNoAudio = "none";

// The live stream drawn with the same scene as the 3D view, over a one-frame take.
class LiveView : public VtkGlWidget {
 public:
  explicit LiveView(QWidget* parent) : VtkGlWidget(parent), scene_(renderer()) { setMinimumHeight(180); }
  void SetStream(const QStringList& names, double rate_hz, const core::MarkerLayout& layout) {
    std::vector<std::string> list;
    for (const QString& n : names) list.push_back(n.toStdString());
    take_ = TakeData{};
    take_.lab = core::Take(list, 1, rate_hz);
    take_.roles.assign(list.size(), core::MarkerRole::kOther);
    take_.layout_index.assign(list.size(), -1);
    for (std::size_t m = 0; m < list.size(); ++m)
      if (const int i = layout.Find(list[m]); i >= 0) {
        take_.layout_index[m] = i;
        take_.roles[m] = layout.markers[i].role;
      }
    scene_.SetTake(&take_, &layout);
    camera_set_ = false;
  }
  void Show(const QVector<float>& positions) {
    const int markers = take_.lab.marker_count();
    if (markers == 0 || positions.size() < 3 * markers) return;
    for (int m = 0; m < markers; ++m) {
      take_.lab.Position(0, m) = Eigen::Vector3f(positions[3 * m], positions[3 * m + 1], positions[3 * m + 2]);
      take_.lab.flags(0, m) = std::isfinite(positions[3 * m]) ? core::kMeasured : 0;
    }
    ComputeFramePoints(take_, 0, CoordinateFrame::kLab, points_);
    SceneOptions options;
    options.axes = false;
    scene_.Update(points_, -1, options);
    if (!camera_set_) {
      scene_.ResetCamera(points_);
      camera_set_ = true;
    }
    update();
  }

 private:
  TakeData take_;
  MarkerScene scene_;
  FramePoints points_;
  bool camera_set_ = false;
};

RecordingPanel::RecordingPanel(StudioContext* context, QWidget* parent)
    : QWidget(parent), context_(context), worker_(new RecordingWorker(this)) {
  setObjectName("recording_panel");
  url_ = new QComboBox(this);
  url_->setObjectName("source_url");
  url_->setEditable(true);
  url_->addItems({"qtm://127.0.0.1:22223", "replay:///path/to/markers.c3d?speed=1", "usb://0483:5740"});
  url_->setToolTip("qtm://HOST[:PORT] (QTM or `facecap tracker-sim`), replay://FILE[?speed=X], usb://VID:PID");
  connect_ = new QPushButton("Connect", this);
  connect_->setObjectName("connect_source");
  serve_ = new QPushButton("Emulate tracker…", this);
  serve_->setToolTip("Serve a session's takes through an emulated QTM tracker in this process");
  finder_ = new SourceFinder(this);
  audio_ = new QComboBox(this);
  audio_->setObjectName("audio_source");
  audio_->setEditable(true);
  audio_->addItems({kNoAudio, "pulse://default"});
  audio_->setToolTip("Audio recorded beside the markers into each take (speech and the tracker's sync signal, in the "
                     "channels session.json names): pulse://SOURCE, or none. \"Audio inputs\" lists them.");
  audio_server_ = new QLineEdit(this);
  audio_server_->setObjectName("audio_server");
  audio_server_->setPlaceholderText("sound server (default)");
  audio_server_->setToolTip("PulseAudio server of the audio input, e.g. unix:/run/user/1000/pulse/native; empty = yours");
  drive_ = new QCheckBox("Drive captures (master)", this);
  drive_->setObjectName("drive_captures");
  drive_->setToolTip("qtm:// sources: Record sends TakeControl, New, Start and Stop sends Stop, so the tracker's "
                     "captures are the takes (QTM master mode)");
  status_ = new QLabel("not connected", this);
  status_->setObjectName("source_status");
  // The status changes several times a second: its text must not set the panel's width, or every
  // longer line widened the panel and resized the live 3D view (a new VTK framebuffer each time,
  // 50–60 ms of UI-thread CPU in software GL, bench_studio_stalls). Cut at the panel's edge; the
  // whole line is in the tooltip.
  status_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);
  status_->setMinimumWidth(0);
  live_ = new LiveView(this);
  prompt_ = new QComboBox(this);
  prompt_->setObjectName("prompt");
  emotion_ = new QComboBox(this);
  emotion_->setObjectName("emotion");
  for (core::Emotion e : core::kAllEmotions) emotion_->addItem(core::ToString(e));
  prompt_label_ = new QLabel(this);
  prompt_label_->setObjectName("prompt_text");
  prompt_label_->setWordWrap(true);
  prompt_label_->setAlignment(Qt::AlignCenter);
  QFont big = prompt_label_->font();
  big.setPointSize(24);
  big.setBold(true);
  prompt_label_->setFont(big);
  emotion_label_ = new QLabel(this);
  emotion_label_->setAlignment(Qt::AlignCenter);
  QFont emotion_font = big;
  emotion_font.setPointSize(18);
  emotion_label_->setFont(emotion_font);
  start_ = new QPushButton("● Record", this);
  start_->setObjectName("start_take");
  stop_ = new QPushButton("■ Stop", this);
  stop_->setObjectName("stop_take");
  retake_ = new QPushButton("↻ Retake", this);
  advance_ = new QCheckBox("advance to the next prompt", this);
  advance_->setChecked(true);
  log_ = new QListWidget(this);
  log_->setObjectName("recorded_takes");

  auto* source_row = new QHBoxLayout;
  source_row->addWidget(url_, 1);
  source_row->addWidget(connect_);
  source_row->addWidget(serve_);
  auto* audio_row = new QHBoxLayout;
  audio_row->addWidget(new QLabel("Audio", this));
  audio_row->addWidget(audio_, 2);
  audio_row->addWidget(audio_server_, 1);
  auto* finder_row = new QHBoxLayout;
  finder_row->addWidget(finder_, 1);
  finder_row->addWidget(drive_, 0, Qt::AlignTop);
  auto* prompt_row = new QHBoxLayout;
  prompt_row->addWidget(prompt_, 1);
  prompt_row->addWidget(emotion_);
  auto* buttons = new QHBoxLayout;
  buttons->addWidget(start_);
  buttons->addWidget(stop_);
  buttons->addWidget(retake_);
  buttons->addWidget(advance_);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(source_row);
  layout->addLayout(audio_row);
  layout->addLayout(finder_row);
  layout->addWidget(status_);
  layout->addWidget(live_, 2);
  layout->addLayout(prompt_row);
  layout->addWidget(emotion_label_);
  layout->addWidget(prompt_label_, 1);
  layout->addLayout(buttons);
  layout->addWidget(log_, 1);
  stop_->setEnabled(false);

  connect(connect_, &QPushButton::clicked, this, [this] { worker_->connected() ? DisconnectSource() : (void)ConnectSource(); });
  connect(serve_, &QPushButton::clicked, this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, "Session to serve through the emulated tracker");
    if (!dir.isEmpty()) ServeSession(dir.toStdString());
  });
  connect(finder_, &SourceFinder::SourceChosen, this, [this](const QString& url) { url_->setEditText(url); });
  connect(finder_, &SourceFinder::AudioSourceChosen, this, [this](const QString& url) { audio_->setEditText(url); });
  connect(audio_server_, &QLineEdit::textChanged, finder_, &SourceFinder::SetAudioServer);
  connect(start_, &QPushButton::clicked, this, &RecordingPanel::StartTake);
  connect(stop_, &QPushButton::clicked, this, &RecordingPanel::StopTake);
  connect(retake_, &QPushButton::clicked, this, &RecordingPanel::Retake);
  connect(prompt_, &QComboBox::currentIndexChanged, this, &RecordingPanel::UpdatePrompt);
  connect(emotion_, &QComboBox::currentIndexChanged, this, &RecordingPanel::UpdatePrompt);
  connect(context_, &StudioContext::SessionOpened, this, &RecordingPanel::LoadPrompts);
  connect(context_, &StudioContext::SessionDetailsChanged, this, [this] {
    LoadEmotions();
    UpdatePrompt();
  });
  connect(worker_, &RecordingWorker::StatusChanged, this, &RecordingPanel::OnStatus);
  connect(worker_, &RecordingWorker::Streaming, this, [this](const QStringList& names, double rate) {
    static const core::MarkerLayout empty;
    live_->SetStream(names, rate, context_->session() ? context_->session()->context().layout : empty);
    context_->ShowStatus(QString("streaming %1 markers at %2 Hz").arg(names.size()).arg(rate));
  });
  connect(worker_, &RecordingWorker::Live, this, [this](const QVector<float>& positions) {
    ++live_frames_;
    live_->Show(positions);
  });
  connect(worker_, &RecordingWorker::TakeStarted, this, [this](const QString& id) {
    log_->insertItem(0, "recording " + id + " …");
    stop_->setEnabled(true);
  });
  connect(worker_, &RecordingWorker::TakeFinished, this,
          [this](const QString& id, qint64 rows, qint64 dropped, double seconds, const QStringList& warnings) {
    delete log_->takeItem(0);
    log_->insertItem(0, QString("%1: %2 frames, %3 dropped, %4 s%5").arg(id).arg(rows).arg(dropped).arg(seconds, 0, 'f', 2)
                            .arg(warnings.isEmpty() ? QString() : " — " + warnings.join("; ")));
    stop_->setEnabled(worker_->recording());
    if (advance_after_take_ && advance_->isChecked() && prompt_->currentIndex() + 1 < prompt_->count())
      prompt_->setCurrentIndex(prompt_->currentIndex() + 1);
    emit TakeRecorded(id);
  });
  connect(worker_, &RecordingWorker::TakeFailed, this, [this](const QString& id, const QString& error) {
    log_->insertItem(0, id + " failed: " + error);
    stop_->setEnabled(worker_->recording());
    ReportError(this, "Recording " + id, error);
  });
  LoadPrompts();
}

RecordingPanel::~RecordingPanel() {
  worker_->Disconnect();
  if (tracker_) tracker_->Stop();
}

std::uint16_t RecordingPanel::served_port() const { return tracker_ ? tracker_->port() : 0; }

BackgroundJob* RecordingPanel::ServeSession(const fs::path& session_dir) {
  if (tracker_) {
    DisconnectSource();
    tracker_->Stop();
    tracker_.reset();
  }
  status_->setText("starting the emulated tracker…");
  auto* job = BackgroundJob::Start(this, "emulated tracker", [this, session_dir](const JobControl&) -> std::function<void()> {
    acq::qtm::EmulatedTrackerOptions options;
    options.port = 0;  // a free port: a real QTM (or tracker-sim) may hold 22223
    options.loop = true;
    auto tracker = std::make_shared<acq::qtm::EmulatedTracker>(acq::qtm::EmulatedTracker::LoadSessionTakes(session_dir), options);
    return [this, tracker, session_dir] {
      // Started here, not on the job's thread: its streaming threads would inherit the job's
      // lowered priority, and the emulated hardware must keep real time.
      tracker->Start();
      tracker_ = tracker;
      url_->setEditText(QString("qtm://127.0.0.1:%1").arg(tracker->port()));
      status_->setText(QString("emulated tracker serving %1 on port %2: Connect to record from it")
                           .arg(QString::fromStdString(session_dir.string())).arg(tracker->port()));
    };
  });
  connect(job, &BackgroundJob::Finished, this, [this](bool ok, const QString& error) {
    if (!ok) {
      status_->setText("no emulated tracker: " + error);
      ReportError(this, "Cannot start the emulated tracker", error);
    }
  });
  return job;
}

void RecordingPanel::LoadPrompts() {
  prompts_.clear();
  if (SessionDocument* session = context_->session()) {
    const std::string file = session->context().info.prompts;
    if (!file.empty() && fs::exists(session->dir() / file)) {
      try {
        prompts_ = core::LoadPrompts(session->dir() / file);
      } catch (...) {
        ReportError(this, "Cannot read the prompt list", DescribeCurrentException());
      }
    }
    LoadEmotions();
  }
  if (prompts_.empty()) {
    try {
      prompts_ = core::DefaultPrompts();
    } catch (...) {
      prompts_ = {{"s001", "(no prompt list: data/prompts/sv_sentences.tsv not found)"}};
    }
  }
  const QSignalBlocker block(prompt_);
  prompt_->clear();
  for (int i = 0; i < static_cast<int>(prompts_.size()); ++i) {
    prompt_->addItem(PromptItemText(prompts_[i]));
    prompt_->setItemData(i, QString::fromStdString(prompts_[i].text), Qt::ToolTipRole);
  }
  UpdatePrompt();
}

void RecordingPanel::LoadEmotions() {
  SessionDocument* session = context_->session();
  if (!session || session->context().info.emotions.empty()) return;
  const QString current = emotion_->currentText();
  const QSignalBlocker block(emotion_);
  emotion_->clear();
  for (const auto& e : session->context().info.emotions) emotion_->addItem(QString::fromStdString(e));
  if (const int kept = emotion_->findText(current); kept >= 0) emotion_->setCurrentIndex(kept);
}

void RecordingPanel::UpdatePrompt() {
  const int i = prompt_->currentIndex();
  prompt_text_ = i >= 0 && i < static_cast<int>(prompts_.size()) ? QString::fromStdString(prompts_[i].text) : QString();
  prompt_label_->setText(prompt_text_);
  emotion_label_->setText(emotion_->currentText().toUpper());
}

void RecordingPanel::SetEmotion(const QString& emotion) {
  const int i = emotion_->findText(emotion);
  if (i >= 0) emotion_->setCurrentIndex(i);
}

void RecordingPanel::SetPrompt(int index) { prompt_->setCurrentIndex(index); }

QString PromptItemText(const core::Prompt& prompt, int max_chars) {
  const QString text = QString::fromStdString(prompt.text);
  QString shown = text;
  if (text.size() > max_chars) {
    shown = text.left(max_chars);
    // Cut at the last space when that keeps most of it; a surrogate pair is never split.
    if (const int space = shown.lastIndexOf(' '); space > max_chars / 2) shown.truncate(space);
    else if (shown.back().isHighSurrogate()) shown.chop(1);
    shown = shown.trimmed() + QStringLiteral("…");
  }
  return QString::fromStdString(prompt.id) + "  " + shown;
}

bool RecordingPanel::ConnectSource() {
  if (!context_->session()) {
    ReportError(this, "Cannot connect", "open a session first: takes are recorded into it");
    return false;
  }
  try {
    live_frames_ = 0;
    connected_url_ = url_->currentText().trimmed();
    // The audio input records what session.json says is there: its rate, and channels enough
    // for the speech and sync channels it names.
    const core::SessionInfo& info = context_->session()->context().info;
    QString audio_url = audio_->currentText().trimmed();
    if (audio_url == kNoAudio) audio_url.clear();
    acq::AudioSourceOptions audio;
    audio.server = audio_server_->text().trimmed().toStdString();
    audio.rate_hz = static_cast<int>(std::lround(info.audio_rate_hz));
    audio.channels = std::max(2, std::max(info.speech_channel, info.sync_channel) + 1);
    user_disconnected_ = false;
    worker_->Connect(connected_url_.toStdString(), context_->session()->dir(), audio_url.toStdString(), audio);
  } catch (...) {
    ReportError(this, "Cannot connect", DescribeCurrentException(url_->currentText()));
    return false;
  }
  connect_->setText("Disconnect");
  status_->setText("connecting…");
  return true;
}

void RecordingPanel::DisconnectSource() {
  user_disconnected_ = true;
  worker_->Disconnect();
  connect_->setText("Connect");
}

bool RecordingPanel::BeginTake(bool advance_after) {
  if (!worker_->connected() || !context_->session()) {
    ReportError(this, "Cannot record", "connect to a source first");
    return false;
  }
  const int i = prompt_->currentIndex();
  if (i < 0 || i >= static_cast<int>(prompts_.size())) return false;
  core::TakeInfo info;
  info.sentence_id = prompts_[i].id;
  info.text = prompts_[i].text;
  info.emotion = emotion_->currentText().toStdString();
  info.take_number = core::NextTakeNumber(context_->session()->dir(), info.sentence_id, info.emotion);
  info.take_id = core::MakeTakeId(info.sentence_id, info.emotion, info.take_number);
  advance_after_take_ = advance_after;
  // Only a QTM RT source takes capture commands; other sources record what they stream.
  const bool drive = drive_->isChecked() && connected_url_.startsWith("qtm://");
  if (drive_->isChecked() && !drive)
    context_->ShowStatus("Drive captures applies to qtm:// sources only; recording without driving the tracker");
  worker_->StartTake(info, drive);
  return true;
}

bool RecordingPanel::StartTake() { return BeginTake(true); }

void RecordingPanel::StopTake() { worker_->StopTake(); }

bool RecordingPanel::Retake() {
  // The running take (if any) is finished and kept; the same prompt is recorded again.
  return BeginTake(false);
}

void RecordingPanel::OnStatus(const LiveStatus& s) {
  // Red for a source that went away or stalls; not for the user's own Disconnect.
  const bool bad = (s.state == "disconnected" && !user_disconnected_) || s.state == "stalled";
  // Set only on a change: a new style sheet re-polishes the label and lays the panel out again.
  const QString style = bad ? "color: #d04040; font-weight: bold" : s.recording ? "color: #d04040" : "";
  if (status_->styleSheet() != style) status_->setStyleSheet(style);
  QString text = QString("%1 · %2 Hz · %3 frames · %4 dropped · latency %5 ms")
                     .arg(s.state).arg(s.rate_hz, 0, 'f', 1).arg(s.received).arg(s.dropped).arg(s.latency_ms, 0, 'f', 2);
  if (s.recording) text += QString(" · ● REC %1 frames").arg(s.take_frames);
  if (s.has_audio) {
    text += " · audio " + s.audio_state;
    if (s.recording) text += QString(" %1 s").arg(s.take_audio_s, 0, 'f', 1);
    if (!s.audio_message.isEmpty() && s.audio_state != "streaming") text += " (" + s.audio_message + ")";
  }
  if (!s.message.isEmpty()) text += " · " + s.message;
  status_->setText(text);
  status_->setToolTip(text);
  if (!worker_->connected()) connect_->setText("Connect");
}

}  // namespace facecap::viewer

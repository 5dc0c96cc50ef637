#pragma once
// The recording panel: connect to a source (QTM RT / the emulated tracker, a replay file, USB),
// choose an audio input to record beside it (speech and the tracker's sync signal, through the sound
// server), watch the live markers with rate, drops and latency, read the prompt and emotion in letters an
// actor can read from across the room, and start/stop/retake takes through RecordingWorker (the
// crash-safe recorder) into the open session and its catalog, advancing through the prompts.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <QWidget>

#include "acquisition/qtm/tracker_server.h"
#include "core/speech/prompts.h"
#include "viewer/recording_worker.h"

class QCheckBox;
class QComboBox;
class QLabel;
class QLineEdit;
class QListWidget;
class QPushButton;

namespace facecap::viewer {

class BackgroundJob;
class LiveView;
class SourceFinder;
class StudioContext;

// The prompt list's entry for a prompt: its id and text, cut after `max_chars` characters (not
// bytes: a UTF-8 letter is never split) at a word boundary when there is one, with an ellipsis.
QString PromptItemText(const core::Prompt& prompt, int max_chars = 40);

class RecordingPanel : public QWidget {
  Q_OBJECT

 public:
  explicit RecordingPanel(StudioContext* context, QWidget* parent = nullptr);
  ~RecordingPanel() override;

  RecordingWorker* worker() const { return worker_; }
  QComboBox* url_box() const { return url_; }
  SourceFinder* source_finder() const { return finder_; }
  // "Drive captures (master)": with a qtm:// source, Record starts the tracker's capture
  // (TakeControl, New, Start) and Stop stops it, as `facecap record --drive`.
  QCheckBox* drive_box() const { return drive_; }
  // The audio input ("" or "none": markers only; pulse://SOURCE) and its PulseAudio server (""
  // = the user's), used by the next Connect.
  QComboBox* audio_box() const { return audio_; }
  QLineEdit* audio_server_box() const { return audio_server_; }
  const QString& prompt_text() const { return prompt_text_; }
  QLabel* status_label() const { return status_; }  // the source's state line
  QComboBox* prompt_box() const { return prompt_; }
  // Connects to the URL in the box; false after reporting an error (no session, bad URL).
  bool ConnectSource();
  // Serves a session's takes through an in-process emulated QTM tracker (acq::qtm::EmulatedTracker,
  // as `facecap tracker-sim`) on a free local port and puts its qtm:// URL in the box; loaded on a
  // worker thread. Returns the job.
  BackgroundJob* ServeSession(const std::filesystem::path& session_dir);
  std::uint16_t served_port() const;
  void DisconnectSource();
  // Start a take of the current prompt and emotion; Stop; Retake (same prompt, next take number).
  bool StartTake();
  void StopTake();
  bool Retake();
  void SetEmotion(const QString& emotion);
  void SetPrompt(int index);
  int live_frames() const { return live_frames_; }

 signals:
  void TakeRecorded(const QString& take_id);

 private:
  void LoadPrompts();
  // The emotion box from the session's emotions, the current one kept when it is still there.
  void LoadEmotions();
  void UpdatePrompt();
  void OnStatus(const LiveStatus& status);
  bool BeginTake(bool advance_after);

  StudioContext* context_;
  RecordingWorker* worker_;
  LiveView* live_;
  QComboBox *url_, *prompt_, *emotion_, *audio_;
  QLineEdit* audio_server_;
  QPushButton *connect_, *serve_, *start_, *stop_, *retake_;
  std::shared_ptr<acq::qtm::EmulatedTracker> tracker_;
  QCheckBox *advance_, *drive_;
  SourceFinder* finder_;
  QString connected_url_;  // the URL Connect opened (the box may be edited since)
  QLabel *status_, *prompt_label_, *emotion_label_;
  QListWidget* log_;
  std::vector<core::Prompt> prompts_;
  QString prompt_text_;
  bool advance_after_take_ = true;
  int live_frames_ = 0;
  // Disconnect was pressed: the "disconnected" that follows is the user's doing, not an error.
  bool user_disconnected_ = false;
};

}  // namespace facecap::viewer

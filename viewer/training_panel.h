#pragma once
// The training panel: trains per-emotion models from a corpus (train::TrainModels, as `facecap
// train`) on a worker thread with a live chart of the train and held-out RMSE of every component,
// cancel, and the models written to SESSION/models/<emotion>.json; then synthesises Swedish text in
// a trained emotion (train::SpeakText + Synthesize, as `facecap synth`) and shows the face in the
// 3D view, beside a recorded take of the same sentence when the corpus has one. Synthesis uses the
// models just trained or those of a folder the user picks (models trained elsewhere). The
// synthesised utterance's files go to SESSION/synth/<emotion>.{c3d,wav,TextGrid,fap}, numbered
// <emotion>-2, -3, … when that name is taken: a synthesis never overwrites an earlier one.
#include <cstdint>
#include <filesystem>
#include <string>

#include <QString>
#include <QStringList>
#include <QWidget>

#include "training/trainer.h"
#include "viewer/face_view_tracks.h"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QListWidget;
class QProgressBar;
class QPushButton;
class QSpinBox;

namespace facecap::viewer {

class BackgroundJob;
class OptionForm;
class RmseChart;
class StudioContext;

class TrainingPanel : public QWidget {
  Q_OBJECT

 public:
  explicit TrainingPanel(StudioContext* context, QWidget* parent = nullptr);

  // The corpus file (default SESSION/corpus.h5 when a session opens); reads its emotions on a
  // worker thread into the emotion list. Returns that job (nullptr when the file does not exist).
  BackgroundJob* SetCorpus(const std::filesystem::path& corpus);
  std::filesystem::path corpus() const;
  // Emotions listed from the corpus and the ones ticked (empty list = train every emotion).
  QStringList corpus_emotions() const;
  void SetCheckedEmotions(const QStringList& emotions);
  QStringList checked_emotions() const;
  // Where models go: SESSION/models, or next to the corpus without a session.
  std::filesystem::path models_dir() const;
  // The options of the form (every row of train::TrainOptionTable() but emotions and threads), the
  // ticked emotions and the threads. Throws OptionsError for text a row cannot read.
  train::TrainOptions CurrentOptions() const;
  OptionForm* options_form() const { return options_form_; }

  // Starts training; nullptr when nothing started (no corpus, a job running, bad options).
  BackgroundJob* Train();
  void Cancel();
  bool training() const { return train_job_ != nullptr; }
  int events_received() const { return events_; }
  RmseChart* chart() const { return chart_; }
  QSpinBox* components_box() const { return components_; }
  QSpinBox* iterations_box() const { return iterations_; }
  QComboBox* synth_emotion_box() const { return synth_emotion_; }
  QLineEdit* text_box() const { return text_; }
  QCheckBox* beside_box() const { return beside_; }
  // Emotion blending (as `facecap synth --blend-model … --blend W`): "none" or a second trained
  // emotion, and the weight of that second one (0..1).
  QComboBox* blend_emotion_box() const { return blend_emotion_; }
  QDoubleSpinBox* blend_weight_box() const { return blend_weight_; }

  // The models synthesis uses: those of SetModelsFolder, else models_dir().
  std::filesystem::path synthesis_models_dir() const;
  // Synthesise with the models in `folder` (trained elsewhere); empty = the trained ones again
  // (training also goes back to them when it writes new models). Reloads the emotion list.
  void SetModelsFolder(const std::filesystem::path& folder);
  QPushButton* models_folder_button() const { return models_folder_; }
  // Models found in synthesis_models_dir() (the synthesis emotion list).
  void ReloadModels();
  // Synthesises the text box's text with the chosen emotion's model (blended with the second one
  // when chosen) and shows it; nullptr when nothing started (no model, empty text, a synthesis
  // running). FacesReady follows with the synthesised FAPs (and the recording's beside them).
  // With `every_emotion` the text is also synthesised with every other trained model, and
  // FacesReady carries one face per emotion (the chosen one's markers and speech are the take).
  BackgroundJob* Synthesise(bool every_emotion = false);
  QPushButton* every_emotion_button() const { return every_emotion_; }
  struct SynthesisInfo {
    QString emotion, text, recorded_take;  // emotion "happy+sad" for a blend; recorded_take empty
                                           // when none was shown beside it
    std::int64_t frames = 0;                // of the take shown
    std::int64_t synthesised_frames = 0;
    int synthesised_markers = 0;
    std::filesystem::path markers_file;     // SESSION/synth/<emotion>[-N].c3d
    double blend_weight = 0.0;              // of the second emotion, 0 without a blend
  };
  const SynthesisInfo& last_synthesis() const { return last_; }

 signals:
  void TrainingFinished(bool ok);
  void SynthesisShown();
  // The faces a synthesis gives the face view (viewer/face_view.h), right after the take is shown.
  void FacesReady(const std::vector<facecap::viewer::FaceTrack>& faces);

 private:
  void OnEvent(const train::TrainEvent& event);
  void SetBusy(bool busy);

  StudioContext* context_;
  QLineEdit *corpus_, *text_;
  QListWidget* emotions_;
  OptionForm* options_form_;
  QSpinBox *components_, *iterations_;  // the form's editors of pca.components and fit.max_iterations
  QPushButton *train_, *cancel_, *synthesise_, *every_emotion_, *models_folder_;
  std::filesystem::path models_folder_override_;  // SetModelsFolder; empty = models_dir()
  QProgressBar* progress_;
  QLabel *status_, *synth_status_;
  QComboBox *chart_emotion_, *synth_emotion_, *blend_emotion_;
  QDoubleSpinBox* blend_weight_;
  QCheckBox* beside_;
  RmseChart* chart_;
  BackgroundJob* train_job_ = nullptr;
  BackgroundJob* synth_job_ = nullptr;
  int events_ = 0;
  SynthesisInfo last_;
  std::filesystem::file_time_type corpus_read_time_{};  // of the corpus last read (SetCorpus)
};

}  // namespace facecap::viewer

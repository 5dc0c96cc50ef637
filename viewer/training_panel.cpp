#include "viewer/training_panel.h"

#include <algorithm>

#include <QCheckBox>
#include <QComboBox>
#include <QDir>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QPointer>
#include <QProgressBar>
#include <QPushButton>
#include <QSpinBox>
#include <QThread>
#include <QVBoxLayout>

#include "core/error.h"
#include "core/speech/viseme_map.h"
#include "prep/corpus_reader.h"
#include "training/model.h"
#include "training/train_option_table.h"
#include "training/synthesis.h"
#include "training/synthesis_output.h"
#include "viewer/background_job.h"
#include "viewer/error_report.h"
#include "viewer/option_form.h"
#include "viewer/rmse_chart.h"
#include "viewer/studio_context.h"
#include "viewer/synthesis_take.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

namespace {

// Not one of the session prompts: a sentence the models have never seen.
constexpr const char* kDefaultText = "Min moster bakade en stor tårta till hela familjen i lördags.";

QString Q(const fs::path& path) { return QString::fromStdString(path.string()); }

}  // namespace

TrainingPanel::TrainingPanel(StudioContext* context, QWidget* parent) : QWidget(parent), context_(context) {
  setObjectName("training_panel");
  corpus_ = new QLineEdit(this);
  corpus_->setObjectName("corpus_path");
  corpus_->setPlaceholderText("corpus.h5 (facecap prep)");
  auto* browse = new QPushButton("…", this);
  browse->setFixedWidth(32);
  emotions_ = new QListWidget(this);
  emotions_->setObjectName("train_emotions");
  emotions_->setMaximumHeight(46);
  emotions_->setFlow(QListView::LeftToRight);
  emotions_->setWrapping(true);
  // The trainer's options from the table `facecap train`'s flags come from (the emotions are the
  // boxes above; the threads leave a core to the UI).
  options_form_ = OptionForm::For(train::TrainOptionTable(), {"emotions", "threads"}, "train", this);
  options_form_->setMinimumHeight(160);
  components_ = qobject_cast<QSpinBox*>(options_form_->editor("pca.components"));
  iterations_ = qobject_cast<QSpinBox*>(options_form_->editor("fit.max_iterations"));
  train_ = new QPushButton("Train", this);
  train_->setObjectName("train");
  cancel_ = new QPushButton("Cancel", this);
  cancel_->setEnabled(false);
  progress_ = new QProgressBar(this);
  progress_->setRange(0, 1000);
  status_ = new QLabel(this);
  status_->setWordWrap(true);
  chart_emotion_ = new QComboBox(this);
  chart_ = new RmseChart(this);

  text_ = new QLineEdit(QString::fromUtf8(kDefaultText), this);
  text_->setObjectName("synth_text");
  synth_emotion_ = new QComboBox(this);
  synth_emotion_->setObjectName("synth_emotion");
  beside_ = new QCheckBox("beside its recording", this);
  beside_->setToolTip("Show a recorded take of the same sentence from the corpus beside the synthesised face");
  beside_->setChecked(true);
  blend_emotion_ = new QComboBox(this);
  blend_emotion_->setObjectName("blend_emotion");
  blend_emotion_->setToolTip("Emotion blending: synthesise with a second emotion's model too and mix the two "
                             "trajectories (as facecap synth --blend-model)");
  blend_weight_ = new QDoubleSpinBox(this);
  blend_weight_->setObjectName("blend_weight");
  blend_weight_->setRange(0.0, 1.0);
  blend_weight_->setSingleStep(0.1);
  blend_weight_->setDecimals(2);
  blend_weight_->setValue(0.5);
  blend_weight_->setToolTip("Weight of the second emotion: 0 = the first only, 1 = the second only");
  blend_weight_->setEnabled(false);
  synthesise_ = new QPushButton("Synthesise", this);
  synthesise_->setObjectName("synthesise");
  every_emotion_ = new QPushButton("Every emotion", this);
  every_emotion_->setObjectName("synthesise_every_emotion");
  every_emotion_->setToolTip("Synthesise the text with every trained model and show the faces side by side "
                             "(the chosen emotion's markers and speech play as the take)");
  models_folder_ = new QPushButton("Models…", this);
  models_folder_->setObjectName("models_folder");
  models_folder_->setToolTip("Synthesise with the models of another folder (trained elsewhere: <emotion>.json files); "
                             "cancel the dialog to go back to this session's models");
  synth_status_ = new QLabel(this);
  synth_status_->setObjectName("synth_status");
  synth_status_->setWordWrap(true);

  auto* corpus_row = new QHBoxLayout;
  corpus_row->addWidget(corpus_, 1);
  corpus_row->addWidget(browse);
  auto* form = new QFormLayout;
  form->addRow("Corpus", corpus_row);
  form->addRow("Emotions", emotions_);
  form->addRow("Options", options_form_);
  auto* buttons = new QHBoxLayout;
  buttons->addWidget(train_);
  buttons->addWidget(cancel_);
  buttons->addWidget(progress_, 1);
  auto* chart_row = new QHBoxLayout;
  chart_row->addWidget(new QLabel("Error curves of", this));
  chart_row->addWidget(chart_emotion_, 1);
  auto* train_box = new QGroupBox("Train", this);
  auto* train_layout = new QVBoxLayout(train_box);
  train_layout->addLayout(form);
  train_layout->addLayout(buttons);
  train_layout->addWidget(status_);
  train_layout->addLayout(chart_row);
  train_layout->addWidget(chart_, 1);

  auto* synth_box = new QGroupBox("Synthesise", this);
  auto* synth_layout = new QVBoxLayout(synth_box);
  synth_layout->addWidget(text_);
  auto* synth_row = new QHBoxLayout;
  synth_row->addWidget(new QLabel("emotion", this));
  synth_row->addWidget(synth_emotion_);
  synth_row->addWidget(beside_, 1);
  synth_row->addWidget(synthesise_);
  synth_row->addWidget(every_emotion_);
  synth_row->addWidget(models_folder_);
  synth_layout->addLayout(synth_row);
  auto* blend_row = new QHBoxLayout;
  blend_row->addWidget(new QLabel("blended with", this));
  blend_row->addWidget(blend_emotion_);
  blend_row->addWidget(new QLabel("weight", this));
  blend_row->addWidget(blend_weight_);
  blend_row->addStretch(1);
  synth_layout->addLayout(blend_row);
  synth_layout->addWidget(synth_status_);

  auto* layout = new QVBoxLayout(this);
  // Synthesis on top (two compact rows), training with its chart below taking the rest.
  layout->addWidget(synth_box);
  layout->addWidget(train_box, 1);

  connect(blend_emotion_, &QComboBox::currentIndexChanged, this,
          [this](int index) { blend_weight_->setEnabled(index > 0); });
  connect(browse, &QPushButton::clicked, this, [this] {
    const QString file = QFileDialog::getOpenFileName(this, "Training corpus", corpus_->text(), "HDF5 corpus (*.h5)");
    if (!file.isEmpty()) SetCorpus(file.toStdString());
  });
  connect(corpus_, &QLineEdit::editingFinished, this, [this] { SetCorpus(corpus()); });
  connect(train_, &QPushButton::clicked, this, [this] { Train(); });
  connect(cancel_, &QPushButton::clicked, this, &TrainingPanel::Cancel);
  connect(synthesise_, &QPushButton::clicked, this, [this] { Synthesise(); });
  connect(every_emotion_, &QPushButton::clicked, this, [this] { Synthesise(/*every_emotion=*/true); });
  connect(models_folder_, &QPushButton::clicked, this, [this] {
    SetModelsFolder(QFileDialog::getExistingDirectory(this, "Folder of trained models (<emotion>.json)",
                                                      Q(synthesis_models_dir())).toStdString());
  });
  connect(chart_, &RmseChart::EmotionAdded, this, [this](const QString& emotion) { chart_emotion_->addItem(emotion); });
  connect(chart_emotion_, &QComboBox::currentTextChanged, chart_, [this](const QString& emotion) {
    if (!emotion.isEmpty()) chart_->ShowEmotion(emotion);
  });
  connect(context_, &StudioContext::SessionOpened, this, [this] {
    SetCorpus(context_->session()->dir() / "corpus.h5");
    ReloadModels();
  });
  // Prep (in the prep panel) writes the corpus and then says the catalog changed: a corpus that is
  // new or rewritten since it was read is read again, so what was just prepared can be trained on.
  connect(context_, &StudioContext::CatalogChanged, this, [this] {
    std::error_code error;
    const auto written = fs::last_write_time(corpus(), error);
    if (!error && !training() && written != corpus_read_time_) SetCorpus(corpus());
  });
}

fs::path TrainingPanel::corpus() const { return corpus_->text().trimmed().toStdString(); }

BackgroundJob* TrainingPanel::SetCorpus(const fs::path& corpus) {
  corpus_->setText(Q(corpus));
  emotions_->clear();
  std::error_code time_error;
  corpus_read_time_ = fs::last_write_time(corpus, time_error);
  if (!fs::is_regular_file(corpus)) {
    status_->setText(QString("no corpus at %1: run prep (Prep && export) first").arg(Q(corpus)));
    return nullptr;
  }
  status_->setText("reading the corpus…");
  auto* job = BackgroundJob::Start(this, "read corpus", [this, corpus](const JobControl&) -> std::function<void()> {
    const prep::Corpus c = prep::ReadCorpus(corpus, {.markers = false, .emotion = std::nullopt});
    auto emotions = std::make_shared<std::vector<std::string>>(c.Emotions());
    const std::size_t utterances = c.utterances.size();
    return [this, emotions, utterances, corpus] {
      if (this->corpus() != corpus) return;  // another corpus was chosen meanwhile
      emotions_->clear();
      for (const auto& e : *emotions) {
        auto* item = new QListWidgetItem(QString::fromStdString(e), emotions_);
        item->setFlags(item->flags() | Qt::ItemIsUserCheckable);
        item->setCheckState(Qt::Checked);
      }
      status_->setText(QString("%1 utterances in %2 emotions").arg(utterances).arg(emotions->size()));
    };
  });
  connect(job, &BackgroundJob::Finished, this, [this](bool ok, const QString& error) {
    if (!ok) status_->setText("cannot read the corpus: " + error);
  });
  return job;
}

QStringList TrainingPanel::corpus_emotions() const {
  QStringList out;
  for (int i = 0; i < emotions_->count(); ++i) out << emotions_->item(i)->text();
  return out;
}

void TrainingPanel::SetCheckedEmotions(const QStringList& emotions) {
  for (int i = 0; i < emotions_->count(); ++i)
    emotions_->item(i)->setCheckState(emotions.contains(emotions_->item(i)->text()) ? Qt::Checked : Qt::Unchecked);
}

QStringList TrainingPanel::checked_emotions() const {
  QStringList out;
  for (int i = 0; i < emotions_->count(); ++i)
    if (emotions_->item(i)->checkState() == Qt::Checked) out << emotions_->item(i)->text();
  return out;
}

fs::path TrainingPanel::models_dir() const {
  if (context_->session()) return context_->session()->dir() / "models";
  return corpus().parent_path() / "models";
}

train::TrainOptions TrainingPanel::CurrentOptions() const {
  train::TrainOptions options = options_form_->Apply(train::TrainOptionTable(), train::TrainOptions{});
  options.emotions.clear();
  for (const QString& e : checked_emotions()) options.emotions.push_back(e.toStdString());
  // Leave a core to the UI thread (and the painting of the chart).
  options.threads = std::max(1, QThread::idealThreadCount() - 1);
  return options;
}

void TrainingPanel::SetBusy(bool busy) {
  train_->setEnabled(!busy);
  cancel_->setEnabled(busy);
}

BackgroundJob* TrainingPanel::Train() {
  if (train_job_) return nullptr;
  const fs::path corpus = this->corpus();
  if (!fs::is_regular_file(corpus)) {
    ReportError(this, "Cannot train", QString("no corpus file at %1: run prep first").arg(Q(corpus)));
    return nullptr;
  }
  if (emotions_->count() > 0 && checked_emotions().isEmpty()) {
    ReportError(this, "Cannot train", "no emotion is ticked");
    return nullptr;
  }
  train::TrainOptions options;
  try {
    options = CurrentOptions();
    options.Check();
  } catch (...) {
    ReportError(this, "Cannot train", DescribeCurrentException());
    return nullptr;
  }
  const fs::path out = models_dir();
  chart_->Clear();
  chart_emotion_->clear();
  events_ = 0;
  SetBusy(true);
  progress_->setValue(0);
  status_->setText("training…");
  QPointer<TrainingPanel> self(this);
  train_job_ = BackgroundJob::Start(this, "train", [self, corpus, options, out](const JobControl& control) -> std::function<void()> {
    control.Report("read corpus", 0.0);
    const prep::Corpus c = prep::ReadCorpus(corpus);
    control.ThrowIfCancelled();
    // Fits report from the trainer's threads (serialised by it): each point goes to the UI thread.
    const train::TrainProgress progress = [self](const train::TrainEvent& event) {
      QMetaObject::invokeMethod(self.data(), [self, event] {
        if (self) self->OnEvent(event);
      }, Qt::QueuedConnection);
    };
    auto models = std::make_shared<std::vector<train::Model>>(train::TrainModels(c, options, progress, &control));
    fs::create_directories(out);
    for (const auto& model : *models) train::SaveModel(model, out / (model.emotion + ".json"));
    return [self, models, out] {
      if (!self) return;
      QStringList lines;
      for (const auto& m : *models)
        lines << QString("%1: K %2, validation RMSE %3 FAPU")
                     .arg(QString::fromStdString(m.emotion)).arg(m.pca.count()).arg(m.training.validation_rmse_fapu, 0, 'f', 2);
      self->status_->setText(QString("%1 models written to %2 in %3 s\n%4")
                                 .arg(models->size()).arg(Q(out))
                                 .arg(models->empty() ? 0.0 : models->front().training.seconds, 0, 'f', 1)
                                 .arg(lines.join("; ")));
      self->SetModelsFolder({});  // the models just written
    };
  });
  connect(train_job_, &BackgroundJob::Progress, this, [this](const QString&, double fraction) {
    if (fraction >= 0) progress_->setValue(static_cast<int>(1000 * fraction));
  });
  connect(train_job_, &BackgroundJob::Finished, this, [this](bool ok, const QString& error) {
    train_job_ = nullptr;
    SetBusy(false);
    if (ok) {
      progress_->setValue(1000);
    } else if (error == "cancelled") {
      status_->setText("training cancelled: no models were written");
    } else {
      status_->setText("training failed: " + error);
      ReportError(this, "Training failed", error);
    }
    emit TrainingFinished(ok);
  });
  return train_job_;
}

void TrainingPanel::Cancel() {
  if (!train_job_) return;
  train_job_->Cancel();
  status_->setText("cancelling (after the fits that are running)…");
}

void TrainingPanel::OnEvent(const train::TrainEvent& event) {
  ++events_;
  const QString emotion = QString::fromStdString(event.emotion);
  if (event.finished) {
    chart_->MarkFinished(emotion, event.component, event.record.iteration);
    return;
  }
  chart_->AddPoint(emotion, event.component, event.record.iteration, event.record.train_rmse, event.record.heldout_rmse);
  status_->setText(QString("training %1 component %2/%3 · iteration %4 · train %5 · held-out %6")
                       .arg(emotion).arg(event.component + 1).arg(event.components).arg(event.record.iteration)
                       .arg(event.record.train_rmse, 0, 'g', 4).arg(event.record.heldout_rmse, 0, 'g', 4));
}

fs::path TrainingPanel::synthesis_models_dir() const {
  return models_folder_override_.empty() ? models_dir() : models_folder_override_;
}

void TrainingPanel::SetModelsFolder(const fs::path& folder) {
  models_folder_override_ = folder;
  synth_status_->clear();
  ReloadModels();
  if (!folder.empty() && synth_emotion_->count() > 0)
    synth_status_->setText(QString("%1 model%2 from %3").arg(synth_emotion_->count()).arg(synth_emotion_->count() == 1 ? "" : "s").arg(Q(folder)));
}

void TrainingPanel::ReloadModels() {
  const QString current = synth_emotion_->currentText();
  synth_emotion_->clear();
  const fs::path dir = synthesis_models_dir();
  std::vector<std::string> names;
  std::error_code error;
  if (fs::is_directory(dir, error))
    for (const auto& entry : fs::directory_iterator(dir, error))
      if (entry.path().extension() == ".json") names.push_back(entry.path().stem().string());
  std::sort(names.begin(), names.end());
  for (const auto& n : names) synth_emotion_->addItem(QString::fromStdString(n));
  if (const int i = synth_emotion_->findText(current); i >= 0) synth_emotion_->setCurrentIndex(i);
  const QString blend = blend_emotion_->currentText();
  blend_emotion_->clear();
  blend_emotion_->addItem("none");
  for (const auto& n : names) blend_emotion_->addItem(QString::fromStdString(n));
  if (const int i = blend_emotion_->findText(blend); i >= 0) blend_emotion_->setCurrentIndex(i);
  synthesise_->setEnabled(!names.empty());
  every_emotion_->setEnabled(names.size() > 1);
  if (names.empty()) synth_status_->setText("no models in " + Q(dir) + ": train first");
  else if (synth_status_->text().startsWith("no models"))  // models written since: the note is stale
    synth_status_->setText(QString("%1 model%2 in %3: ready to synthesise").arg(names.size()).arg(names.size() == 1 ? "" : "s").arg(Q(dir)));
}

BackgroundJob* TrainingPanel::Synthesise(bool every_emotion) {
  if (synth_job_) return nullptr;
  const std::string text = text_->text().trimmed().toStdString();
  const QString emotion = synth_emotion_->currentText();
  if (text.empty() || emotion.isEmpty()) {
    ReportError(this, "Cannot synthesise", text.empty() ? "the text is empty" : "no trained model: train first");
    return nullptr;
  }
  const fs::path models = synthesis_models_dir();
  const fs::path model_file = models / (emotion.toStdString() + ".json");
  const QString blend = blend_emotion_->currentIndex() > 0 ? blend_emotion_->currentText() : QString();
  const fs::path blend_file = blend.isEmpty() ? fs::path() : models / (blend.toStdString() + ".json");
  const double blend_weight = blend.isEmpty() ? 0.0 : blend_weight_->value();
  const fs::path synth_dir = (context_->session() ? context_->session()->dir() : models_dir().parent_path()) / "synth";
  const fs::path corpus = beside_->isChecked() ? this->corpus() : fs::path();
  core::MarkerLayout layout;
  std::optional<core::VisemeMap> session_visemes;
  if (context_->session()) {
    layout = context_->session()->context().layout;
    session_visemes = context_->session()->context().visemes;
  }
  // The other emotions of the grid: every trained model's, in the list's order.
  std::vector<std::string> grid_emotions;
  if (every_emotion)
    for (int i = 0; i < synth_emotion_->count(); ++i) grid_emotions.push_back(synth_emotion_->itemText(i).toStdString());
  synthesise_->setEnabled(false);
  every_emotion_->setEnabled(false);
  synth_status_->setText(every_emotion ? "synthesising every emotion…" : "synthesising…");
  synth_job_ = BackgroundJob::Start(this, "synthesise", [=, this](const JobControl& control) -> std::function<void()> {
    const train::Model model = train::LoadModel(model_file);
    std::optional<train::Model> other;
    if (!blend_file.empty()) other = train::LoadModel(blend_file);
    train::SynthesisRequest request;
    request.model = &model;
    request.blend_with = other ? &*other : nullptr;
    request.blend_weight = blend_weight;
    request.text = text;
    if (session_visemes) request.visemes = *session_visemes;
    const train::SynthesisRun run = train::RunSynthesis(request);
    const train::SynthesisResult& result = run.result;
    const train::SpokenSequence& spoken = *run.spoken;
    const std::string& name = run.name;
    control.ThrowIfCancelled();
    // The files, as `facecap synth` writes them, under a name no earlier synthesis has.
    const std::string file_name = train::FreshSynthesisStem(synth_dir, name);
    train::WriteSynthesisFiles(model, run, train::SynthesisFiles::AllIn(synth_dir, file_name, /*with_speech=*/true));
    const std::string stem = (synth_dir / file_name).string();
    SynthesisTakeInput input;
    input.id = "synth:" + file_name;
    input.synthesised = train::SynthesisMarkers(model, result.faps);
    input.speech_start_s = spoken.lead_s;
    const core::AudioTrack audio = train::SynthesisAudio(spoken);
    std::optional<prep::Corpus> recorded_corpus;
    if (!corpus.empty() && fs::is_regular_file(corpus)) {
      // Find the sentence without the markers first; then read only that emotion's markers.
      const prep::Corpus index = prep::ReadCorpus(corpus, {.markers = false, .emotion = std::nullopt});
      if (const auto* u = FindRecordedUtterance(index, text, model.emotion)) {
        recorded_corpus = prep::ReadCorpus(corpus, {.markers = true, .emotion = u->emotion});
        input.recorded = FindRecordedUtterance(*recorded_corpus, text, u->emotion);
        input.recorded_marker_names = recorded_corpus->marker_names;
      }
    }
    control.ThrowIfCancelled();
    auto built = std::make_shared<SynthesisTake>(BuildSynthesisTake(input, layout));
    // The faces: this synthesis (beside its recording), or every emotion's synthesis of the text.
    auto faces = std::make_shared<std::vector<FaceTrack>>();
    if (grid_emotions.empty()) {
      faces->push_back({"synthesised " + name, FapStream(result.faps, model.fap_ids, model.fps, name), 0.0});
      if (input.recorded)
        faces->push_back({"recorded " + input.recorded->id,
                          FapStream(input.recorded->faps, recorded_corpus->fap_ids, recorded_corpus->fps, input.recorded->id),
                          static_cast<double>(built->recorded_shift) / built->data.rate_hz()});
    }
    for (const std::string& e : grid_emotions) {
      control.ThrowIfCancelled();
      if (e == model.emotion) {
        faces->push_back({name, FapStream(result.faps, model.fap_ids, model.fps, name), 0.0});
        continue;
      }
      const train::Model other_model = train::LoadModel(models / (e + ".json"));
      train::SynthesisRequest other_request = request;
      other_request.model = &other_model;
      other_request.blend_with = nullptr;
      const train::SynthesisRun other_run = train::RunSynthesis(other_request);
      faces->push_back({e, FapStream(other_run.result.faps, other_model.fap_ids, other_model.fps, e), 0.0});
    }
    built->data.dir = synth_dir;
    const double duration = built->data.lab.duration_s();
    TakeAudio take_audio;
    take_audio.source = stem + ".wav (espeak-ng)";
    take_audio.duration_s = duration;
    take_audio.channels.push_back(MakeEnvelope(audio.samples.data(), audio.frame_count(), audio.channel_count(),
                                               audio.rate_hz, 0.0));
    take_audio.channels.back().name = "speech (synthesised)";
    take_audio.speech = MakeSpeechPcm(audio.samples.data(), audio.frame_count(), audio.channel_count(), audio.rate_hz, 0.0);
    LabelSource source{stem + ".TextGrid", 0.0, 1.0, "synthesised (" + stem + ".TextGrid)"};
    auto labels = std::make_shared<TakeLabels>(spoken.labels, source, duration);
    auto info = std::make_shared<SynthesisInfo>();
    info->emotion = QString::fromStdString(name);
    info->blend_weight = blend_weight;
    info->text = QString::fromStdString(text);
    info->recorded_take = input.recorded ? QString::fromStdString(input.recorded->id) : QString();
    info->frames = built->data.frames();
    info->synthesised_frames = built->synthesised_frames;
    info->synthesised_markers = built->synthesised_markers;
    info->markers_file = stem + ".c3d";
    QStringList notes;
    for (const auto& v : result.unseen) notes << QString::fromStdString(v);
    const QString unseen = notes.isEmpty() ? QString() : " · unseen visemes bridged: " + notes.join(", ");
    return [=, this] {
      last_ = *info;
      if (context_->ShowTake(std::move(built->data), std::move(*labels), std::move(take_audio))) emit FacesReady(*faces);
      synth_status_->setText(QString("%1 frames (%2 s) in %3%4%5")
                                 .arg(info->synthesised_frames).arg(info->synthesised_frames / model.fps, 0, 'f', 2)
                                 .arg(blend_file.empty() ? info->emotion
                                                         : QString("%1 (weight %2 on %3)").arg(info->emotion)
                                                               .arg(blend_weight, 0, 'f', 2).arg(blend))
                                 .arg(info->recorded_take.isEmpty() ? QString(" · no recorded take of this sentence")
                                                                    : " · recorded " + info->recorded_take + " beside it (170 mm along x)")
                                 .arg(unseen));
      emit SynthesisShown();
    };
  });
  connect(synth_job_, &BackgroundJob::Finished, this, [this](bool ok, const QString& error) {
    synth_job_ = nullptr;
    synthesise_->setEnabled(synth_emotion_->count() > 0);
    every_emotion_->setEnabled(synth_emotion_->count() > 1);
    if (!ok && error != "cancelled") {
      synth_status_->setText("synthesis failed: " + error);
      ReportError(this, "Synthesis failed", error);
    }
  });
  return synth_job_;
}

}  // namespace facecap::viewer

#include "experiment/make_experiment.h"

#include <algorithm>
#include <optional>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/output_paths.h"
#include "core/utc_time.h"
#include "experiment/stimulus_sentences.h"
#include "experiment/trial_order.h"
#include "face/face_model.h"
#include "render/face_renderer.h"
#include "render/render_jobs.h"
#include "training/emotion_classifier.h"
#include "training/synthesis.h"
#include "training/synthesis_output.h"

namespace facecap::experiment {
namespace fs = std::filesystem;

namespace {

std::vector<train::Model> LoadModels(const ExperimentDesign& design) {
  std::vector<train::Model> models;
  for (const auto& emotion : design.emotions) {
    const fs::path path = design.models_dir / (emotion + ".json");
    if (!fs::exists(path)) {
      std::string present;
      if (fs::is_directory(design.models_dir))
        for (const auto& entry : fs::directory_iterator(design.models_dir))
          if (entry.path().extension() == ".json") present += (present.empty() ? "" : ", ") + entry.path().stem().string();
      throw Error("no model for emotion " + emotion + ": " + path.string() + " is missing (models in " +
                  design.models_dir.string() + ": " + (present.empty() ? "none" : present) + ")");
    }
    models.push_back(train::LoadModel(path));
    if (models.back().emotion != emotion)
      throw Error(path.string() + " is the model of " + models.back().emotion + ", not of " + emotion);
    if (models.back().fps != models.front().fps || models.back().visemes != models.front().visemes)
      throw Error(path.string() + ": the models differ in frame rate or viseme classes; one experiment needs models trained together");
  }
  return models;
}

// The classifier learns from recorded test-split utterances of the answer categories (no synthesis
// model trained on them), on the features train::RecogniseEmotions uses by default
// (train::FeatureSet::Default(), docs/model.md "Recognisability").
std::optional<ObjectiveLabels> ObjectiveFor(const prep::Corpus& corpus, const ExperimentDesign& design,
                                            const std::vector<Eigen::MatrixXd>& stimulus_faps, double fps, std::string& note) {
  const train::FeatureSet feature_set = train::FeatureSet::Default();
  std::vector<Eigen::VectorXd> features;
  std::vector<std::string> labels, classes;
  for (const auto& category : design.answers) {
    const auto test = corpus.Select(category, "test");
    if (test.empty()) continue;
    classes.push_back(category);
    for (const auto* u : test) {
      features.push_back(train::EmotionFeatures(u->faps, corpus.fps, corpus.fap_ids, feature_set));
      labels.push_back(u->emotion);
    }
  }
  if (classes.size() < 2) {
    note = "the corpus has recorded test utterances of " + std::to_string(classes.size()) +
           " answer categor" + (classes.size() == 1 ? "y" : "ies") + "; the classifier needs at least 2";
    return std::nullopt;
  }
  train::EmotionClassifier classifier;
  try {
    classifier.Fit(features, labels);
  } catch (const Error& error) {  // e.g. one recording per class: no within-class spread to scale by
    note = std::string("the objective classifier could not be fitted on the corpus's test utterances: ") + error.what();
    return std::nullopt;
  }
  ObjectiveLabels objective;
  objective.classifier = classifier.Description();
  objective.classes = classifier.classes();
  objective.training_utterances = static_cast<int>(features.size());
  for (const auto& faps : stimulus_faps) objective.predicted.push_back(classifier.Predict(train::EmotionFeatures(faps, fps, corpus.fap_ids, feature_set)));
  return objective;
}

}  // namespace

Experiment MakeExperiment(const ExperimentDesign& design_in, const fs::path& exp, const fs::path& face_dir,
                          const JobControl& control) {
  design_in.Check();
  ExperimentDesign design = design_in;
  render::RenderSettings settings;
  settings.width = design.width;
  settings.height = design.height;
  settings.Check();
  if (fs::is_directory(AnswersDir(exp)) && !fs::is_empty(AnswersDir(exp)))
    throw Error(AnswersDir(exp).string() + " holds listeners' answers; an experiment that has been run is never remade "
                "(make the new one in another folder)");

  // Every input first: models, corpus, session audio, the face.
  control.Report("load models", 0.0);
  const std::vector<train::Model> models = LoadModels(design);
  const train::Model& first = models.front();
  if (design.corpus.empty()) design.corpus = first.training.corpus;
  std::optional<prep::Corpus> corpus;
  std::string objective_note;
  if (!design.corpus.empty() && fs::exists(design.corpus)) {
    prep::CorpusReadOptions read;
    read.markers = false;
    corpus = prep::ReadCorpus(design.corpus, read);
    if (corpus->fps != first.fps)
      throw Error("corpus " + design.corpus.string() + " is at " + std::to_string(corpus->fps) + " Hz but the models at " +
                  std::to_string(first.fps) + " Hz");
  } else if (!design.sentences.empty()) {
    throw Error("the sentences' neutral recordings are read from the models' corpus, but " +
                (design.corpus.empty() ? std::string("the models name none") : design.corpus.string() + " does not exist") +
                " (give it with --corpus)");
  } else {
    objective_note = "no corpus to train the objective classifier on (give it with --corpus)";
  }
  if (design.session.empty() && corpus) design.session = fs::absolute(design.corpus).parent_path();
  std::vector<TimedSentence> sentences;
  for (const auto& id : design.sentences) sentences.push_back(SentenceFromCorpus(*corpus, design.session, id));
  for (std::size_t i = 0; i < design.texts.size(); ++i)
    sentences.push_back(SentenceFromText(first, design.texts[i], "t" + std::to_string(i + 1)));
  for (const auto& s : sentences)
    if (std::count_if(sentences.begin(), sentences.end(), [&](const auto& o) { return o.source.id == s.source.id; }) > 1)
      throw Error("sentence " + s.source.id + " is named twice");
  const face::FaceModel face = face::LoadFaceModel(face_dir.empty() ? face::ShippedFaceDir() : face_dir);
  render::RequireDisplay();
  control.ThrowIfCancelled();

  Experiment experiment;
  experiment.design = design;
  experiment.created_utc = core::UtcNow();
  fs::create_directories(exp / "stimuli");
  fs::create_directories(exp / "audio");
  for (const auto& s : sentences) {
    experiment.sentences.push_back(s.source);
    io::WriteAudio(s.speech, exp / "audio" / (s.source.id + ".wav"));
  }

  // The stimuli: every sentence in every emotion, on the sentence's neutral timing and sound.
  const std::size_t total = sentences.size() * models.size();
  std::vector<Eigen::MatrixXd> stimulus_faps;
  for (const auto& sentence : sentences)
    for (const auto& model : models) {
      const std::size_t index = experiment.stimuli.size();
      Stimulus stimulus;
      stimulus.id = sentence.source.id + "-" + model.emotion;
      stimulus.sentence = sentence.source.id;
      stimulus.text = sentence.source.text;
      stimulus.emotion = model.emotion;
      stimulus.video = "stimuli/" + stimulus.id + ".mp4";
      stimulus.fap = "stimuli/" + stimulus.id + ".fap";
      stimulus.audio = "audio/" + sentence.source.id + ".wav";
      stimulus.frames = sentence.frames;
      stimulus.fps = model.fps;
      const std::string stage = "stimulus " + std::to_string(index + 1) + "/" + std::to_string(total) + " " + stimulus.id;
      control.Report(stage, static_cast<double>(index) / static_cast<double>(total));
      const train::SynthesisResult synthesis = train::Synthesize(model, sentence.segments, sentence.frames);
      train::WriteSynthesisFap(model, synthesis.faps, stimulus.id, exp / stimulus.fap);
      render::FapVideoJob job;
      job.fap = exp / stimulus.fap;
      job.audio = exp / stimulus.audio;
      job.out = exp / stimulus.video;
      job.render = settings;
      job.Check();
      JobControl part;
      part.cancel = control.cancel;
      part.progress = [&](const ProgressEvent& event) {
        if (event.fraction >= 0)
          control.Report(stage, (static_cast<double>(index) + event.fraction) / static_cast<double>(total));
      };
      render::RenderFapVideo(face, job, part);
      stimulus_faps.push_back(synthesis.faps);
      experiment.stimuli.push_back(std::move(stimulus));
    }

  if (corpus) {
    control.Report("objective classifier", 1.0);
    experiment.objective = ObjectiveFor(*corpus, design, stimulus_faps, first.fps, objective_note);
  }
  experiment.objective_note = objective_note;

  // One order per listener, each from its own seed stream.
  std::vector<int> emotion_of;
  for (const auto& s : experiment.stimuli)
    emotion_of.push_back(static_cast<int>(std::find(design.emotions.begin(), design.emotions.end(), s.emotion) -
                                          design.emotions.begin()));
  for (int l = 0; l < design.listeners; ++l) {
    const std::string id = ListenerId(l + 1, design.listeners);
    std::vector<std::string> ids;
    for (int i : BalancedOrder(emotion_of, design.repetitions, ListenerSeed(design.seed, l)))
      ids.push_back(experiment.stimuli[static_cast<std::size_t>(i)].id);
    WriteOrder(OrderPath(exp, id), ids);
    experiment.listener_ids.push_back(id);
  }
  SaveExperiment(experiment, exp);
  control.Report("done", 1.0);
  return experiment;
}

}  // namespace facecap::experiment

#include "experiment/experiment_design.h"

#include <algorithm>
#include <set>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/json_fields.h"
#include "core/io/json_text.h"
#include "core/options.h"

namespace facecap::experiment {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kOwner = "experiment";

std::string Joined(const std::vector<std::string>& names) {
  std::string text;
  for (const auto& name : names) text += (text.empty() ? "" : ",") + name;
  return text;
}

void CheckNames(const std::vector<std::string>& names, const char* field, std::size_t at_least) {
  CheckOption(names.size() >= at_least, kOwner, field, Joined(names),
              at_least == 1 ? "must name at least one" : "must name at least two");
  std::set<std::string> seen;
  for (const auto& name : names) {
    CheckOption(IsPlainName(name), kOwner, field, name, "must be made of letters, digits, '_', '+' and '-'");
    CheckOption(seen.insert(name).second, kOwner, field, name, "is named twice");
  }
}

std::vector<std::string> Strings(const io::JsonFields& fields, std::string_view key) {
  std::vector<std::string> values;
  const json& array = fields.RequiredArray(key, "an array of strings");
  for (std::size_t i = 0; i < array.size(); ++i) {
    if (!array[i].is_string()) fields.Fail(std::string(key) + "[" + std::to_string(i) + "]", "a string", &array[i]);
    values.push_back(array[i].get<std::string>());
  }
  return values;
}

}  // namespace

bool IsPlainName(const std::string& name) {
  return !name.empty() && name.size() <= 64 && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '+' || c == '-';
  });
}

void ExperimentDesign::Check() const {
  CheckOption(!models_dir.empty(), kOwner, "models_dir", "\"\"", "must name the folder of trained models");
  CheckOption(!sentences.empty() || !texts.empty(), kOwner, "sentences", "(none)",
              "must name at least one sentence id or text");
  if (!sentences.empty()) CheckNames(sentences, "sentences", 1);
  for (const auto& text : texts) CheckOption(!text.empty(), kOwner, "texts", "\"\"", "must not be empty");
  CheckNames(emotions, "emotions", 1);
  CheckNames(answers, "answers", 2);
  CheckOption(repetitions >= 1 && repetitions <= 100, kOwner, "repetitions", repetitions, "must be in [1, 100]");
  CheckOption(listeners >= 1 && listeners <= 1000, kOwner, "listeners", listeners, "must be in [1, 1000]");
  CheckOption(width >= 16 && width <= 4096 && width % 2 == 0, kOwner, "width", width, "must be even, in [16, 4096]");
  CheckOption(height >= 16 && height <= 4096 && height % 2 == 0, kOwner, "height", height, "must be even, in [16, 4096]");
}

const Stimulus* Experiment::FindStimulus(const std::string& id) const {
  for (const auto& stimulus : stimuli)
    if (stimulus.id == id) return &stimulus;
  return nullptr;
}

fs::path DesignPath(const fs::path& exp) { return exp / "design.json"; }
fs::path OrderPath(const fs::path& exp, const std::string& listener) { return exp / "orders" / (listener + ".csv"); }
fs::path AnswersDir(const fs::path& exp) { return exp / "answers"; }
fs::path AnswersPath(const fs::path& exp, const std::string& listener) { return AnswersDir(exp) / (listener + ".csv"); }

std::string ListenerId(int index_from_1, int listeners) {
  const std::size_t width = std::max<std::size_t>(2, std::to_string(listeners).size());
  std::string digits = std::to_string(index_from_1);
  return "L" + std::string(width > digits.size() ? width - digits.size() : 0, '0') + digits;
}

std::string ExperimentToJson(const Experiment& e) {
  const ExperimentDesign& d = e.design;
  json design = {{"models_dir", d.models_dir.string()}, {"corpus", d.corpus.string()}, {"session", d.session.string()},
                 {"sentences", d.sentences},          {"texts", d.texts},            {"emotions", d.emotions},
                 {"answers", d.answers},              {"repetitions", d.repetitions}, {"replay_allowed", d.replay_allowed},
                 {"listeners", d.listeners},          {"seed", d.seed},              {"width", d.width},
                 {"height", d.height}};
  json sentences = json::array();
  for (const auto& s : e.sentences)
    sentences.push_back({{"id", s.id}, {"text", s.text}, {"timing", s.timing}, {"audio", s.audio}});
  json stimuli = json::array();
  for (const auto& s : e.stimuli)
    stimuli.push_back({{"id", s.id}, {"sentence", s.sentence}, {"text", s.text}, {"emotion", s.emotion},
                       {"video", s.video}, {"fap", s.fap}, {"audio", s.audio}, {"frames", s.frames}, {"fps", s.fps}});
  json root = {{"format", kDesignFormat}, {"version", kDesignVersion}, {"created_utc", e.created_utc},
               {"design", design},        {"sentences", sentences},    {"stimuli", stimuli},
               {"listeners", e.listener_ids}};
  if (e.objective) {
    root["objective"] = {{"classifier", e.objective->classifier},
                         {"classes", e.objective->classes},
                         {"training_utterances", e.objective->training_utterances},
                         {"predicted", e.objective->predicted}};
  } else {
    root["objective"] = nullptr;
  }
  root["objective_note"] = e.objective_note;
  return root.dump(2) + "\n";
}

void SaveExperiment(const Experiment& experiment, const fs::path& exp) {
  io::WriteFileAtomically(DesignPath(exp), ExperimentToJson(experiment));
}

Experiment ExperimentFromJson(const std::string& text, const std::string& source) {
  const json root = io::ParseJson(text, source);
  const io::JsonFields top(root, source, "design.json");
  if (top.RequiredString("format") != kDesignFormat) top.Fail("format", std::string("\"") + kDesignFormat + "\"", top.Find("format"));
  const std::int64_t version = top.RequiredInteger("version");
  if (version < 1 || version > kDesignVersion)
    top.Fail("version", "a version this facecap reads (1 … " + std::to_string(kDesignVersion) + ")", top.Find("version"));
  Experiment e;
  e.created_utc = top.String("created_utc");
  if (!top.Given("design")) top.Fail("design", "an object");
  const io::JsonFields d(*top.Given("design"), source, "design.json", "design");
  e.design.models_dir = d.String("models_dir");
  e.design.corpus = d.String("corpus");
  e.design.session = d.String("session");
  e.design.sentences = Strings(d, "sentences");
  e.design.texts = Strings(d, "texts");
  e.design.emotions = Strings(d, "emotions");
  e.design.answers = Strings(d, "answers");
  e.design.repetitions = static_cast<int>(d.RequiredInteger("repetitions"));
  e.design.replay_allowed = d.RequiredBool("replay_allowed");
  e.design.listeners = static_cast<int>(d.RequiredInteger("listeners"));
  e.design.seed = static_cast<std::uint64_t>(d.RequiredInteger("seed"));
  e.design.width = static_cast<int>(d.RequiredInteger("width"));
  e.design.height = static_cast<int>(d.RequiredInteger("height"));
  try {
    e.design.Check();
  } catch (const OptionsError& error) {
    throw FormatError(source, {}, std::string("a valid design: ") + error.what());
  }
  top.ForEachObject("sentences", [&](const io::JsonFields& s) {
    e.sentences.push_back({s.RequiredString("id"), s.String("text"), s.String("timing"), s.String("audio")});
  });
  std::set<std::string> ids;
  const auto& emotions = e.design.emotions;
  top.ForEachObject("stimuli", [&](const io::JsonFields& s) {
    Stimulus stimulus;
    stimulus.id = s.RequiredString("id");
    stimulus.sentence = s.RequiredString("sentence");
    stimulus.text = s.String("text");
    stimulus.emotion = s.RequiredString("emotion");
    stimulus.video = s.RequiredString("video");
    stimulus.fap = s.String("fap");
    stimulus.audio = s.String("audio");
    stimulus.frames = s.RequiredInteger("frames");
    stimulus.fps = s.RequiredNumber("fps");
    if (!ids.insert(stimulus.id).second) s.Fail("id", "a stimulus id used once", s.Find("id"));
    if (std::find(emotions.begin(), emotions.end(), stimulus.emotion) == emotions.end())
      s.Fail("emotion", "one of the design's emotions (" + Joined(emotions) + ")", s.Find("emotion"));
    if (!IsPlainName(stimulus.id)) s.Fail("id", "letters, digits, '_', '+' and '-'", s.Find("id"));
    if (stimulus.frames < 1 || !(stimulus.fps > 0)) s.Fail("frames", "a positive frame count at a positive fps", s.Find("frames"));
    e.stimuli.push_back(std::move(stimulus));
  });
  if (e.stimuli.empty()) top.Fail("stimuli", "at least one stimulus", top.Find("stimuli"));
  e.listener_ids = Strings(top, "listeners");
  for (const auto& id : e.listener_ids)
    if (!IsPlainName(id)) top.Fail("listeners", "listener ids of letters, digits, '_', '+' and '-'", top.Find("listeners"));
  if (const json* objective = top.Given("objective")) {
    const io::JsonFields o(*objective, source, "design.json", "objective");
    ObjectiveLabels labels;
    labels.classifier = o.String("classifier");
    labels.classes = Strings(o, "classes");
    labels.training_utterances = static_cast<int>(o.Integer("training_utterances", 0));
    labels.predicted = Strings(o, "predicted");
    if (labels.predicted.size() != e.stimuli.size())
      o.Fail("predicted", "one label per stimulus (" + std::to_string(e.stimuli.size()) + ")", o.Find("predicted"));
    e.objective = std::move(labels);
  }
  e.objective_note = top.String("objective_note");
  return e;
}

Experiment LoadExperiment(const fs::path& exp) {
  const fs::path path = DesignPath(exp);
  if (!fs::exists(path))
    throw IoError("no experiment in " + exp.string() + ": " + path.string() + " is missing (made by facecap experiment make)");
  return ExperimentFromJson(io::ReadFileBytes(path), path.string());
}

}  // namespace facecap::experiment

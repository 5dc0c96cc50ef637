// facecap synth --model FILE (--labels FILE | --text TEXT) --out OUT.fap: expressive FAP
// trajectories for a time-aligned phone/viseme sequence or for Swedish text (through espeak-ng),
// with optional CSV, markers (C3D/TRC/TSV by extension), audio and labels, and emotion blending.
#include <cstdio>

#include "apps/facecap/cli_common.h"
#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/registry.h"
#include "core/speech/viseme_map.h"
#include "training/synthesis.h"
#include "training/synthesis_output.h"

namespace facecap::cli {
namespace {

struct SynthArgs {
  std::string model, labels, text, out, csv, markers, audio, labels_out, blend_model, phone_set = "espeak-sv";
  double blend = 0.5, lead_s = 0.3;
};

void Run(const SynthArgs& args) {
  if (args.labels.empty() == args.text.empty()) throw Error("synth: give exactly one of --labels FILE or --text TEXT");
  const train::Model model = train::LoadModel(args.model);
  const core::VisemeMap map = core::VisemeMap::Default();
  std::vector<core::Segment> segments;
  std::int64_t frames = 0;
  std::optional<train::SpokenSequence> spoken;
  if (!args.text.empty()) {
    spoken = train::SpeakText(model, args.text, core::SpeechOptions{}, map, args.lead_s);
    segments = spoken->segments;
    frames = spoken->frames;
  } else {
    const auto set = core::ParsePhoneSet(args.phone_set);
    if (!set) throw Error("synth: unknown --phone-set \"" + args.phone_set + "\" (espeak-sv, sampa-sv, ipa, arpabet)");
    const core::Annotation labels = io::ReadAnnotation(args.labels);
    const core::LabelTier& tier = train::SpeechTier(labels, args.labels);
    segments = train::SegmentsFromTier(model, tier, map, *set);
    // The frames the labels cover; a tier that ends on a frame time (up to rounding) ends there.
    frames = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(segments.back().end_s * model.fps - 1e-6)));
  }
  train::SynthesisResult result;
  std::string emotion = model.emotion;
  if (!args.blend_model.empty()) {
    const train::Model other = train::LoadModel(args.blend_model);
    result = train::SynthesizeBlended(model, other, args.blend, segments, frames);
    emotion = train::BlendName(model, other);
  } else {
    result = train::Synthesize(model, segments, frames);
  }
  for (const auto& name : result.unseen)
    std::fprintf(stderr, "facecap: warning: viseme %s was never seen in training; its segments are bridged by their "
                         "neighbours (docs/model.md)\n", name.c_str());
  for (const std::string* path : {&args.out, &args.csv, &args.markers, &args.audio, &args.labels_out})
    if (!path->empty() && std::filesystem::path(*path).has_parent_path())
      std::filesystem::create_directories(std::filesystem::path(*path).parent_path());
  const std::string name = std::filesystem::path(args.out).stem().string();
  train::WriteSynthesisFap(model, result.faps, name, args.out);
  if (!args.csv.empty()) train::WriteSynthesisCsv(model, result.faps, args.csv);
  if (!args.markers.empty()) io::WriteTake(train::SynthesisMarkers(model, result.faps), args.markers);
  if (!args.audio.empty()) {
    if (!spoken) throw Error("synth: --audio needs --text (label files carry no audio)");
    io::WriteAudio(train::SynthesisAudio(*spoken), args.audio);
  }
  if (!args.labels_out.empty()) {
    if (!spoken) throw Error("synth: --labels-out needs --text");
    io::WriteAnnotation(spoken->labels, args.labels_out);
  }
  std::printf("synthesised %lld frames (%.2f s at %g Hz) with %s → %s\n", static_cast<long long>(frames),
              static_cast<double>(frames) / model.fps, model.fps, emotion.c_str(), args.out.c_str());
}

}  // namespace

void AddSynthCommand(CLI::App& app) {
  auto* command = app.add_subcommand("synth", "Synthesise expressive FAP trajectories with a trained model");
  auto args = std::make_shared<SynthArgs>();
  command->add_option("--model", args->model, "Model file (facecap train)")->required()->check(CLI::ExistingFile);
  auto* labels = command->add_option("--labels", args->labels, "Time-aligned labels (TextGrid, HTK, JSON, BAS)")
                     ->check(CLI::ExistingFile);
  command->add_option("--text", args->text, "Swedish text, spoken by espeak-ng")->excludes(labels);
  command->add_option("--out", args->out, "MPEG-4 .fap file to write")->required();
  command->add_option("--csv", args->csv, "Also write the FAPs as CSV");
  command->add_option("--markers", args->markers, "Also write marker trajectories (.c3d, .trc or .tsv)");
  command->add_option("--audio", args->audio, "With --text: write the speech (.wav or .flac)");
  command->add_option("--labels-out", args->labels_out, "With --text: write words/phones/visemes (.TextGrid …)");
  command->add_option("--blend-model", args->blend_model, "Second model to blend with (emotion blending)")
      ->check(CLI::ExistingFile);
  command->add_option("--blend", args->blend, "Weight of the second model, 0..1")->capture_default_str()->check(CLI::Range(0.0, 1.0));
  command->add_option("--phone-set", args->phone_set, "Phone set of --labels: espeak-sv, sampa-sv, ipa, arpabet")
      ->capture_default_str();
  command->add_option("--lead", args->lead_s, "With --text: seconds of silence before and after")->capture_default_str();
  command->callback([args] { Run(*args); });
}

}  // namespace facecap::cli

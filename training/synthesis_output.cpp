#include "training/synthesis_output.h"

#include <cmath>
#include <string>

#include "core/fap_sequence.h"
#include "core/io/fap_file.h"
#include "core/io/file_util.h"

namespace facecap::train {

void WriteSynthesisFap(const Model& model, const Eigen::MatrixXd& faps, const std::string& name,
                       const std::filesystem::path& path) {
  core::FapSequence sequence(faps.rows(), model.fps);
  sequence.name = name;
  for (Eigen::Index f = 0; f < faps.rows(); ++f)
    for (std::size_t k = 0; k < model.fap_ids.size(); ++k)
      sequence.Set(f, model.fap_ids[k], faps(f, static_cast<Eigen::Index>(k)));
  sequence.comments.push_back("synthesised by facecap with the " + model.emotion + " model");
  io::WriteFap(sequence, path);
}

void WriteSynthesisCsv(const Model& model, const Eigen::MatrixXd& faps, const std::filesystem::path& path) {
  std::string text = "frame,time_s";
  for (int id : model.fap_ids) text += ",fap" + std::to_string(id);
  text += "\n";
  for (Eigen::Index f = 0; f < faps.rows(); ++f) {
    text += std::to_string(f) + "," + io::FormatDouble(static_cast<double>(f) / model.fps);
    for (Eigen::Index k = 0; k < faps.cols(); ++k) text += "," + io::FormatDouble(faps(f, k));
    text += "\n";
  }
  io::WriteFileAtomically(path, text);
}

core::Take SynthesisMarkers(const Model& model, const Eigen::MatrixXd& faps) {
  const Eigen::MatrixXd markers = FapsToMarkers(model, faps);
  core::Take take(model.fap_map->marker_names, faps.rows(), model.fps);
  take.positions = markers.cast<float>();
  take.residuals.setZero();
  take.flags.setConstant(core::kMeasured);
  take.metadata["source"] = "facecap synth";
  take.metadata["emotion"] = model.emotion;
  return take;
}

core::AudioTrack SynthesisAudio(const SpokenSequence& spoken) {
  const double rate = spoken.speech.rate_hz;
  const auto lead = static_cast<std::int64_t>(std::llround(spoken.lead_s * rate));
  const auto speech = static_cast<std::int64_t>(spoken.speech.audio.size());
  core::AudioTrack audio(1, 2 * lead + speech, rate);
  audio.samples.setZero();
  for (std::int64_t i = 0; i < speech; ++i) audio.samples(lead + i, 0) = spoken.speech.audio[static_cast<std::size_t>(i)];
  audio.channel_names = {"speech"};
  return audio;
}

}  // namespace facecap::train

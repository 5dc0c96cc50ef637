#pragma once
// Synthesised utterances as files other tools read: an MPEG-4 .fap stream, CSV, marker
// trajectories as a core::Take (for C3D/TRC through the format registry) and the speech audio.
#include <filesystem>
#include <string>

#include <Eigen/Core>

#include "core/audio_track.h"
#include "core/take.h"
#include "training/model.h"
#include "training/synthesis.h"

namespace facecap::train {

// MPEG-4 ASCII FAP file (core/io/fap_file.h): the model's 38 FAPs in every frame, named `name`.
void WriteSynthesisFap(const Model& model, const Eigen::MatrixXd& faps, const std::string& name,
                       const std::filesystem::path& path);

// `frame,time_s,fap3,…,fap60` as in the corpus CSV view (docs/corpus-format.md).
void WriteSynthesisCsv(const Model& model, const Eigen::MatrixXd& faps, const std::filesystem::path& path);

// The FAP map's facial markers in the head frame (FapsToMarkers), flagged measured, with
// metadata "source" = "facecap synth". Throws what FapsToMarkers throws.
core::Take SynthesisMarkers(const Model& model, const Eigen::MatrixXd& faps);

// espeak's mono speech with `lead_s` of silence before and after, to line up with the frames.
core::AudioTrack SynthesisAudio(const SpokenSequence& spoken);

}  // namespace facecap::train

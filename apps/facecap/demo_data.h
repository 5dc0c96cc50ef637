#pragma once
// The demo's generated recording: a short take of a face-like marker set with head motion, gaps,
// residuals, a sync pulse channel and events, plus matching labels, audio and FAPs. It stands in
// for the synthetic actor until `sim/` exists and is deterministic (fixed seed).
#include "core/annotation.h"
#include "core/audio_track.h"
#include "core/fap_sequence.h"
#include "core/take.h"

namespace facecap::cli {

struct DemoRecording {
  core::Take take;
  core::Annotation labels;
  core::AudioTrack audio;
  core::FapSequence faps;
};

DemoRecording GenerateDemoRecording();

}  // namespace facecap::cli

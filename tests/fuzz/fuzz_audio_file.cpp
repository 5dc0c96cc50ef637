// libFuzzer target: WAV and FLAC headers (and their data) through libsndfile from memory
// (io::ParseAudio). Anything but facecap::Error escaping, a crash, or a track larger than the
// budget for the input's size is a bug.
#include <cstdint>
#include <cstdlib>
#include <span>

#include "core/error.h"
#include "core/io/audio_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const facecap::core::AudioTrack audio = facecap::io::ParseAudio(std::span(data, size), "fuzz.wav");
    if (audio.channel_count() < 1 || audio.channel_count() > facecap::io::kMaxAudioChannels) std::abort();
    if (audio.samples.size() > facecap::io::AudioSampleBudget(size)) std::abort();
    if (!(audio.rate_hz >= 1 && audio.rate_hz <= facecap::io::kMaxAudioRateHz)) std::abort();
  } catch (const facecap::Error&) {
  }
  return 0;
}

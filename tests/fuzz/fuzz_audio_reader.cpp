// libFuzzer target: io::AudioReader, the windowed reader of long recordings (its own header
// parser for WAV/RF64/EXTENSIBLE, libsndfile for the rest), differentially against
// io::ParseAudio, which reads whole files through libsndfile. Anything but facecap::Error
// escaping, a crash, a frame count beyond the file's budget, or a disagreement with ParseAudio
// on a file both accept (format, length or any sample) is a bug.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/audio_stream.h"

namespace {

// The reader opens paths: the input goes to one file per fuzzing process.
const std::filesystem::path& InputPath() {
  static const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("facecap_fuzz_audio_reader_" + std::to_string(::getpid()) + ".wav");
  return path;
}

bool Same(float a, float b) { return a == b || (std::isnan(a) && std::isnan(b)); }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  {
    std::ofstream out(InputPath(), std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  std::optional<facecap::core::AudioTrack> whole;
  try {
    whole = facecap::io::ParseAudio(std::span(data, size), "fuzz.wav");
  } catch (const facecap::Error&) {
  }
  try {
    const facecap::io::AudioReader reader(InputPath());
    const int channels = reader.channel_count();
    if (channels < 1 || channels > facecap::io::kMaxAudioChannels) std::abort();
    if (!(reader.rate_hz() >= 1 && reader.rate_hz() <= facecap::io::kMaxAudioRateHz)) std::abort();
    if (reader.frame_count() < 0) std::abort();
    // A window at the start, one across the middle and one past the end, as prep and the studio read.
    constexpr std::int64_t kWindow = 4096;
    const std::int64_t frames = reader.frame_count();
    for (const std::int64_t first : {std::int64_t{0}, frames / 2, std::max<std::int64_t>(0, frames - 7)}) {
      std::vector<float> samples(static_cast<std::size_t>(kWindow * channels));
      const std::int64_t got = reader.ReadFloat(first, kWindow, samples.data());
      if (got < 0 || got > kWindow || (frames >= first + kWindow && reader.stored_encoding() && got != kWindow)) std::abort();
      if (whole && whole->channel_count() == channels && whole->rate_hz == reader.rate_hz() && reader.stored_encoding())
        for (std::int64_t f = 0; f < got && first + f < whole->frame_count(); ++f)
          for (int c = 0; c < channels; ++c)
            if (!Same(samples[static_cast<std::size_t>(f * channels + c)], whole->samples(first + f, c))) std::abort();
      if (const auto encoding = reader.stored_encoding()) {
        std::vector<std::uint8_t> stored(static_cast<std::size_t>(kWindow * channels * facecap::io::StoredSampleBytes(*encoding)));
        if (reader.ReadStored(first, kWindow, stored.data()) != got) std::abort();
      }
    }
    // Both accepted the file: they must agree on what it is.
    if (whole && reader.stored_encoding() &&
        (whole->channel_count() != channels || whole->rate_hz != reader.rate_hz() || whole->frame_count() != frames))
      std::abort();
  } catch (const facecap::Error&) {
  }
  return 0;
}

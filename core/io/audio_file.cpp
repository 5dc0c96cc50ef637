#include "core/io/audio_file.h"

#include <sndfile.h>
#include <unistd.h>

#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "core/error.h"

namespace facecap::io {
namespace {

struct SndfileCloser {
  void operator()(SNDFILE* file) const { sf_close(file); }
};
using SndfileHandle = std::unique_ptr<SNDFILE, SndfileCloser>;

bool HasPrefix(std::span<const std::uint8_t> head, const char* magic, std::size_t at = 0) {
  const std::size_t n = std::strlen(magic);
  return head.size() >= at + n && std::memcmp(head.data() + at, magic, n) == 0;
}

}  // namespace

bool SniffAudio(std::span<const std::uint8_t> head) {
  return ((HasPrefix(head, "RIFF") || HasPrefix(head, "RF64")) && HasPrefix(head, "WAVE", 8)) ||
         HasPrefix(head, "fLaC");
}

core::AudioTrack ReadAudio(const std::filesystem::path& path) {
  SF_INFO info{};
  SndfileHandle file(sf_open(path.c_str(), SFM_READ, &info));
  if (!file) {
    if (::access(path.c_str(), R_OK) != 0) throw IoError("cannot open " + path.string() + ": " + std::strerror(errno));
    throw FormatError::AtByte(path.string(), 0, std::string("a WAV or FLAC file readable by libsndfile (") +
                                                    sf_strerror(nullptr) + ")");
  }
  if (info.channels <= 0 || info.channels > 1024 || info.samplerate <= 0)
    throw FormatError::AtByte(path.string(), 0,
                              "1..1024 channels and a positive rate, found " + std::to_string(info.channels) +
                                  " channels at " + std::to_string(info.samplerate) + " Hz");
  // Read in blocks rather than trusting the header's frame count: memory then grows only with
  // the samples that really decode.
  constexpr sf_count_t kBlockFrames = 1 << 16;
  std::vector<float> interleaved;
  std::vector<float> block(static_cast<size_t>(kBlockFrames) * static_cast<size_t>(info.channels));
  while (true) {
    const sf_count_t got = sf_readf_float(file.get(), block.data(), kBlockFrames);
    if (got <= 0) break;
    interleaved.insert(interleaved.end(), block.begin(), block.begin() + got * info.channels);
  }
  if (sf_error(file.get()) != SF_ERR_NO_ERROR)
    throw FormatError::AtByte(path.string(), 0, std::string("decodable audio: ") + sf_strerror(file.get()));
  const std::int64_t frames = static_cast<std::int64_t>(interleaved.size()) / info.channels;
  core::AudioTrack audio(info.channels, frames, info.samplerate);
  std::memcpy(audio.samples.data(), interleaved.data(), interleaved.size() * sizeof(float));
  return audio;
}

void WriteAudio(const core::AudioTrack& audio, const std::filesystem::path& path, AudioEncoding encoding,
                bool durable) {
  std::string extension = path.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  int container = 0;
  if (extension == ".wav") container = SF_FORMAT_WAV;
  else if (extension == ".flac") container = SF_FORMAT_FLAC;
  else throw Error("cannot write audio to " + path.string() + ": use .wav or .flac");
  int subtype = SF_FORMAT_PCM_16;
  if (encoding == AudioEncoding::kPcm24) subtype = SF_FORMAT_PCM_24;
  if (encoding == AudioEncoding::kFloat32) {
    if (container == SF_FORMAT_FLAC) throw Error("FLAC stores PCM only; write " + path.string() + " as PCM 16 or 24");
    subtype = SF_FORMAT_FLOAT;
  }
  if (audio.channel_count() <= 0 || audio.rate_hz <= 0)
    throw Error("cannot write " + path.string() + ": audio needs at least one channel and a positive rate");

  SF_INFO info{};
  info.channels = audio.channel_count();
  info.samplerate = static_cast<int>(audio.rate_hz + 0.5);
  info.format = container | subtype;
  if (!sf_format_check(&info))
    throw Error("libsndfile cannot write " + std::to_string(info.channels) + " channels at " +
                std::to_string(info.samplerate) + " Hz to " + path.string());

  std::random_device entropy;
  const std::filesystem::path temporary = path.string() + ".tmp-" + std::to_string(entropy() & 0xffffff);
  {
    SndfileHandle file(sf_open(temporary.c_str(), SFM_WRITE, &info));
    if (!file) throw IoError("cannot create " + temporary.string() + ": " + sf_strerror(nullptr));
    // Clip rather than wrap when a float sample exceeds full scale.
    sf_command(file.get(), SFC_SET_CLIPPING, nullptr, SF_TRUE);
    const sf_count_t written = sf_writef_float(file.get(), audio.samples.data(), audio.frame_count());
    if (written != audio.frame_count()) {
      const std::string reason = sf_strerror(file.get());
      file.reset();
      std::filesystem::remove(temporary);
      throw IoError("cannot write " + path.string() + ": " + reason);
    }
    if (durable) sf_write_sync(file.get());
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) {
    std::filesystem::remove(temporary);
    throw IoError("cannot write " + path.string() + ": " + error.message());
  }
}

}  // namespace facecap::io

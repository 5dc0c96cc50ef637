#pragma once
// Audio files read and written in pieces, for recordings too long to hold whole: a session
// recording of an hour is 0.7 GB as 16-bit PCM and 1.4 GB as float. ReadAudio/WriteAudio
// (audio_file.h) are for files that fit in memory; WriteAudio is an AudioWriter.
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>

#include "core/io/audio_file.h"

namespace facecap::io {

// Bytes of one sample as WAV stores it: 2, 3 or 4.
int StoredSampleBytes(AudioEncoding encoding);

// One stored sample (little-endian, on a little-endian host) as float, full scale ±1, exactly as
// libsndfile converts it: integers scaled by a power of two, floats as they are.
template <AudioEncoding kEncoding>
inline float StoredSample(const std::uint8_t* at) {
  if constexpr (kEncoding == AudioEncoding::kPcm16) {
    std::int16_t value;
    std::memcpy(&value, at, sizeof value);
    return static_cast<float>(value) * (1.0f / 32768.0f);
  } else if constexpr (kEncoding == AudioEncoding::kPcm24) {
    const auto value = static_cast<std::int32_t>(static_cast<std::uint32_t>(at[0]) << 8 |
                                                 static_cast<std::uint32_t>(at[1]) << 16 |
                                                 static_cast<std::uint32_t>(at[2]) << 24);
    return static_cast<float>(value) * (1.0f / 2147483648.0f);
  } else {
    float value;
    std::memcpy(&value, at, sizeof value);
    return value;
  }
}

// One audio file (WAV or FLAC) opened for reading parts of it. Its header is checked as ReadAudio
// checks it (channels, rate, declared length against the file's size) when it is opened.
// Uncompressed WAV in one of AudioEncoding's formats (16- or 24-bit PCM, float 32; RIFF, RF64 or
// WAVE_FORMAT_EXTENSIBLE) is read as stored (pread, no map: on virtual machines a freshly mapped
// page costs more than reading it): its samples can be copied without decoding, and ReadFloat
// converts them exactly as libsndfile does. Everything else
// (FLAC, 8- or 32-bit PCM, A-law…) is decoded by libsndfile. Reading is thread-safe.
class AudioReader {
 public:
  // Throws IoError when the file cannot be opened or is not a regular file, FormatError naming the
  // file and what broke the rules otherwise.
  explicit AudioReader(const std::filesystem::path& path);
  ~AudioReader();
  AudioReader(const AudioReader&) = delete;
  AudioReader& operator=(const AudioReader&) = delete;

  const std::filesystem::path& path() const { return path_; }
  int channel_count() const { return channels_; }
  double rate_hz() const { return rate_hz_; }
  // Frames in the file: exact for stored samples; as the header declares it otherwise (a decoder
  // may find fewer, never more than the budget).
  std::int64_t frame_count() const { return frames_; }
  // The encoding of the stored samples; nullopt when the file is decoded (see above).
  std::optional<AudioEncoding> stored_encoding() const { return stored_; }

  // Frames [first, first + count) as float, interleaved, full scale ±1 (what ReadAudio gives),
  // into `out` (count × channels); returns the frames read, fewer only at the end of the file.
  // Throws FormatError when the file cannot be decoded there or decodes to more than
  // AudioSampleBudget allows (a FLAC of silence can hold billions of samples).
  std::int64_t ReadFloat(std::int64_t first, std::int64_t count, float* out) const;
  // The same frames as stored (stored_encoding() only; little-endian, interleaved), into `out`
  // (count × channels × StoredSampleBytes bytes). Throws IoError when the file cannot be read.
  std::int64_t ReadStored(std::int64_t first, std::int64_t count, void* out) const;

 private:
  struct State;
  std::filesystem::path path_;
  int channels_ = 0;
  double rate_hz_ = 0;
  std::int64_t frames_ = 0;
  std::optional<AudioEncoding> stored_;
  std::unique_ptr<State> state_;
};

// An audio file written in pieces, atomically: the samples go to TemporaryPathFor(path) and
// Commit() puts the whole file in place (fsync'd first when durable); destroyed without Commit
// (an exception on the way) the temporary is removed and `path` is untouched. The container comes
// from the extension (.wav, or .flac for PCM 16/24), as in WriteAudio. Throws Error for a bad
// extension or format, IoError when the file cannot be written.
class AudioWriter {
 public:
  AudioWriter(std::filesystem::path path, int channels, double rate_hz, AudioEncoding encoding);
  ~AudioWriter();
  AudioWriter(const AudioWriter&) = delete;
  AudioWriter& operator=(const AudioWriter&) = delete;

  // Interleaved float frames, full scale ±1; samples beyond it are clipped, not wrapped.
  void WriteFloat(const float* interleaved, std::int64_t frames);
  // Frames already in the file's encoding as WAV stores it (little-endian, interleaved): copied
  // as they are, e.g. from AudioReader::ReadStored of a file of the same encoding. WAV only.
  void WriteStored(const void* bytes, std::int64_t frames);
  void WriteSilence(std::int64_t frames);
  void Commit(bool durable = true);

 private:
  struct State;
  [[noreturn]] void Fail(const std::string& reason);
  std::filesystem::path path_;
  int channels_;
  AudioEncoding encoding_;
  std::unique_ptr<State> state_;
};

}  // namespace facecap::io

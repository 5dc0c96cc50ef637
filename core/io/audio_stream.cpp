#include "core/io/audio_stream.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cstring>
#include <mutex>
#include <vector>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/audio_internal.h"
#include "core/io/file_util.h"

namespace facecap::io {
namespace {

namespace fs = std::filesystem;

// pread until `bytes` arrived; false at the end of the file or on an error (errno set).
bool ReadAt(int fd, void* out, std::size_t bytes, std::uint64_t offset) {
  auto* at = static_cast<std::uint8_t*>(out);
  while (bytes > 0) {
    const ssize_t got = ::pread(fd, at, bytes, static_cast<off_t>(offset));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) return false;
    at += got, bytes -= static_cast<std::size_t>(got), offset += static_cast<std::uint64_t>(got);
  }
  return true;
}

std::uint32_t Le32(const std::uint8_t* p) { return p[0] | p[1] << 8 | p[2] << 16 | static_cast<std::uint32_t>(p[3]) << 24; }
std::uint16_t Le16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | p[1] << 8); }
std::uint64_t Le64(const std::uint8_t* p) { return Le32(p) | static_cast<std::uint64_t>(Le32(p + 4)) << 32; }

// Where a WAV file keeps its samples and how (RIFF or RF64 chunks; fmt and data located).
struct WavSamples {
  std::uint64_t offset = 0, bytes = 0;
  int channels = 0;
  AudioEncoding encoding = AudioEncoding::kPcm16;
};

std::optional<WavSamples> FindWavSamples(int fd, std::uint64_t file_bytes) {
  std::uint8_t head[12];
  if (!ReadAt(fd, head, sizeof head, 0)) return std::nullopt;
  const bool riff = std::memcmp(head, "RIFF", 4) == 0, rf64 = std::memcmp(head, "RF64", 4) == 0;
  if ((!riff && !rf64) || std::memcmp(head + 8, "WAVE", 4) != 0) return std::nullopt;
  std::optional<std::uint64_t> ds64_data_bytes;
  int format = -1, channels = 0, bits = 0, block_align = 0;
  std::uint64_t position = 12;
  for (int chunk = 0; chunk < 4096 && position + 8 <= file_bytes; ++chunk) {
    std::uint8_t header[8];
    if (!ReadAt(fd, header, sizeof header, position)) return std::nullopt;
    const std::uint32_t size = Le32(header + 4);
    if (std::memcmp(header, "ds64", 4) == 0 && rf64 && size >= 24) {
      std::uint8_t ds64[24];
      if (!ReadAt(fd, ds64, sizeof ds64, position + 8)) return std::nullopt;
      ds64_data_bytes = Le64(ds64 + 8);
    } else if (std::memcmp(header, "fmt ", 4) == 0 && size >= 16) {
      std::uint8_t fmt[40] = {};
      if (!ReadAt(fd, fmt, std::min<std::size_t>(size, sizeof fmt), position + 8)) return std::nullopt;
      format = Le16(fmt);
      channels = Le16(fmt + 2);
      block_align = Le16(fmt + 12);
      bits = Le16(fmt + 14);
      // WAVE_FORMAT_EXTENSIBLE: the format is the first two bytes of the sub-format GUID.
      if (format == 0xFFFE) format = size >= 40 ? Le16(fmt + 24) : -1;
    } else if (std::memcmp(header, "data", 4) == 0) {
      if (format < 0 || channels <= 0) return std::nullopt;
      WavSamples samples;
      samples.offset = position + 8;
      samples.bytes = rf64 && size == 0xFFFFFFFF && ds64_data_bytes ? *ds64_data_bytes : size;
      samples.bytes = std::min(samples.bytes, file_bytes - samples.offset);  // a truncated file holds less
      samples.channels = channels;
      if (format == 1 && bits == 16 && block_align == 2 * channels) samples.encoding = AudioEncoding::kPcm16;
      else if (format == 1 && bits == 24 && block_align == 3 * channels) samples.encoding = AudioEncoding::kPcm24;
      else if (format == 3 && bits == 32 && block_align == 4 * channels) samples.encoding = AudioEncoding::kFloat32;
      else return std::nullopt;
      return samples;
    }
    position += 8 + static_cast<std::uint64_t>(size) + (size & 1);  // chunks are padded to even sizes
  }
  return std::nullopt;
}

// libsndfile's subtype for what FindWavSamples found.
int SndfileSubtype(AudioEncoding encoding) {
  switch (encoding) {
    case AudioEncoding::kPcm16: return SF_FORMAT_PCM_16;
    case AudioEncoding::kPcm24: return SF_FORMAT_PCM_24;
    case AudioEncoding::kFloat32: return SF_FORMAT_FLOAT;
  }
  return 0;
}

template <AudioEncoding kEncoding>
void StoredToFloat(const std::uint8_t* in, std::size_t samples, float* out) {
  constexpr int kBytes = kEncoding == AudioEncoding::kPcm16 ? 2 : kEncoding == AudioEncoding::kPcm24 ? 3 : 4;
  for (std::size_t i = 0; i < samples; ++i) out[i] = StoredSample<kEncoding>(in + i * kBytes);
}

void StoredToFloat(AudioEncoding encoding, const std::uint8_t* in, std::size_t samples, float* out) {
  switch (encoding) {
    case AudioEncoding::kPcm16: return StoredToFloat<AudioEncoding::kPcm16>(in, samples, out);
    case AudioEncoding::kPcm24: return StoredToFloat<AudioEncoding::kPcm24>(in, samples, out);
    case AudioEncoding::kFloat32: return StoredToFloat<AudioEncoding::kFloat32>(in, samples, out);
  }
}

}  // namespace

int StoredSampleBytes(AudioEncoding encoding) {
  switch (encoding) {
    case AudioEncoding::kPcm16: return 2;
    case AudioEncoding::kPcm24: return 3;
    case AudioEncoding::kFloat32: return 4;
  }
  return 0;
}

struct AudioReader::State {
  ~State() {
    file.reset();
    if (fd >= 0) ::close(fd);
  }
  int fd = -1;
  std::uint64_t file_bytes = 0;
  std::uint64_t data_offset = 0;
  std::mutex mutex;                    // libsndfile's handle
  detail::SndfileHandle file;          // decoded files only
};

AudioReader::AudioReader(const fs::path& path) : path_(path), state_(std::make_unique<State>()) {
  state_->fd = OpenRegularFileForReading(path);
  struct stat status {};
  const std::uint64_t file_bytes = ::fstat(state_->fd, &status) == 0 ? static_cast<std::uint64_t>(status.st_size) : 0;
  state_->file_bytes = file_bytes;
  SF_INFO info{};
  // libsndfile moves the descriptor's offset; the stored samples are read with pread, which
  // does not use it. The descriptor is ours to close (State), after libsndfile's handle.
  state_->file.reset(sf_open_fd(state_->fd, SFM_READ, &info, SF_FALSE));
  if (!state_->file) detail::ThrowUnreadable(path.string(), nullptr);
  detail::CheckAudioHeader(info, path.string(), file_bytes);
  channels_ = info.channels;
  rate_hz_ = info.samplerate;
  frames_ = info.frames == SF_COUNT_MAX ? 0 : info.frames;
  // Stored samples only where libsndfile reads the same file the same way (anything it would
  // treat differently — an odd chunk layout, a data size it corrects — is decoded by it).
  const int container = info.format & SF_FORMAT_TYPEMASK;
  const int endian = info.format & SF_FORMAT_ENDMASK;
  if constexpr (std::endian::native == std::endian::little) {
    const auto wav = (container == SF_FORMAT_WAV || container == SF_FORMAT_WAVEX || container == SF_FORMAT_RF64) &&
                             (endian == SF_ENDIAN_FILE || endian == SF_ENDIAN_LITTLE)
                         ? FindWavSamples(state_->fd, file_bytes)
                         : std::nullopt;
    if (wav && wav->channels == info.channels && SndfileSubtype(wav->encoding) == (info.format & SF_FORMAT_SUBMASK) &&
        static_cast<std::int64_t>(wav->bytes / static_cast<std::uint64_t>(wav->channels * StoredSampleBytes(wav->encoding))) ==
            info.frames) {
      stored_ = wav->encoding;
      state_->data_offset = wav->offset;
      state_->file.reset();  // not needed: samples are read as stored
    }
  }
}

AudioReader::~AudioReader() = default;

std::int64_t AudioReader::ReadStored(std::int64_t first, std::int64_t count, void* out) const {
  if (!stored_) throw Error("AudioReader::ReadStored: " + path_.string() + " is decoded, not read as stored");
  first = std::clamp<std::int64_t>(first, 0, frames_);
  count = std::clamp<std::int64_t>(count, 0, frames_ - first);
  const auto frame_bytes = static_cast<std::uint64_t>(channels_ * StoredSampleBytes(*stored_));
  errno = 0;  // ReadAt sets it on an error, not at an early end of the file
  if (count > 0 && !ReadAt(state_->fd, out, static_cast<std::size_t>(count) * frame_bytes,
                           state_->data_offset + static_cast<std::uint64_t>(first) * frame_bytes))
    throw IoError("cannot read " + path_.string() + ": " + (errno ? std::strerror(errno) : "the file got shorter"));
  return count;
}

std::int64_t AudioReader::ReadFloat(std::int64_t first, std::int64_t count, float* out) const {
  if (count <= 0 || first < 0) return 0;
  if (stored_) {
    // Through a small buffer, converted block by block.
    const std::int64_t frame_bytes = channels_ * StoredSampleBytes(*stored_);
    const std::int64_t block = std::max<std::int64_t>(1, (std::int64_t{1} << 16) / frame_bytes);
    std::vector<std::uint8_t> buffer(static_cast<std::size_t>(std::min(count, block) * frame_bytes));
    std::int64_t done = 0;
    while (done < count) {
      const std::int64_t got = ReadStored(first + done, std::min(block, count - done), buffer.data());
      if (got == 0) break;
      StoredToFloat(*stored_, buffer.data(), static_cast<std::size_t>(got * channels_), out + done * channels_);
      done += got;
    }
    return done;
  }
  std::lock_guard<std::mutex> lock(state_->mutex);
  SNDFILE* file = state_->file.get();
  if (sf_seek(file, first, SEEK_SET) < 0) return 0;  // at or past the end
  // FLAC stores silence in a few bytes per block: decoding stops at the budget, as ReadAudio's.
  const std::int64_t budget_frames = AudioSampleBudget(state_->file_bytes) / channels_;
  std::int64_t done = 0;
  while (done < count) {
    const sf_count_t got = sf_readf_float(file, out + done * channels_, count - done);
    if (got <= 0) break;
    done += got;
    if (first + done > budget_frames)
      throw detail::AudioOverBudget(path_.string(), state_->file_bytes,
                                    fmt::format("it decodes to more than {} frames × {} channels", budget_frames, channels_));
  }
  if (sf_error(file) != SF_ERR_NO_ERROR)
    throw FormatError::AtByte(path_.string(), 0, std::string("decodable audio: ") + sf_strerror(file));
  return done;
}

struct AudioWriter::State {
  detail::SndfileHandle file;
  fs::path temporary;
  bool flac = false;
};

AudioWriter::AudioWriter(fs::path path, int channels, double rate_hz, AudioEncoding encoding)
    : path_(std::move(path)), channels_(channels), encoding_(encoding), state_(std::make_unique<State>()) {
  std::string extension = path_.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  int container = 0;
  if (extension == ".wav") container = SF_FORMAT_WAV;
  else if (extension == ".flac") container = SF_FORMAT_FLAC;
  else throw Error("cannot write audio to " + path_.string() + ": use .wav or .flac");
  state_->flac = container == SF_FORMAT_FLAC;
  if (encoding == AudioEncoding::kFloat32 && state_->flac)
    throw Error("FLAC stores PCM only; write " + path_.string() + " as PCM 16 or 24");
  if (channels <= 0 || !(rate_hz > 0))
    throw Error("cannot write " + path_.string() + ": audio needs at least one channel and a positive rate");
  SF_INFO info{};
  info.channels = channels;
  info.samplerate = static_cast<int>(rate_hz + 0.5);
  info.format = container | SndfileSubtype(encoding);
  if (!sf_format_check(&info))
    throw Error("libsndfile cannot write " + std::to_string(info.channels) + " channels at " +
                std::to_string(info.samplerate) + " Hz to " + path_.string());
  RemoveStaleTemporaries(path_);
  state_->temporary = TemporaryPathFor(path_);
  state_->file.reset(sf_open(state_->temporary.c_str(), SFM_WRITE, &info));
  if (!state_->file) throw IoError("cannot create " + state_->temporary.string() + ": " + sf_strerror(nullptr));
  // Clip rather than wrap when a float sample exceeds full scale. No PEAK chunk: stored frames
  // bypass the peak tracking, and nothing reads it.
  sf_command(state_->file.get(), SFC_SET_CLIPPING, nullptr, SF_TRUE);
  sf_command(state_->file.get(), SFC_SET_ADD_PEAK_CHUNK, nullptr, SF_FALSE);
}

AudioWriter::~AudioWriter() {
  if (!state_->file) return;
  state_->file.reset();
  std::error_code error;
  fs::remove(state_->temporary, error);
}

void AudioWriter::Fail(const std::string& reason) {
  state_->file.reset();
  std::error_code error;
  fs::remove(state_->temporary, error);
  throw IoError("cannot write " + path_.string() + ": " + reason);
}

void AudioWriter::WriteFloat(const float* interleaved, std::int64_t frames) {
  if (!state_->file) throw IoError("cannot write " + path_.string() + ": already committed or failed");
  if (frames <= 0) return;
  if (sf_writef_float(state_->file.get(), interleaved, frames) != frames) Fail(sf_strerror(state_->file.get()));
}

void AudioWriter::WriteStored(const void* bytes, std::int64_t frames) {
  if (!state_->file) throw IoError("cannot write " + path_.string() + ": already committed or failed");
  if (state_->flac) throw Error("cannot write stored samples to " + path_.string() + ": FLAC is encoded, write floats");
  if (frames <= 0) return;
  const sf_count_t size = frames * channels_ * StoredSampleBytes(encoding_);
  if (sf_write_raw(state_->file.get(), bytes, size) != size) Fail(sf_strerror(state_->file.get()));
}

void AudioWriter::WriteSilence(std::int64_t frames) {
  const std::vector<float> zeros(static_cast<std::size_t>(std::min<std::int64_t>(std::max<std::int64_t>(frames, 0), 4096) * channels_), 0.0f);
  for (std::int64_t done = 0; done < frames;) {
    const std::int64_t n = std::min<std::int64_t>(4096, frames - done);
    WriteFloat(zeros.data(), n);
    done += n;
  }
}

void AudioWriter::Commit(bool durable) {
  if (!state_->file) throw IoError("cannot write " + path_.string() + ": already committed or failed");
  if (durable) sf_write_sync(state_->file.get());
  // sf_close writes the final header: its failure (a full disk) must not pass for success.
  if (const int closed = sf_close(state_->file.release()); closed != 0) {
    std::error_code error;
    fs::remove(state_->temporary, error);
    throw IoError("cannot write " + path_.string() + ": " + sf_error_number(closed));
  }
  std::error_code error;
  fs::rename(state_->temporary, path_, error);
  if (error) {
    fs::remove(state_->temporary, error);
    throw IoError("cannot write " + path_.string() + ": " + error.message());
  }
}

}  // namespace facecap::io

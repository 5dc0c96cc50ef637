#include "core/io/audio_file.h"

#include <sndfile.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/audio_internal.h"
#include "core/io/audio_stream.h"
#include "core/io/file_util.h"

namespace facecap::io {
namespace {

using detail::SndfileHandle;

bool HasPrefix(std::span<const std::uint8_t> head, const char* magic, std::size_t at = 0) {
  const std::size_t n = std::strlen(magic);
  return head.size() >= at + n && std::memcmp(head.data() + at, magic, n) == 0;
}

}  // namespace

bool SniffAudio(std::span<const std::uint8_t> head) {
  return ((HasPrefix(head, "RIFF") || HasPrefix(head, "RF64")) && HasPrefix(head, "WAVE", 8)) ||
         HasPrefix(head, "fLaC");
}

std::int64_t AudioSampleBudget(std::uint64_t file_bytes) {
  const std::uint64_t limit = std::numeric_limits<std::int64_t>::max() / kMaxAudioSamplesPerByte;
  return std::max(kAudioSampleAllowance,
                  static_cast<std::int64_t>(std::min(file_bytes, limit)) * kMaxAudioSamplesPerByte);
}

namespace {

// libsndfile's virtual I/O over bytes in memory (read-only).
struct MemoryFile {
  std::span<const std::uint8_t> bytes;
  sf_count_t position = 0;
};

sf_count_t MemoryLength(void* user) { return static_cast<sf_count_t>(static_cast<MemoryFile*>(user)->bytes.size()); }
sf_count_t MemorySeek(sf_count_t offset, int whence, void* user) {
  auto* file = static_cast<MemoryFile*>(user);
  const sf_count_t size = static_cast<sf_count_t>(file->bytes.size());
  sf_count_t base = whence == SEEK_CUR ? file->position : whence == SEEK_END ? size : 0;
  if (offset > 0 && base > std::numeric_limits<sf_count_t>::max() - offset) return -1;
  const sf_count_t target = base + offset;
  if (target < 0) return -1;
  file->position = target;
  return target;
}
sf_count_t MemoryRead(void* out, sf_count_t count, void* user) {
  auto* file = static_cast<MemoryFile*>(user);
  const sf_count_t size = static_cast<sf_count_t>(file->bytes.size());
  if (count <= 0 || file->position >= size) return 0;
  const sf_count_t n = std::min(count, size - file->position);
  std::memcpy(out, file->bytes.data() + file->position, static_cast<std::size_t>(n));
  file->position += n;
  return n;
}
sf_count_t MemoryWrite(const void*, sf_count_t, void*) { return 0; }
sf_count_t MemoryTell(void* user) { return static_cast<MemoryFile*>(user)->position; }

std::string SamplesText(std::int64_t samples) { return std::to_string(samples) + " samples"; }

}  // namespace

namespace detail {

FormatError AudioOverBudget(const std::string& source, std::uint64_t file_bytes, const std::string& what) {
  return FormatError::AtByte(
      source, 0,
      fmt::format("audio of at most {} for a file of {} bytes ({} per byte, and always up to {}); {}. The header is "
                  "wrong, or the file is too long to read whole: cut it into takes",
                  SamplesText(AudioSampleBudget(file_bytes)), file_bytes, kMaxAudioSamplesPerByte,
                  SamplesText(kAudioSampleAllowance), what));
}

void CheckAudioHeader(const SF_INFO& info, const std::string& source, std::uint64_t file_bytes) {
  if (info.channels <= 0 || info.channels > kMaxAudioChannels || info.samplerate <= 0 ||
      info.samplerate > kMaxAudioRateHz)
    throw FormatError::AtByte(source, 0,
                              fmt::format("1..{} channels at 1..{} Hz; the header says {} channels at {} Hz",
                                          kMaxAudioChannels, kMaxAudioRateHz, info.channels, info.samplerate));
  // libsndfile reports SF_COUNT_MAX when the length is unknown (a streamed file): decoding decides.
  if (info.frames != SF_COUNT_MAX && info.frames > AudioSampleBudget(file_bytes) / info.channels)
    throw AudioOverBudget(source, file_bytes,
                          fmt::format("the header declares {} frames × {} channels", info.frames, info.channels));
}

void ThrowUnreadable(const std::string& source, SNDFILE* file) {
  throw FormatError::AtByte(source, 0,
                            std::string("a WAV or FLAC file readable by libsndfile (") + sf_strerror(file) + ")");
}

}  // namespace detail

namespace {

// Checks the header against the limits, then decodes block by block into storage that grows with
// the samples that really arrive (blocks of 1 Mi samples, copied once into the track at the end,
// each block freed as it is copied, so the peak stays near the decoded size).
core::AudioTrack Decode(SNDFILE* file, const SF_INFO& info, const std::string& source, std::uint64_t file_bytes) {
  detail::CheckAudioHeader(info, source, file_bytes);
  const std::int64_t channels = info.channels;
  const std::int64_t budget = AudioSampleBudget(file_bytes);
  // Blocks are left uninitialised (new float[]), so only the samples decoded into them take memory.
  struct Block {
    std::unique_ptr<float[]> samples;
    std::size_t size = 0;
  };
  constexpr std::int64_t kBlockSamples = std::int64_t{1} << 20;
  const std::int64_t block_frames = std::max<std::int64_t>(1, kBlockSamples / channels);
  std::vector<Block> blocks;
  std::int64_t frames = 0;
  while (true) {
    Block block{std::unique_ptr<float[]>(new float[static_cast<std::size_t>(block_frames * channels)]), 0};
    const sf_count_t got = sf_readf_float(file, block.samples.get(), block_frames);
    if (got <= 0) break;
    frames += got;
    if (frames > budget / channels)
      throw detail::AudioOverBudget(
          source, file_bytes, fmt::format("it decodes to more than {} frames × {} channels", budget / channels, channels));
    block.size = static_cast<std::size_t>(got * channels);
    blocks.push_back(std::move(block));
  }
  if (sf_error(file) != SF_ERR_NO_ERROR)
    throw FormatError::AtByte(source, 0, std::string("decodable audio: ") + sf_strerror(file));
  core::AudioTrack audio;
  audio.rate_hz = info.samplerate;
  audio.samples.resize(frames, channels);  // uninitialised: every element is copied below
  float* out = audio.samples.data();
  for (Block& block : blocks) {
    std::memcpy(out, block.samples.get(), block.size * sizeof(float));
    out += block.size;
    block.samples.reset();
  }
  return audio;
}

}  // namespace

core::AudioTrack ReadAudio(const std::filesystem::path& path) {
  // Refuses FIFOs and devices before they can block; the descriptor is ours to close, after libsndfile's.
  struct Descriptor {
    int fd;
    ~Descriptor() { ::close(fd); }
  } const descriptor{OpenRegularFileForReading(path)};
  struct stat status {};
  const std::uint64_t file_bytes =
      ::fstat(descriptor.fd, &status) == 0 ? static_cast<std::uint64_t>(status.st_size) : 0;
  SF_INFO info{};
  SndfileHandle file(sf_open_fd(descriptor.fd, SFM_READ, &info, SF_FALSE));
  if (!file) detail::ThrowUnreadable(path.string(), nullptr);
  return Decode(file.get(), info, path.string(), file_bytes);
}

core::AudioTrack ParseAudio(std::span<const std::uint8_t> bytes, const std::string& source_name) {
  SF_VIRTUAL_IO io{MemoryLength, MemorySeek, MemoryRead, MemoryWrite, MemoryTell};
  MemoryFile memory{bytes, 0};
  SF_INFO info{};
  SndfileHandle file(sf_open_virtual(&io, SFM_READ, &info, &memory));
  if (!file) detail::ThrowUnreadable(source_name, nullptr);
  return Decode(file.get(), info, source_name, bytes.size());
}

void WriteAudio(const core::AudioTrack& audio, const std::filesystem::path& path, AudioEncoding encoding,
                bool durable) {
  AudioWriter writer(path, audio.channel_count(), audio.rate_hz, encoding);
  writer.WriteFloat(audio.samples.data(), audio.frame_count());
  writer.Commit(durable);
}

}  // namespace facecap::io

#include "prep/sync_channel.h"

#include <algorithm>
#include <vector>

#include "core/error.h"

namespace facecap::prep {
namespace {

// A stored channel: frames read as stored, the channel's samples converted.
class StoredChannel final : public ChannelSource {
 public:
  StoredChannel(const io::AudioReader& recording, int channel, io::AudioEncoding encoding)
      : recording_(recording), channel_(channel), encoding_(encoding),
        sample_bytes_(io::StoredSampleBytes(encoding)), frame_bytes_(recording.channel_count() * sample_bytes_) {}
  std::int64_t count() const override { return recording_.frame_count(); }
  void Read(std::int64_t first, std::int64_t n, float* out) const override {
    thread_local std::vector<std::uint8_t> frames;  // reused: no fresh pages per window
    frames.resize(static_cast<std::size_t>(n * frame_bytes_));
    if (recording_.ReadStored(first, n, frames.data()) != n)
      throw IoError("cannot read " + recording_.path().string() + ": it got shorter while it was read");
    const std::uint8_t* at = frames.data() + static_cast<std::ptrdiff_t>(channel_) * sample_bytes_;
    switch (encoding_) {
      case io::AudioEncoding::kPcm16: return Convert<io::AudioEncoding::kPcm16>(at, n, out);
      case io::AudioEncoding::kPcm24: return Convert<io::AudioEncoding::kPcm24>(at, n, out);
      case io::AudioEncoding::kFloat32: return Convert<io::AudioEncoding::kFloat32>(at, n, out);
    }
  }

 private:
  template <io::AudioEncoding kEncoding>
  void Convert(const std::uint8_t* at, std::int64_t n, float* out) const {
    for (std::int64_t i = 0; i < n; ++i) out[i] = io::StoredSample<kEncoding>(at + i * frame_bytes_);
  }

  const io::AudioReader& recording_;
  int channel_;
  io::AudioEncoding encoding_;
  int sample_bytes_, frame_bytes_;
};

// A decoded channel, held whole.
class DecodedChannel final : public ChannelSource {
 public:
  explicit DecodedChannel(std::vector<float> samples) : samples_(std::move(samples)) {}
  std::int64_t count() const override { return static_cast<std::int64_t>(samples_.size()); }
  void Read(std::int64_t first, std::int64_t n, float* out) const override {
    std::copy_n(samples_.begin() + first, n, out);
  }

 private:
  std::vector<float> samples_;
};

}  // namespace

std::unique_ptr<ChannelSource> OpenSyncChannel(const io::AudioReader& recording, int channel) {
  const int channels = recording.channel_count();
  FACECAP_CHECK(channel >= 0 && channel < channels);
  if (const auto encoding = recording.stored_encoding()) return std::make_unique<StoredChannel>(recording, channel, *encoding);
  // Decoded: all channels a block at a time, the sync channel kept.
  std::vector<float> decoded;
  decoded.reserve(static_cast<std::size_t>(recording.frame_count()));
  constexpr std::int64_t kBlockFrames = 1 << 16;
  std::vector<float> block(static_cast<std::size_t>(kBlockFrames * channels));
  for (std::int64_t first = 0;;) {
    const std::int64_t got = recording.ReadFloat(first, kBlockFrames, block.data());
    if (got <= 0) break;
    for (std::int64_t f = 0; f < got; ++f) decoded.push_back(block[static_cast<std::size_t>(f * channels + channel)]);
    first += got;
  }
  return std::make_unique<DecodedChannel>(std::move(decoded));
}

}  // namespace facecap::prep

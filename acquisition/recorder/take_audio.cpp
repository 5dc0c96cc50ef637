#include "acquisition/recorder/take_audio.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/options.h"

namespace facecap::acq {

void TakeAudioOptions::Check() const {
  CheckOption(std::isfinite(max_silence_s) && max_silence_s >= 0, "TakeAudioOptions", "max_silence_s", max_silence_s,
              "must be >= 0");
}

TakeAudio AssembleTakeAudio(const std::vector<AudioBlock>& blocks, const AudioFormat& format, const Frame* first_frame,
                            const TakeAudioOptions& options) {
  options.Check();
  TakeAudio out;
  out.audio.rate_hz = format.rate_hz;
  out.audio.channel_names = format.channel_names;
  out.audio.samples.resize(0, format.channels);
  if (blocks.empty() || format.channels <= 0) return out;

  // Plan: which blocks land where. Samples counted per channel, relative to the first block.
  const std::uint64_t base = blocks.front().first_sample;
  const auto max_silence = static_cast<std::int64_t>(options.max_silence_s * format.rate_hz);
  struct Placed {
    const AudioBlock* block;
    std::int64_t at;
  };
  std::vector<Placed> placed;
  std::int64_t end = 0;
  for (const AudioBlock& block : blocks) {
    if (block.channels != format.channels || block.first_sample < base) {
      ++out.dropped_blocks;
      continue;
    }
    const auto at = static_cast<std::int64_t>(block.first_sample - base);
    if (at < end) {  // a repeat or an overlap: what is already placed stays
      ++out.dropped_blocks;
      continue;
    }
    const std::int64_t hole = at - end;
    if (out.silent_samples + hole > max_silence) {
      out.warnings.push_back(fmt::format(
          "the audio source's sample counter jumped by {} samples at sample {} (more than the {} s of silence allowed in "
          "a take); the audio ends there, the journal keeps the rest",
          hole, end, options.max_silence_s));
      out.dropped_blocks += static_cast<std::int64_t>(&blocks.back() - &block) + 1;
      break;
    }
    out.silent_samples += hole;
    placed.push_back({&block, at});
    end = at + block.frames();
  }
  out.audio.samples.setZero(end, format.channels);
  for (const Placed& p : placed) {
    const std::int64_t frames = p.block->frames();
    std::copy_n(p.block->samples.data(), frames * format.channels, out.audio.samples.data() + p.at * format.channels);
  }
  if (out.silent_samples > 0)
    out.warnings.push_back(fmt::format("{} audio samples ({:.3f} s) the source lost are silence in the take's recording",
                                       out.silent_samples, static_cast<double>(out.silent_samples) / format.rate_hz));

  // Host time of sample 0: each block says where its first sample was captured; the median of
  // what they imply for sample 0 is robust to the odd late stamp.
  if (first_frame && first_frame->received_ns != 0) {
    std::vector<double> zero_ns;
    for (const Placed& p : placed)
      if (p.block->host_ns != 0)
        zero_ns.push_back(static_cast<double>(p.block->host_ns) - static_cast<double>(p.at) * 1e9 / format.rate_hz);
    if (!zero_ns.empty()) {
      std::nth_element(zero_ns.begin(), zero_ns.begin() + static_cast<std::ptrdiff_t>(zero_ns.size() / 2), zero_ns.end());
      out.frame0_offset_s = (static_cast<double>(first_frame->received_ns) - zero_ns[zero_ns.size() / 2]) * 1e-9;
    }
  }
  return out;
}

}  // namespace facecap::acq

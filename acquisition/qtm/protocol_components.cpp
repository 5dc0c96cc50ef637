// The StreamFrames / GetCurrentFrame component list with its channel selections
// ("Analog:1,2,3-6,16"), and choosing the selected channels out of analog blocks.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>

#include "acquisition/qtm/protocol.h"

namespace facecap::acq::qtm {
namespace {

// A whole number >= 1 that fits the channel numbering; false otherwise.
bool ParseChannelNumber(std::string_view text, std::uint32_t& value) {
  if (text.empty() || text.size() > 9) return false;
  std::uint32_t v = 0;
  for (const char c : text) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + static_cast<std::uint32_t>(c - '0');
  }
  if (v == 0) return false;
  value = v;
  return true;
}

// "1,2,3-6,16" → {1,2,3,4,5,6,16}; throws ProtocolError(offset = token index) when malformed.
std::vector<std::uint32_t> ParseChannelList(std::string_view list, std::size_t token_index) {
  std::vector<std::uint32_t> channels;
  auto bad = [&](const std::string& why) {
    return ProtocolError("channel list '" + std::string(list) + "' " + why, token_index);
  };
  std::size_t pos = 0;
  while (pos <= list.size()) {
    std::size_t end = list.find(',', pos);
    if (end == std::string_view::npos) end = list.size();
    const std::string_view item = list.substr(pos, end - pos);
    const std::size_t dash = item.find('-');
    std::uint32_t first = 0, last = 0;
    if (dash == std::string_view::npos) {
      if (!ParseChannelNumber(item, first)) throw bad("must hold channel numbers >= 1 separated by ','");
      last = first;
    } else if (!ParseChannelNumber(item.substr(0, dash), first) || !ParseChannelNumber(item.substr(dash + 1), last) ||
               last < first) {
      throw bad("has a range that is not a-b with 1 <= a <= b");
    }
    if (last - first >= kMaxChannelSelection || channels.size() + (last - first + 1) > kMaxChannelSelection)
      throw bad("selects more than " + std::to_string(kMaxChannelSelection) + " channels");
    for (std::uint32_t c = first; c <= last; ++c) channels.push_back(c);
    pos = end + 1;
  }
  std::sort(channels.begin(), channels.end());
  channels.erase(std::unique(channels.begin(), channels.end()), channels.end());
  return channels;
}

}  // namespace

std::vector<ComponentRequest> ParseComponentRequests(std::string_view text) {
  std::vector<ComponentRequest> out;
  std::size_t index = 0, pos = 0;
  while (pos < text.size()) {
    while (pos < text.size() && std::isspace(static_cast<unsigned char>(text[pos]))) ++pos;
    std::size_t end = pos;
    while (end < text.size() && !std::isspace(static_cast<unsigned char>(text[end]))) ++end;
    if (end == pos) break;
    const std::string_view raw = text.substr(pos, end - pos);
    std::string name = Lower(raw);
    std::string_view option;
    // "Analog:1,2", "AnalogSingle:3", "Skeleton:global": the suffix selects channels/variants.
    if (const std::size_t colon = name.find(':'); colon != std::string::npos) {
      option = raw.substr(colon + 1);
      name.resize(colon);
    }
    ComponentRequest request;
    bool found = false;
    for (std::uint32_t t = 1; t <= static_cast<std::uint32_t>(ComponentType::kEyeTracker) && !found; ++t) {
      if (Lower(ToString(static_cast<ComponentType>(t))) == name) {
        request.type = static_cast<ComponentType>(t);
        found = true;
      }
    }
    if (!found) throw ProtocolError("unknown component '" + std::string(raw) + "'", index);
    if (request.type == ComponentType::kAnalog || request.type == ComponentType::kAnalogSingle) {
      if (raw.find(':') != std::string_view::npos) request.channels = ParseChannelList(option, index);
    }
    out.push_back(std::move(request));
    ++index;
    pos = end;
  }
  if (out.empty()) throw ProtocolError("empty component list", 0);
  return out;
}

std::vector<ComponentType> ParseComponentList(std::string_view text) {
  std::vector<ComponentType> out;
  for (const ComponentRequest& request : ParseComponentRequests(text)) out.push_back(request.type);
  return out;
}

std::vector<AnalogBlock> SelectAnalogChannels(std::span<const AnalogBlock> blocks, std::span<const std::uint32_t> channels,
                                              const AnalogSnapshot* numbering) {
  // Where each device's channel 1 sits in the stream-wide numbering.
  std::vector<std::pair<std::uint32_t, std::uint64_t>> first_channel;  // device id → first number
  std::uint64_t next = 1;
  for (const AnalogBlock& b : numbering ? std::span<const AnalogBlock>(numbering->latest) : blocks) {
    first_channel.emplace_back(b.device_id, next);
    next += b.channel_count;
  }
  std::vector<AnalogBlock> out;
  for (const AnalogBlock& block : blocks) {
    const auto it = std::find_if(first_channel.begin(), first_channel.end(),
                                 [&](const auto& entry) { return entry.first == block.device_id; });
    if (it == first_channel.end()) continue;
    AnalogBlock selected;
    selected.device_id = block.device_id;
    selected.first_sample = block.first_sample;
    selected.samples_per_channel = block.samples_per_channel;
    for (std::uint32_t c = 0; c < block.channel_count; ++c) {
      if (!channels.empty() && !std::binary_search(channels.begin(), channels.end(), it->second + c)) continue;
      ++selected.channel_count;
      for (std::uint32_t s = 0; s < block.samples_per_channel; ++s) {
        const std::size_t at = static_cast<std::size_t>(c) * block.samples_per_channel + s;
        selected.samples.push_back(at < block.samples.size() ? block.samples[at] : std::nanf(""));
      }
    }
    if (selected.channel_count > 0) out.push_back(std::move(selected));
  }
  return out;
}

}  // namespace facecap::acq::qtm

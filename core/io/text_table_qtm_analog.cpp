// QTM analog export (`<name>_a.tsv`), the analog half of core/io/qtm_tsv.h.
//
// Header keys TOT_NO_OF_CHAN, NO_OF_CALC_CHAN, TIME_STAMP, DESCRIPTION, DATA_INCLUDED, CHANNEL_NAMES,
// CHANNEL_GAIN, CHANNEL_FREQUENCIES and CHANNEL_SAMPLE_COUNTS are all optional; an optional column
// header `SAMPLE TIME <names…>` follows. Row i holds sample i of every channel; channels with a lower
// rate (fewer samples) leave their trailing fields empty or the row short. Rules:
// - a channel ends at its first empty field; a value after that is an error (a hole in a channel);
// - CHANNEL_SAMPLE_COUNTS and TOT_NO_OF_CHAN must agree with the data (a lying count is an error);
// - NaN text is kept as a NaN sample, ±Inf is an error;
// - the rate of a channel is its CHANNEL_FREQUENCIES entry, else FREQUENCY, else the TIME column.
#include <algorithm>
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/qtm_tsv.h"
#include "core/io/text_table.h"

namespace facecap::io {
namespace {

using text::Field;

struct AnalogHeader {
  std::optional<std::int64_t> channels;
  std::uint64_t channels_line = 0;
  std::optional<std::vector<std::string>> names;
  std::uint64_t names_line = 0;
  std::vector<double> frequencies;
  std::uint64_t frequencies_line = 0;
  std::vector<std::int64_t> sample_counts;
  std::uint64_t counts_line = 0;
  std::optional<double> frequency;
  bool has_columns = false;
  std::size_t leading_columns = 0;  // SAMPLE and TIME before the channels
};

bool IsAnalogKey(std::string_view key) {
  for (std::string_view known : {"TOT_NO_OF_CHAN", "NO_OF_CALC_CHAN", "TIME_STAMP", "DESCRIPTION", "DATA_INCLUDED",
                                 "CHANNEL_NAMES", "CHANNEL_GAIN", "CHANNEL_FREQUENCIES", "CHANNEL_SAMPLE_COUNTS",
                                 "FREQUENCY", "NO_OF_SAMPLES", "FILE_VERSION", "BOARD_NAME", "NO_OF_CHANNELS"})
    if (key == known) return true;
  return false;
}

std::vector<std::string_view> Values(const std::vector<std::string_view>& fields) {
  std::vector<std::string_view> values(fields.begin() + 1, fields.end());
  if (!values.empty() && values.back().empty()) values.pop_back();
  return values;
}

void ParseAnalogKey(const std::vector<std::string_view>& fields, std::uint64_t line, const std::string& source,
                    AnalogHeader& header) {
  const std::string_view key = fields[0];
  const std::vector<std::string_view> values = Values(fields);
  if (key == "TOT_NO_OF_CHAN") {
    std::int64_t count = 0;
    if (values.empty() || !ParseInt64(values[0], count) || count < 0)
      throw FormatError::AtLine(source, line, "a channel count >= 0 after TOT_NO_OF_CHAN");
    header.channels = count;
    header.channels_line = line;
  } else if (key == "CHANNEL_NAMES") {
    header.names.emplace(values.begin(), values.end());
    header.names_line = line;
  } else if (key == "CHANNEL_FREQUENCIES") {
    header.frequencies_line = line;
    for (auto value : values) {
      double rate = 0;
      if (!ParseDouble(value, rate) || !text::IsSaneRate(rate))
        throw FormatError::AtLine(source, line, fmt::format("channel rates of 1e-6 to 1e9 Hz (got \"{}\")", value));
      header.frequencies.push_back(rate);
    }
  } else if (key == "CHANNEL_SAMPLE_COUNTS") {
    header.counts_line = line;
    for (auto value : values) {
      std::int64_t count = 0;
      if (!ParseInt64(value, count) || count < 0)
        throw FormatError::AtLine(source, line, fmt::format("sample counts >= 0 (got \"{}\")", value));
      header.sample_counts.push_back(count);
    }
  } else if (key == "FREQUENCY") {
    double rate = 0;
    if (!values.empty() && ParseDouble(values[0], rate) && text::IsSaneRate(rate)) header.frequency = rate;
  }
  // CHANNEL_GAIN, TIME_STAMP, DESCRIPTION…: the values in the rows are already in physical units.
}

void CheckCount(std::size_t got, std::size_t channels, const char* what, std::uint64_t line,
                const std::string& source) {
  if (got != channels)
    throw FormatError::AtLine(source, line, fmt::format("{} values for {} channels; got {}", what, channels, got));
}

}  // namespace

std::vector<core::AnalogChannel> ParseQtmAnalogTsv(std::string_view input, const std::string& source) {
  const std::string_view body = StripUtf8Bom(input);
  const char* p = body.data();
  const char* const end = p + body.size();
  AnalogHeader header;
  std::vector<std::string> column_names;
  std::vector<std::string_view> fields;
  std::uint64_t line = 0;
  while (p != end) {
    const std::string_view text_line(p, static_cast<std::size_t>(text::LineEnd(p, end) - p));
    if (!Trim(text_line).empty()) {
      text::SplitTabs(text_line, fields);
      const std::string_view first = fields[0];
      if (text::StartsDataRow(first)) break;
      if (fields.size() > 1 && fields.back().empty()) fields.pop_back();
      const bool names_only = header.names && std::equal(fields.begin(), fields.end(), header.names->begin(),
                                                          header.names->end());
      if (IsAnalogKey(first)) {
        ParseAnalogKey(fields, line + 1, source, header);
      } else if (!header.has_columns && (EqualsIgnoreCase(first, "SAMPLE") || names_only)) {
        // The column header: SAMPLE TIME names…, or the names alone.
        header.has_columns = true;
        if (EqualsIgnoreCase(first, "SAMPLE"))
          header.leading_columns = fields.size() > 1 && EqualsIgnoreCase(fields[1], "TIME") ? 2 : 1;
        column_names.assign(fields.begin() + static_cast<std::ptrdiff_t>(header.leading_columns), fields.end());
      }
      // Unknown keys are skipped: newer QTM versions add some.
    }
    ++line;
    p = text::NextLine(p, end);
  }

  // Channel count and names.
  std::size_t channels = 0;
  if (header.names) channels = header.names->size();
  else if (header.has_columns) channels = column_names.size();
  else if (header.channels) {
    // Only the count: every channel would need at least a byte in the rows, so a count beyond the
    // data cannot be true (and must not make us allocate).
    if (*header.channels > end - p)
      throw FormatError::AtLine(source, header.channels_line,
                                fmt::format("TOT_NO_OF_CHAN = {} channels, more than the rows can hold; add "
                                            "CHANNEL_NAMES",
                                            *header.channels));
    channels = static_cast<std::size_t>(*header.channels);
  } else if (p != end) {
    SplitInto(std::string_view(p, static_cast<std::size_t>(text::LineEnd(p, end) - p)), '\t', fields);
    if (fields.size() > 1 && fields.back().empty()) fields.pop_back();
    channels = fields.size();
  }
  if (header.channels && static_cast<std::int64_t>(channels) != *header.channels)
    throw FormatError::AtLine(source, header.channels_line,
                              fmt::format("TOT_NO_OF_CHAN = {} channels; the names or columns give {}",
                                          *header.channels, channels));
  if (header.names && header.has_columns && column_names != *header.names)
    throw FormatError::AtLine(source, header.names_line, "the same channel names in CHANNEL_NAMES and the column header");
  if (!header.frequencies.empty()) CheckCount(header.frequencies.size(), channels, "CHANNEL_FREQUENCIES", header.frequencies_line, source);
  if (!header.sample_counts.empty()) CheckCount(header.sample_counts.size(), channels, "CHANNEL_SAMPLE_COUNTS", header.counts_line, source);
  // Without a column header, rows of channels + 2 fields carry SAMPLE and TIME first.
  std::size_t leading = header.leading_columns;
  if (!header.has_columns && p != end) {
    SplitInto(std::string_view(p, static_cast<std::size_t>(text::LineEnd(p, end) - p)), '\t', fields);
    if (fields.size() > 1 && fields.back().empty()) fields.pop_back();
    if (fields.size() == channels + 2) leading = 2;
  }

  std::vector<core::AnalogChannel> result(channels);
  for (std::size_t c = 0; c < channels; ++c)
    result[c].name = header.names ? (*header.names)[c] : header.has_columns ? column_names[c] : fmt::format("Analog {}", c + 1);
  // Reserve from the counts, but never more than the bytes left could hold (≥ 2 bytes a sample).
  const auto bytes_left = static_cast<std::int64_t>(end - p);
  for (std::size_t c = 0; c < channels && c < header.sample_counts.size(); ++c)
    result[c].samples.reserve(static_cast<std::size_t>(
        std::min<std::int64_t>(header.sample_counts[c], bytes_left / (2 * static_cast<std::int64_t>(channels)) + 1)));
  std::vector<char> ended(channels, 0);
  const std::size_t expected_fields = leading + channels;
  std::int64_t rows = 0;
  double first_time = 0, last_time = 0;
  const bool have_time = leading == 2;
  while (p != end) {
    ++line;
    if (text::IsLineEnd(*p)) {
      p = text::NextLine(p, end);
      continue;
    }
    if (expected_fields == 0) throw FormatError::AtLine(source, line, "no data rows: the file declares no channels");
    std::size_t column = 0;
    while (true) {
      if (column < leading) {
        double value = 0;
        const Field status = text::ScanNumber(p, end, value);
        if (status != Field::kValue || !std::isfinite(value))
          throw FormatError::AtLine(source, line, fmt::format("a number in field {} ({})", column + 1,
                                                              column == 0 ? "SAMPLE" : "TIME"));
        // Rows give sample and time first; only TIME (the second) says anything about the rate.
        if (column == 1) {
          if (rows == 0) first_time = value;
          last_time = value;
        }
      } else {
        const std::size_t c = column - leading;
        float value = 0;
        const Field status = text::ScanNumber(p, end, value);
        if (status == Field::kBad || (status == Field::kValue && std::isinf(value)))
          throw FormatError::AtLine(source, line, fmt::format("a finite number or nothing in field {} (channel "
                                                              "\"{}\"); decimal commas are not supported",
                                                              column + 1, result[c].name));
        if (status == Field::kEmpty) {
          ended[c] = 1;
        } else {
          if (ended[c])
            throw FormatError::AtLine(source, line, fmt::format("no samples after the end of channel \"{}\" "
                                                                "(it had an empty field earlier)", result[c].name));
          result[c].samples.push_back(value);
        }
      }
      ++column;
      if (text::AtLineEnd(p, end)) break;
      ++p;
      if (column == expected_fields) {
        if (text::AtLineEnd(p, end)) break;
        throw FormatError::AtLine(source, line, fmt::format("{} fields; the row has more", expected_fields));
      }
    }
    if (column < leading) throw FormatError::AtLine(source, line, "SAMPLE and TIME fields");
    for (std::size_t c = column - leading; c < channels; ++c) ended[c] = 1;  // a short row ends channels
    ++rows;
    p = text::NextLine(p, end);
  }

  for (std::size_t c = 0; c < channels; ++c) {
    auto& channel = result[c];
    if (c < header.sample_counts.size() && static_cast<std::int64_t>(channel.samples.size()) != header.sample_counts[c])
      throw FormatError::AtLine(source, header.counts_line,
                                fmt::format("{} samples for channel \"{}\" (CHANNEL_SAMPLE_COUNTS); the rows hold {}",
                                            header.sample_counts[c], channel.name, channel.samples.size()));
    if (c < header.frequencies.size()) channel.rate_hz = header.frequencies[c];
    else if (header.frequency) channel.rate_hz = *header.frequency;
    else if (have_time && rows >= 2 && last_time > first_time) channel.rate_hz = text::RateFromTimes(rows, first_time, last_time);
    if (!text::IsSaneRate(channel.rate_hz))
      throw FormatError::AtLine(source, std::max<std::uint64_t>(header.frequencies_line, 1),
                                "CHANNEL_FREQUENCIES (or FREQUENCY, or a TIME column) to know the analog rates");
  }
  return result;
}

std::vector<core::AnalogChannel> ReadQtmAnalogTsv(const std::filesystem::path& path) {
  return ParseQtmAnalogTsv(ReadFileBytes(path), path.string());
}

std::string SerializeQtmAnalogTsv(const core::Take& take) {
  std::size_t rows = 0;
  double max_rate = 0;
  for (const auto& channel : take.analog) {
    rows = std::max(rows, channel.samples.size());
    max_rate = std::max(max_rate, channel.rate_hz);
    if (!(channel.rate_hz > 0) || !std::isfinite(channel.rate_hz))
      throw Error(fmt::format("cannot write analog channel \"{}\": its rate {} Hz must be > 0", channel.name,
                              channel.rate_hz));
  }
  const std::size_t channels = take.analog.size();
  text::Builder out(rows * (channels * 12 + 24) + 4096);
  const auto meta = [&](const char* key, std::string_view fallback) -> std::string_view {
    const auto it = take.metadata.find(key);
    return it != take.metadata.end() ? std::string_view(it->second) : fallback;
  };
  // Empty names would vanish as trailing empty fields; name them instead.
  const auto name = [&](std::size_t c) {
    return take.analog[c].name.empty() ? fmt::format("Analog {}", c + 1) : take.analog[c].name;
  };
  const auto list_line = [&](std::string_view key, auto&& put) {
    out.Put(key);
    for (std::size_t c = 0; c < channels; ++c) {
      out.Reserve(text::Builder::kNumberBytes + 1);
      out.Put('\t');
      put(c);
    }
    out.Put('\n');
  };
  out.Reserve(64);
  out.Put("TOT_NO_OF_CHAN\t");
  out.PutInt(static_cast<std::int64_t>(channels));
  out.Put("\nNO_OF_CALC_CHAN\t0\nTIME_STAMP\t");
  out.PutFieldText(meta("time_stamp", ""));
  out.Put('\t');
  out.PutFieldText(meta("time_stamp_s", "0"));
  out.Put("\nDESCRIPTION\t--\nDATA_INCLUDED\tAnalog\n");
  list_line("CHANNEL_NAMES", [&](std::size_t c) { out.PutFieldText(name(c)); });
  list_line("CHANNEL_GAIN", [&](std::size_t) { out.Put('1'); });
  list_line("CHANNEL_FREQUENCIES", [&](std::size_t c) { out.PutDouble(take.analog[c].rate_hz); });
  list_line("CHANNEL_SAMPLE_COUNTS",
            [&](std::size_t c) { out.PutInt(static_cast<std::int64_t>(take.analog[c].samples.size())); });
  out.Put("SAMPLE\tTIME");
  for (std::size_t c = 0; c < channels; ++c) {
    out.Put('\t');
    out.PutFieldText(name(c));
  }
  out.Put('\n');
  const std::size_t row_bytes = (channels + 2) * (text::Builder::kNumberBytes + 1) + 2;
  for (std::size_t i = 0; i < rows; ++i) {
    out.Reserve(row_bytes);
    out.PutInt(static_cast<std::int64_t>(i + 1));
    out.Put('\t');
    out.PutDouble(static_cast<double>(i) / max_rate);  // TIME follows the fastest channel
    for (std::size_t c = 0; c < channels; ++c) {
      out.Put('\t');
      const auto& samples = take.analog[c].samples;
      if (i >= samples.size()) continue;  // a slower channel has ended: empty field
      if (std::isinf(samples[i]))
        throw Error(fmt::format("cannot write analog channel \"{}\": sample {} is infinite", name(c), i));
      out.PutFloat(samples[i]);
    }
    out.Put('\n');
  }
  return out.Finish();
}

}  // namespace facecap::io

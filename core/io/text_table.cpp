#include "core/io/text_table.h"

#include "core/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/io/file_util.h"

namespace facecap::io::text {

const char* LineEnd(const char* p, const char* end) {
  const auto* lf = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
  const char* stop = lf ? lf : end;
  // A CR before the LF ends the line too (CRLF, or an old Mac file's lone CR).
  const auto* cr = static_cast<const char*>(std::memchr(p, '\r', static_cast<std::size_t>(stop - p)));
  return cr ? cr : stop;
}

const char* NextLine(const char* p, const char* end) {
  p = LineEnd(p, end);
  if (p == end) return end;
  if (*p == '\r' && p + 1 != end && p[1] == '\n') return p + 2;
  return p + 1;
}

std::int64_t CountNonEmptyLines(const char* p, const char* end) {
  // Counted on LF only (memchr speed); a file of lone CRs is counted on CR. Mixed endings may
  // undercount, so callers treat the result as a sizing hint and still grow when it runs out.
  const char terminator = std::memchr(p, '\n', static_cast<std::size_t>(end - p)) ? '\n' : '\r';
  std::int64_t lines = 0;
  while (p != end) {
    if (!IsLineEnd(*p)) ++lines;
    const auto* next = static_cast<const char*>(std::memchr(p, terminator, static_cast<std::size_t>(end - p)));
    if (!next) break;
    p = next + 1;
  }
  return lines;
}

bool StartsDataRow(std::string_view field) {
  field = Trim(field);
  if (!field.empty() && (field[0] == '+' || field[0] == '-')) field.remove_prefix(1);
  if (field.empty()) return true;
  if ((field[0] >= '0' && field[0] <= '9') || field[0] == '.') return true;
  const std::string_view head = field.substr(0, 3);
  return EqualsIgnoreCase(head, "nan") || EqualsIgnoreCase(head, "inf");
}

double RateFromTimes(std::int64_t rows, double first_time, double last_time) {
  const double rate = static_cast<double>(rows - 1) / (last_time - first_time);
  const double whole = std::round(rate);
  return whole > 0 && std::abs(rate - whole) < 5e-4 * rate ? whole : rate;
}

std::string_view TakeField(const char*& p, const char* end) {
  const char* start = p;
  SkipField(p, end);
  return Trim(std::string_view(start, static_cast<std::size_t>(p - start)));
}

void SplitTabs(std::string_view line, std::vector<std::string_view>& fields) {
  SplitInto(line, '\t', fields);
  for (auto& field : fields) field = Trim(field);
}

Builder::Builder(std::size_t expected_bytes) {
  buffer_.resize(std::max<std::size_t>(expected_bytes, 4096));
  cursor_ = buffer_.data();
  limit_ = cursor_ + buffer_.size();
}

void Builder::Grow(std::size_t bytes) {
  const std::size_t used = static_cast<std::size_t>(cursor_ - buffer_.data());
  buffer_.resize(std::max(buffer_.size() + buffer_.size() / 2, used + bytes + 4096));
  cursor_ = buffer_.data() + used;
  limit_ = buffer_.data() + buffer_.size();
}

void Builder::PutFieldText(std::string_view text) {
  Reserve(text.size());
  for (char c : text) Put(c == '\t' || c == '\n' || c == '\r' ? ' ' : c);
}

void Builder::PutMarkerRow(const float* row, const std::vector<std::string>& names, std::string_view missing,
                           std::string_view format, std::int64_t frame_number) {
  for (std::size_t m = 0; m < names.size(); ++m) {
    const float* xyz = row + 3 * m;
    if (std::isnan(xyz[0]) || std::isnan(xyz[1]) || std::isnan(xyz[2])) {
      Put(missing);
      continue;
    }
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(xyz[c]))
        throw Error(fmt::format("cannot write marker \"{}\" at frame {} to {}: its position is infinite", names[m],
                                frame_number, format));
      Put('\t');
      PutFloat(xyz[c]);
    }
  }
}

std::string Builder::Finish() {
  buffer_.resize(static_cast<std::size_t>(cursor_ - buffer_.data()));
  cursor_ = limit_ = nullptr;
  return std::move(buffer_);
}

}  // namespace facecap::io::text

#include "experiment/answers.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "core/error.h"
#include "core/io/file_util.h"

namespace facecap::experiment {
namespace fs = std::filesystem;

namespace {

[[noreturn]] void Fail(const std::string& what, const fs::path& path) {
  throw IoError(what + " " + path.string() + ": " + std::strerror(errno));
}

void WriteAll(int fd, std::string_view bytes, const fs::path& path) {
  while (!bytes.empty()) {
    const ssize_t written = ::write(fd, bytes.data(), bytes.size());
    if (written < 0) {
      if (errno == EINTR) continue;
      Fail("cannot append to", path);
    }
    bytes.remove_prefix(static_cast<std::size_t>(written));
  }
}

void SyncFolder(const fs::path& folder) {
  const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) Fail("cannot open the folder", folder);
  const int status = ::fsync(fd);
  ::close(fd);
  if (status != 0) Fail("cannot flush the folder", folder);
}

}  // namespace

std::string FormatAnswerRow(const Answer& a) {
  char seconds[32];
  std::snprintf(seconds, sizeof seconds, "%.3f", a.response_time_s);
  return a.listener + "," + std::to_string(a.trial) + "," + a.stimulus + "," + a.sentence + "," + a.emotion + "," +
         a.answer + "," + seconds + "," + std::to_string(a.replays) + "," + a.answered_utc + "\n";
}

ParsedAnswers ParseAnswers(std::string_view bytes, const std::string& source) {
  ParsedAnswers parsed;
  // Only newline-terminated rows count: the rest is a write a crash cut short.
  const std::size_t end = bytes.rfind('\n');
  const std::string_view whole = end == std::string_view::npos ? std::string_view() : bytes.substr(0, end + 1);
  parsed.complete_bytes = whole.size();
  parsed.torn_tail = whole.size() < bytes.size();
  io::LineReader lines(whole);
  std::string_view line;
  if (!lines.Next(line) || io::Trim(io::StripUtf8Bom(line)) != kAnswersHeader) {
    if (whole.empty()) return parsed;  // not even the header made it: no answers
    throw FormatError::AtLine(source, 1, std::string("the header \"") + kAnswersHeader + "\"");
  }
  std::vector<std::string_view> fields;
  while (lines.Next(line)) {
    if (io::Trim(line).empty()) continue;
    const auto at = lines.line_number();
    io::SplitInto(line, ',', fields);
    if (fields.size() != 9)
      throw FormatError::AtLine(source, at, "9 fields (" + std::string(kAnswersHeader) + "), found " + std::to_string(fields.size()));
    Answer a;
    std::int64_t trial = 0, replays = 0;
    a.listener = io::Trim(fields[0]);
    if (!io::ParseInt64(fields[1], trial)) throw FormatError::AtLine(source, at, "a whole trial number in field 2 (trial)");
    a.trial = static_cast<int>(trial);
    a.stimulus = io::Trim(fields[2]);
    a.sentence = io::Trim(fields[3]);
    a.emotion = io::Trim(fields[4]);
    a.answer = io::Trim(fields[5]);
    if (!io::ParseDouble(fields[6], a.response_time_s) || !(a.response_time_s >= 0))
      throw FormatError::AtLine(source, at, "a response time in seconds >= 0 in field 7 (response_time_s)");
    if (!io::ParseInt64(fields[7], replays) || replays < 0)
      throw FormatError::AtLine(source, at, "a replay count >= 0 in field 8 (replays)");
    a.replays = static_cast<int>(replays);
    a.answered_utc = io::Trim(fields[8]);
    if (a.trial != static_cast<int>(parsed.answers.size()) + 1)
      throw FormatError::AtLine(source, at, "trial " + std::to_string(parsed.answers.size() + 1) + " (answers in trial order)");
    if (a.stimulus.empty() || a.answer.empty())
      throw FormatError::AtLine(source, at, "a stimulus and an answer");
    parsed.answers.push_back(std::move(a));
  }
  return parsed;
}

std::vector<Answer> ReadAnswers(const fs::path& path) { return ParseAnswers(io::ReadFileBytes(path), path.string()).answers; }

AnswerLog::AnswerLog(fs::path path) : path_(std::move(path)) {
  const bool existed = fs::exists(path_);
  if (existed) {
    const ParsedAnswers parsed = ParseAnswers(io::ReadFileBytes(path_), path_.string());
    answers_ = parsed.answers;
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd_ < 0) Fail("cannot open", path_);
    if (parsed.torn_tail || parsed.complete_bytes == 0) {
      if (::ftruncate(fd_, static_cast<off_t>(parsed.complete_bytes)) != 0) Fail("cannot cut the torn last line of", path_);
    }
    if (::lseek(fd_, 0, SEEK_END) < 0) Fail("cannot append to", path_);
    if (parsed.complete_bytes == 0) WriteAll(fd_, std::string(kAnswersHeader) + "\n", path_);
    if (::fdatasync(fd_) != 0) Fail("cannot flush", path_);
    return;
  }
  fs::create_directories(path_.parent_path());
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) Fail("cannot create", path_);
  WriteAll(fd_, std::string(kAnswersHeader) + "\n", path_);
  if (::fsync(fd_) != 0) Fail("cannot flush", path_);
  SyncFolder(path_.parent_path());  // the new file's name is durable too
}

AnswerLog::~AnswerLog() {
  if (fd_ >= 0) ::close(fd_);
}

void AnswerLog::Append(const Answer& answer) {
  if (answer.trial != static_cast<int>(answers_.size()) + 1)
    throw Error(path_.string() + ": answer for trial " + std::to_string(answer.trial) + ", but the next trial is " +
                std::to_string(answers_.size() + 1));
  // One write per row: a crash leaves either the whole row or a torn tail the next open cuts off.
  WriteAll(fd_, FormatAnswerRow(answer), path_);
  if (::fdatasync(fd_) != 0) Fail("cannot flush", path_);
  answers_.push_back(answer);
}

}  // namespace facecap::experiment

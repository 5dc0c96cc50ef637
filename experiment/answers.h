#pragma once
// Listeners' answers: EXP/answers/<listener>.csv, one row per answered trial, appended and
// fdatasync'd as each answer is given, so a crash loses nothing already answered
// (docs/experiment.md, "Answers"). Schema:
//   listener,trial,stimulus,sentence,emotion,answer,response_time_s,replays,answered_utc
// trial is the 1-based position in orders/<listener>.csv; emotion is the stimulus's (the right
// answer), answer the listener's choice; response_time_s is from the end of the stimulus's first
// playing to the choice (s, ms resolution); replays counts extra playings.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace facecap::experiment {

inline constexpr const char* kAnswersHeader =
    "listener,trial,stimulus,sentence,emotion,answer,response_time_s,replays,answered_utc";

struct Answer {
  std::string listener;
  int trial = 0;  // 1-based
  std::string stimulus, sentence, emotion, answer;
  double response_time_s = 0.0;
  int replays = 0;
  std::string answered_utc;
  bool operator==(const Answer&) const = default;
};

// One CSV row with its newline. Fields are plain names (IsPlainName) and numbers, so nothing
// needs quoting; response_time_s is written with three decimals.
std::string FormatAnswerRow(const Answer& answer);

struct ParsedAnswers {
  std::vector<Answer> answers;
  std::size_t complete_bytes = 0;  // up to the end of the last whole row
  bool torn_tail = false;          // bytes after it without a newline (a write a crash cut short)
};
// Throws FormatError naming the file and the line: a wrong header, a row of another field count,
// a number that does not parse, trials out of sequence (1, 2, 3 …), a negative response time.
// An unterminated last line is not an answer (torn_tail), whatever it holds.
ParsedAnswers ParseAnswers(std::string_view bytes, const std::string& source);
std::vector<Answer> ReadAnswers(const std::filesystem::path& path);

// The answers file of one listener, open for appending.
class AnswerLog {
 public:
  // Creates the file (header, fsync'd with its folder) or opens an existing one, reading its
  // answers; a torn last line is cut off so the next row starts on a line of its own. Throws
  // IoError / FormatError naming the file.
  explicit AnswerLog(std::filesystem::path path);
  ~AnswerLog();
  AnswerLog(const AnswerLog&) = delete;
  AnswerLog& operator=(const AnswerLog&) = delete;

  const std::vector<Answer>& answers() const { return answers_; }
  const std::filesystem::path& path() const { return path_; }
  // One write of the row, then fdatasync: on return the answer is on disk. Throws IoError (the
  // answer is then not counted) or Error when answer.trial is not the next trial.
  void Append(const Answer& answer);

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  std::vector<Answer> answers_;
};

}  // namespace facecap::experiment

#pragma once
// One listener's session of an experiment, without a window: the listener's order, the answers
// already given (a reopened session resumes at the first unanswered trial) and the answer log
// that puts every answer on disk before the next stimulus is shown. The listener window
// (viewer/listener_window.h) is a face over this.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "experiment/answers.h"
#include "experiment/experiment_design.h"

namespace facecap::experiment {

class ListenerSession {
 public:
  // Throws what LoadExperiment / ReadOrder / AnswerLog throw; Error naming the listeners the
  // experiment has when `listener` is not one of them, or when the answers on disk are not those
  // of the listener's order (another stimulus at a trial).
  ListenerSession(std::filesystem::path exp, std::string listener);

  const Experiment& experiment() const { return experiment_; }
  const std::filesystem::path& exp() const { return exp_; }
  const std::string& listener() const { return listener_; }
  int trial_count() const { return static_cast<int>(order_.size()); }
  int answered() const { return static_cast<int>(log_->answers().size()); }
  bool finished() const { return answered() >= trial_count(); }
  // The stimulus of the next unanswered trial (answered() + 1). Precondition: !finished().
  const Stimulus& current() const;
  const std::vector<std::string>& categories() const { return experiment_.design.answers; }
  bool replay_allowed() const { return experiment_.design.replay_allowed; }
  std::filesystem::path VideoPath(const Stimulus& stimulus) const { return exp_ / stimulus.video; }
  std::filesystem::path AudioPath(const Stimulus& stimulus) const { return exp_ / stimulus.audio; }

  // Records the answer to the current trial (on disk on return) and moves to the next. Throws
  // Error for a category not in categories(), a replay when the design allows none, or a
  // finished session; IoError when it cannot be written (the trial stays unanswered).
  void Answer(const std::string& category, double response_time_s, int replays);

 private:
  std::filesystem::path exp_;
  std::string listener_;
  Experiment experiment_;
  std::vector<std::string> order_;
  std::unique_ptr<AnswerLog> log_;
};

}  // namespace facecap::experiment

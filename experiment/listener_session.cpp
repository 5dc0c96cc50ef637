#include "experiment/listener_session.h"

#include <algorithm>

#include "core/error.h"
#include "core/utc_time.h"
#include "experiment/trial_order.h"

namespace facecap::experiment {

ListenerSession::ListenerSession(std::filesystem::path exp, std::string listener)
    : exp_(std::move(exp)), listener_(std::move(listener)), experiment_(LoadExperiment(exp_)) {
  const auto& ids = experiment_.listener_ids;
  if (std::find(ids.begin(), ids.end(), listener_) == ids.end()) {
    std::string known;
    for (const auto& id : ids) known += (known.empty() ? "" : ", ") + id;
    throw Error("experiment " + exp_.string() + " has no listener \"" + listener_ + "\" (its listeners: " + known + ")");
  }
  std::vector<std::string> stimulus_ids;
  for (const auto& s : experiment_.stimuli) stimulus_ids.push_back(s.id);
  order_ = ReadOrder(OrderPath(exp_, listener_), stimulus_ids);
  log_ = std::make_unique<AnswerLog>(AnswersPath(exp_, listener_));
  const auto& answers = log_->answers();
  if (answers.size() > order_.size())
    throw Error(log_->path().string() + " holds " + std::to_string(answers.size()) + " answers for an order of " +
                std::to_string(order_.size()) + " trials");
  for (const auto& a : answers)
    if (a.stimulus != order_[static_cast<std::size_t>(a.trial - 1)] || a.listener != listener_)
      throw Error(log_->path().string() + ": trial " + std::to_string(a.trial) + " answers " + a.stimulus +
                  " but orders/" + listener_ + ".csv shows " + order_[static_cast<std::size_t>(a.trial - 1)] +
                  " there; these answers are not this listener's");
}

const Stimulus& ListenerSession::current() const {
  if (finished()) throw Error("listener " + listener_ + " has answered every trial");
  return *experiment_.FindStimulus(order_[static_cast<std::size_t>(answered())]);
}

void ListenerSession::Answer(const std::string& category, double response_time_s, int replays) {
  const Stimulus& stimulus = current();
  const auto& options = categories();
  if (std::find(options.begin(), options.end(), category) == options.end())
    throw Error("\"" + category + "\" is not an answer category of this experiment");
  if (replays > 0 && !replay_allowed()) throw Error("this experiment's design allows no replays");
  experiment::Answer answer;
  answer.listener = listener_;
  answer.trial = answered() + 1;
  answer.stimulus = stimulus.id;
  answer.sentence = stimulus.sentence;
  answer.emotion = stimulus.emotion;
  answer.answer = category;
  answer.response_time_s = std::max(0.0, response_time_s);
  answer.replays = std::max(0, replays);
  answer.answered_utc = core::UtcNow();
  log_->Append(answer);
}

}  // namespace facecap::experiment

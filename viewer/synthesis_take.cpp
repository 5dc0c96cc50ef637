#include "viewer/synthesis_take.h"

#include <algorithm>
#include <cmath>

#include <QString>

namespace facecap::viewer {

std::string NormaliseSentence(const std::string& text) {
  const QString lower = QString::fromUtf8(text.data(), static_cast<qsizetype>(text.size())).toLower();
  QString out;
  bool space = false;
  for (const QChar c : lower) {
    if (c.isLetterOrNumber()) {
      if (space && !out.isEmpty()) out += ' ';
      out += c;
      space = false;
    } else {
      space = true;
    }
  }
  return out.toStdString();
}

const prep::CorpusUtterance* FindRecordedUtterance(const prep::Corpus& corpus, const std::string& text,
                                                   const std::string& emotion) {
  const std::string wanted = NormaliseSentence(text);
  if (wanted.empty()) return nullptr;
  const prep::CorpusUtterance* best = nullptr;
  int best_score = -1;
  for (const auto& u : corpus.utterances) {
    if (NormaliseSentence(u.text) != wanted) continue;
    const int score = 2 * (u.emotion == emotion) + (u.split == "train");
    if (score > best_score) {
      best = &u;
      best_score = score;
    }
  }
  return best;
}

double SpeechStart(const prep::CorpusUtterance& u) {
  for (std::size_t i = 0; i < u.visemes.size() && i < u.viseme_class.size(); ++i)
    if (u.viseme_class[i] != 0) return u.visemes[i].start_s;
  return 0.0;
}

SynthesisTake BuildSynthesisTake(const SynthesisTakeInput& input, const core::MarkerLayout& layout) {
  SynthesisTake out;
  const core::Take& synth = input.synthesised;
  const int ns = synth.marker_count();
  out.synthesised_markers = ns;
  out.synthesised_frames = synth.frame_count();
  std::vector<std::string> names = synth.marker_names;
  std::int64_t frames = synth.frame_count();
  const prep::CorpusUtterance* rec = input.recorded;
  const int nr = rec && rec->markers.size() > 0 ? static_cast<int>(input.recorded_marker_names.size()) : 0;
  if (nr > 0) {
    const double fps = synth.rate_hz;
    out.recorded_shift = std::llround((input.speech_start_s - SpeechStart(*rec)) * fps);
    frames = std::max(frames, rec->frames() + out.recorded_shift);
    for (const auto& name : input.recorded_marker_names) names.push_back(kRecordedPrefix + name);
  }
  core::Take take(names, frames, synth.rate_hz);
  take.first_frame = 1;
  take.metadata = synth.metadata;
  for (std::int64_t f = 0; f < synth.frame_count(); ++f)
    for (int m = 0; m < ns; ++m) {
      if (!synth.IsPresent(f, m)) continue;
      take.Position(f, m) = synth.Position(f, m);
      take.residuals(f, m) = 0.0f;
      take.flags(f, m) = synth.flags(f, m);
    }
  for (std::int64_t r = 0; nr > 0 && r < rec->frames(); ++r) {
    const std::int64_t f = r + out.recorded_shift;
    if (f < 0 || f >= frames) continue;
    for (int m = 0; m < nr; ++m) {
      const float* p = rec->markers.row(r).data() + 3 * m;
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) continue;
      take.Position(f, ns + m) = Eigen::Vector3f(p[0] + static_cast<float>(input.offset_mm), p[1], p[2]);
      take.residuals(f, ns + m) = 0.0f;
      if (!rec->flags.empty()) take.flags(f, ns + m) = rec->flags[static_cast<std::size_t>(r * nr + m)];
    }
  }

  TakeData& data = out.data;
  data.id = input.id;
  data.synthetic = true;
  data.info.take_id = input.id;
  data.info.rate_hz = take.rate_hz;
  data.info.frames = take.frame_count();
  data.info.extra = {{"synthesised", true}, {"recorded", rec ? rec->id : std::string()}};
  data.roles.assign(take.marker_count(), core::MarkerRole::kOther);
  data.layout_index.assign(take.marker_count(), -1);
  for (int m = 0; m < take.marker_count(); ++m) {
    const bool recorded = m >= ns;
    const int i = layout.Find(recorded ? input.recorded_marker_names[m - ns] : names[m]);
    if (i < 0) continue;
    data.roles[m] = layout.markers[i].role;
    data.layout_index[m] = i;  // both faces get a surface (FaceTriangles: one per copy of a marker)
  }
  data.head_pose = Eigen::MatrixXd::Zero(frames, 12);
  for (std::int64_t f = 0; f < frames; ++f) data.head_pose(f, 0) = data.head_pose(f, 4) = data.head_pose(f, 8) = 1.0;
  data.head = take;
  data.lab = std::move(take);
  return out;
}

}  // namespace facecap::viewer

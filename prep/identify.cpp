#include "prep/identify.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Geometry>

#include "core/error.h"
#include "core/options.h"
#include "prep/hungarian.h"

namespace facecap::prep {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
constexpr double kInf = std::numeric_limits<double>::infinity();
// Cost added when a marker would change channel: keeps the assignment on a continuing track
// when two candidates are about equally close, without overriding a clear jump (a swap moves a
// channel ≥ 10 mm from its own prediction).
constexpr double kSwitchPenaltyMm = 1.0;
// A marker unseen for longer than this is predicted from the head's motion, with a wider gate.
constexpr std::int64_t kVelocityFrames = 2;
constexpr double kGapGateFactor = 1.5;

struct Pose {
  Matrix3d R = Matrix3d::Identity();
  Vector3d t = Vector3d::Zero();
  Vector3d Apply(const Vector3d& p) const { return R * p + t; }
  Vector3d Invert(const Vector3d& p) const { return R.transpose() * (p - t); }
};

// Rigid fit without scale (dst ≈ R·src + t); reflections excluded by umeyama.
Pose FitRigid(const std::vector<Vector3d>& src, const std::vector<Vector3d>& dst) {
  Eigen::Matrix3Xd a(3, src.size()), b(3, dst.size());
  for (std::size_t i = 0; i < src.size(); ++i) a.col(i) = src[i], b.col(i) = dst[i];
  const Eigen::Matrix4d T = Eigen::umeyama(a, b, false);
  Pose pose;
  pose.R = T.topLeftCorner<3, 3>();
  pose.t = T.topRightCorner<3, 1>();
  return pose;
}

// The points of one frame: positions of present channels and which channel each came from.
struct FramePoints {
  std::vector<Vector3d> p;
  std::vector<int> channel;
};

FramePoints PointsAt(const core::Take& take, std::int64_t f, const std::vector<int>& channels) {
  FramePoints out;
  for (int c : channels)
    if (take.IsPresent(f, c)) {
      out.p.push_back(take.Position(f, c).cast<double>());
      out.channel.push_back(c);
    }
  return out;
}

// The neutral template: layout markers with a neutral position.
struct Template {
  std::vector<int> marker;       // layout index
  std::vector<Vector3d> p;       // head frame, mm
  std::vector<int> index_of;     // layout index → template index or −1
  std::vector<char> reference;   // per template entry: rigid with the skull
};

struct Registration {
  bool ok = false;
  Pose pose;
  std::vector<int> point_of;  // per template entry: point index or −1
  double residual_mm = kInf;  // mean distance of the assigned pairs
  int matched = 0;
};

// Gated global assignment of the posed template to the points, then a rigid refit on the pairs;
// a few rounds converge from any pose within the gate (ICP with Hungarian correspondences).
Registration Refine(const Template& tpl, const FramePoints& pts, Pose pose, double tol) {
  Registration reg;
  for (int iter = 0; iter < 6; ++iter) {
    Eigen::MatrixXd cost(tpl.p.size(), pts.p.size());
    for (std::size_t i = 0; i < tpl.p.size(); ++i) {
      const Vector3d q = pose.Apply(tpl.p[i]);
      for (std::size_t j = 0; j < pts.p.size(); ++j) cost(i, j) = (pts.p[j] - q).norm();
    }
    const Assignment a = SolveAssignment(cost, tol);
    std::vector<Vector3d> src, dst;
    double sum = 0.0;
    for (std::size_t i = 0; i < tpl.p.size(); ++i)
      if (a.row_to_col[i] >= 0) {
        src.push_back(tpl.p[i]);
        dst.push_back(pts.p[a.row_to_col[i]]);
        sum += cost(i, a.row_to_col[i]);
      }
    const bool same = reg.point_of == a.row_to_col;
    reg.point_of = a.row_to_col;
    reg.matched = static_cast<int>(src.size());
    reg.residual_mm = src.empty() ? kInf : sum / static_cast<double>(src.size());
    reg.pose = pose;
    if (src.size() < 3 || same) break;
    pose = FitRigid(src, dst);
  }
  return reg;
}

int MinMatched(const Template& tpl) { return std::max(4, static_cast<int>(std::ceil(0.5 * static_cast<double>(tpl.p.size())))); }

bool Better(const Registration& a, const Registration& b) {
  if (a.matched != b.matched) return a.matched > b.matched;
  return a.residual_mm < b.residual_mm;
}

// Template triples to hypothesise correspondences from: large, well-spread triangles first (their
// side lengths are distinctive and change least with expression). Computed once per template.
std::vector<std::array<int, 3>> SeedTriples(const Template& tpl) {
  const int n = static_cast<int>(tpl.p.size());
  std::vector<std::pair<double, std::array<int, 3>>> all;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      for (int c = b + 1; c < n; ++c) {
        const double side = std::min({(tpl.p[a] - tpl.p[b]).norm(), (tpl.p[a] - tpl.p[c]).norm(), (tpl.p[b] - tpl.p[c]).norm()});
        // Rigid (reference) markers keep their distances under any expression: prefer them.
        const int rigid = tpl.reference[a] + tpl.reference[b] + tpl.reference[c];
        all.push_back({side * (1.0 + 0.25 * rigid), {a, b, c}});
      }
  std::sort(all.begin(), all.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
  std::vector<std::array<int, 3>> out;
  for (std::size_t i = 0; i < all.size() && out.size() < 40; ++i) out.push_back(all[i].second);
  return out;
}

// RANSAC over distance-consistent triples: each template triple (a, b, c) is matched with every
// ordered point triple whose three distances agree within the tolerance; each hypothesis is
// scored by the template markers that land within the tolerance of a point, and the best few
// are refined. Stops early once a hypothesis explains most of the template well.
Registration Register(const Template& tpl, const std::vector<std::array<int, 3>>& triples, const FramePoints& pts,
                      double tol) {
  Registration best;
  const int np = static_cast<int>(pts.p.size());
  if (np < 3) return best;
  Eigen::MatrixXd d(np, np);
  for (int i = 0; i < np; ++i)
    for (int j = 0; j < np; ++j) d(i, j) = (pts.p[i] - pts.p[j]).norm();
  const int good_enough = std::max(MinMatched(tpl), static_cast<int>(0.8 * static_cast<double>(tpl.p.size())));
  int hypotheses = 0;
  for (const auto& tri : triples) {
    const double dab = (tpl.p[tri[0]] - tpl.p[tri[1]]).norm(), dac = (tpl.p[tri[0]] - tpl.p[tri[2]]).norm(),
                 dbc = (tpl.p[tri[1]] - tpl.p[tri[2]]).norm();
    Registration tri_best;
    for (int i = 0; i < np; ++i)
      for (int j = 0; j < np; ++j) {
        if (i == j || std::abs(d(i, j) - dab) > tol) continue;
        for (int k = 0; k < np; ++k) {
          if (k == i || k == j || std::abs(d(i, k) - dac) > tol || std::abs(d(j, k) - dbc) > tol) continue;
          const Pose pose = FitRigid({tpl.p[tri[0]], tpl.p[tri[1]], tpl.p[tri[2]]}, {pts.p[i], pts.p[j], pts.p[k]});
          ++hypotheses;
          Registration score;  // quick score: nearest point per template marker
          double sum = 0.0;
          for (const Vector3d& q : tpl.p) {
            const Vector3d x = pose.Apply(q);
            double nearest = kInf;
            for (const Vector3d& p : pts.p) nearest = std::min(nearest, (p - x).squaredNorm());
            if (nearest < tol * tol) ++score.matched, sum += std::sqrt(nearest);
          }
          score.residual_mm = score.matched ? sum / score.matched : kInf;
          score.pose = pose;
          if (Better(score, tri_best)) tri_best = score;
        }
      }
    if (tri_best.matched >= 3) {
      const Registration refined = Refine(tpl, pts, tri_best.pose, tol);
      if (Better(refined, best)) best = refined;
      if (best.matched >= good_enough && best.residual_mm < tol / 2) break;
    }
    if (hypotheses > 20000) break;  // a frame of unrelated points: do not search forever
  }
  best.ok = best.matched >= MinMatched(tpl) && best.residual_mm < tol;
  return best;
}

// Per-marker tracking state.
struct MarkerState {
  std::int64_t last_frame = -1, prev_frame = -1;
  Vector3d last = Vector3d::Zero(), prev = Vector3d::Zero();
  Vector3d local = Vector3d::Zero();  // head-frame position when last seen (or neutral)
  bool has_local = false;
  int last_channel = -1;
};

class Identifier {
 public:
  Identifier(const core::Take& take, const SessionContext& context, const IdentifyOptions& options,
             std::vector<int> channels, std::vector<int> short_channel)
      : take_(take), options_(options), channels_(std::move(channels)), short_(std::move(short_channel)) {
    const auto& layout = context.layout;
    tpl_.index_of.assign(layout.size(), -1);
    for (int m = 0; m < layout.size(); ++m)
      if (layout.markers[m].neutral_mm) {
        tpl_.index_of[m] = static_cast<int>(tpl_.marker.size());
        tpl_.marker.push_back(m);
        tpl_.p.push_back(*layout.markers[m].neutral_mm);
        tpl_.reference.push_back(layout.markers[m].role == core::MarkerRole::kReference);
      }
    markers_ = layout.size();
    assign_.assign(static_cast<std::size_t>(take.frame_count()) * markers_, -1);
    cost_.assign(assign_.size(), 0.0f);
    triples_ = SeedTriples(tpl_);
  }

  const Template& tpl() const { return tpl_; }
  int& At(std::int64_t f, int m) { return assign_[static_cast<std::size_t>(f) * markers_ + m]; }
  float& CostAt(std::int64_t f, int m) { return cost_[static_cast<std::size_t>(f) * markers_ + m]; }
  int registrations = 0;
  double best_residual = kInf;

  // Registers the template at frame f (seeded by `seed` first when given); writes the frame's
  // assignment. Returns the registration.
  Registration RegisterFrame(std::int64_t f, const Pose* seed) {
    const FramePoints pts = PointsAt(take_, f, channels_);
    Registration reg;
    if (seed) reg = Refine(tpl_, pts, *seed, options_.registration_tolerance_mm);
    reg.ok = reg.matched >= MinMatched(tpl_) && reg.residual_mm < options_.registration_tolerance_mm;
    if (!reg.ok) reg = Register(tpl_, triples_, pts, options_.registration_tolerance_mm);
    best_residual = std::min(best_residual, reg.residual_mm);
    if (!reg.ok) return reg;
    ++registrations;
    for (int m = 0; m < markers_; ++m) At(f, m) = -1;
    for (std::size_t i = 0; i < tpl_.p.size(); ++i)
      if (reg.point_of[i] >= 0) {
        At(f, tpl_.marker[i]) = pts.channel[reg.point_of[i]];
        CostAt(f, tpl_.marker[i]) = static_cast<float>((pts.p[reg.point_of[i]] - reg.pose.Apply(tpl_.p[i])).norm());
      }
    return reg;
  }

  // Seeds the state from the assignment at f0 (given) and tracks in direction `step` (±1).
  void Track(std::int64_t f0, int step) {
    std::vector<MarkerState> state(markers_);
    Pose pose;
    bool pose_ok = false;
    for (std::size_t i = 0; i < tpl_.p.size(); ++i) state[tpl_.marker[i]].local = tpl_.p[i], state[tpl_.marker[i]].has_local = true;
    Accept(f0, state, pose, pose_ok);
    const std::int64_t frames = take_.frame_count();
    const double g = options_.gate_mm;
    const double unassigned = kGapGateFactor * g + kSwitchPenaltyMm + 1e-6;
    for (std::int64_t f = f0 + step; f >= 0 && f < frames; f += step) {
      const FramePoints pts = PointsAt(take_, f, channels_);
      if (pts.p.empty()) continue;  // dropped frame: keep the state
      Eigen::MatrixXd cost = Eigen::MatrixXd::Constant(markers_, pts.p.size(), kInf);
      for (int m = 0; m < markers_; ++m) {
        const MarkerState& s = state[m];
        Vector3d pred;
        double gate = g;
        const std::int64_t k = s.last_frame >= 0 ? std::abs(f - s.last_frame) : -1;
        if (k >= 1 && k <= kVelocityFrames) {
          pred = s.last;
          if (s.prev_frame >= 0 && std::abs(s.last_frame - s.prev_frame) == 1) pred += static_cast<double>(k) * (s.last - s.prev);
          if (k > 1) gate *= kGapGateFactor;
        } else if (pose_ok && s.has_local) {
          pred = pose.Apply(s.local);
          gate *= kGapGateFactor;
        } else {
          continue;
        }
        for (std::size_t j = 0; j < pts.p.size(); ++j) {
          const double dist = (pts.p[j] - pred).norm();
          const bool is_short = short_[pts.channel[j]] != 0;
          if (dist > (is_short ? 0.5 * g : gate)) continue;
          cost(m, j) = dist + (pts.channel[j] != s.last_channel ? kSwitchPenaltyMm : 0.0);
        }
      }
      const Assignment a = SolveAssignment(cost, unassigned);
      int matched = 0;
      for (int m = 0; m < markers_; ++m) {
        At(f, m) = a.row_to_col[m] >= 0 ? pts.channel[a.row_to_col[m]] : -1;
        if (a.row_to_col[m] >= 0) {
          ++matched;
          const double c = cost(m, a.row_to_col[m]);
          CostAt(f, m) = static_cast<float>(pts.channel[a.row_to_col[m]] != state[m].last_channel ? c - kSwitchPenaltyMm : c);
        }
      }
      // Lost the face (a long dropout, a fast turn): register again, seeded by the last pose.
      const int enough = MinMatched(tpl_);
      if (matched < std::max(3, static_cast<int>(0.3 * static_cast<double>(pts.p.size()))) &&
          static_cast<int>(pts.p.size()) >= enough && !tpl_.p.empty()) {
        if (RegisterFrame(f, pose_ok ? &pose : nullptr).ok) {
          for (auto& s : state) s.prev_frame = -1;  // velocities across the loss are meaningless
        }
      }
      Accept(f, state, pose, pose_ok);
    }
  }

 private:
  // Takes frame f's assignment into the state: positions, channels, head pose, local offsets.
  void Accept(std::int64_t f, std::vector<MarkerState>& state, Pose& pose, bool& pose_ok) {
    std::vector<Vector3d> ref_src, ref_dst, all_src, all_dst;
    for (int m = 0; m < markers_; ++m) {
      const int c = At(f, m);
      if (c < 0) continue;
      MarkerState& s = state[m];
      const Vector3d p = take_.Position(f, c).cast<double>();
      s.prev = s.last, s.prev_frame = s.last_frame;
      s.last = p, s.last_frame = f, s.last_channel = c;
      const int i = tpl_.index_of[m];
      if (i < 0) continue;
      all_src.push_back(tpl_.p[i]), all_dst.push_back(p);
      if (tpl_.reference[i]) ref_src.push_back(tpl_.p[i]), ref_dst.push_back(p);
    }
    if (ref_src.size() >= 3) {
      pose = FitRigid(ref_src, ref_dst), pose_ok = true;
    } else if (all_src.size() >= 4) {
      pose = FitRigid(all_src, all_dst), pose_ok = true;
    }
    if (!pose_ok) return;
    for (int m = 0; m < markers_; ++m)
      if (At(f, m) >= 0) state[m].local = pose.Invert(state[m].last), state[m].has_local = true;
  }

  const core::Take& take_;
  const IdentifyOptions& options_;
  std::vector<int> channels_;
  std::vector<int> short_;
  Template tpl_;
  std::vector<std::array<int, 3>> triples_;
  int markers_ = 0;
  std::vector<int> assign_;
  std::vector<float> cost_;
};

std::string FormatMm(double v) {
  std::ostringstream out;
  out.precision(1);
  out << std::fixed << v;
  return out.str();
}

}  // namespace

void IdentifyOptions::Check() const {
  CheckOption(gate_mm > 0 && gate_mm <= 100, "identify", "gate_mm", gate_mm, "must be in (0, 100]");
  CheckOption(registration_tolerance_mm > 0 && registration_tolerance_mm <= 100, "identify",
              "registration_tolerance_mm", registration_tolerance_mm, "must be in (0, 100]");
  CheckOption(min_track_frames >= 0, "identify", "min_track_frames", min_track_frames, "must be >= 0");
}

bool NeedsLabelling(const core::Take& take, const core::MarkerLayout& layout) {
  int known = 0;
  for (const auto& name : take.marker_names) known += layout.Find(name) >= 0;
  return 2 * known < std::min(layout.size(), take.marker_count()) || (take.marker_count() > 0 && known == 0);
}

IdentifySummary RunIdentify(PrepTake& take, const SessionContext& context, const IdentifyOptions& options) {
  options.Check();
  const core::Take& in = take.lab;
  const core::MarkerLayout& layout = context.layout;
  const int M = layout.size();
  const std::int64_t frames = in.frame_count();
  IdentifySummary summary;
  summary.was_unlabelled = NeedsLabelling(in, layout);
  summary.tracks_in = in.marker_count();
  const std::string where = "take " + take.id + ", identify: ";

  // Channels that take part, their length (short tracks are ghost suspects) and, for labelled
  // input, the channel each layout marker was recorded in.
  std::vector<int> channels, short_channel(in.marker_count(), 0), own_channel(M, -1);
  for (int c = 0; c < in.marker_count(); ++c) {
    if (!summary.was_unlabelled) {
      const int m = layout.Find(in.marker_names[c]);
      if (m < 0) continue;
      own_channel[m] = c;
    }
    channels.push_back(c);
    std::int64_t n = 0;
    for (std::int64_t f = 0; f < frames; ++f) n += in.IsPresent(f, c);
    short_channel[c] = summary.was_unlabelled && static_cast<double>(n) < options.min_track_frames;
  }
  Identifier id(in, context, options, channels, short_channel);
  if (summary.was_unlabelled && id.tpl().p.size() < 3)
    throw Error(where + "layout " + layout.name + " has fewer than 3 markers with neutral positions; cannot label");

  // The starting frame: for unlabelled takes the best registration among a few early frames
  // with enough points (takes start near neutral); for labelled ones the fullest early frame.
  std::int64_t f0 = -1;
  const bool any_point = std::any_of(channels.begin(), channels.end(), [&](int c) {
    for (std::int64_t f = 0; f < frames; ++f)
      if (in.IsPresent(f, c)) return true;
    return false;
  });
  if (summary.was_unlabelled && any_point) {
    const int need = MinMatched(id.tpl());
    Registration best;
    int tried = 0;
    for (std::int64_t f = 0; f < frames && tried < 8; ++f) {
      if (static_cast<int>(PointsAt(in, f, channels).p.size()) < need) continue;
      ++tried;
      const Registration reg = id.RegisterFrame(f, nullptr);
      if (reg.ok && (f0 < 0 || Better(reg, best))) best = reg, f0 = f;
      if (reg.ok && reg.matched >= static_cast<int>(0.9 * static_cast<double>(id.tpl().p.size())) &&
          reg.residual_mm < options.registration_tolerance_mm / 2)
        break;
      f += 5;  // spread the tries over the first second or so
    }
    // Nothing early: scan the whole take (sparser) before giving up.
    for (std::int64_t f = 0; f0 < 0 && f < frames; f += std::max<std::int64_t>(1, frames / 40)) {
      if (static_cast<int>(PointsAt(in, f, channels).p.size()) < need) continue;
      const Registration reg = id.RegisterFrame(f, nullptr);
      if (reg.ok) best = reg, f0 = f;
    }
    if (f0 < 0) {
      std::string best_text = std::isfinite(id.best_residual) ? "best " + FormatMm(id.best_residual) + " mm"
                                                              : "no point triple fits the template";
      throw Error(where + "no frame matches the neutral template of layout " + layout.name + " within " +
                  FormatMm(options.registration_tolerance_mm) + " mm (" + best_text + ")");
    }
    summary.registration_residual_mm = best.residual_mm;
    id.RegisterFrame(f0, &best.pose);  // rewrite f0's assignment (later tries overwrote nothing else)
    id.registrations = 1;
  } else if (!summary.was_unlabelled) {
    if (!options.repair_swaps || channels.empty()) {
      summary.markers.resize(M);
      for (int m = 0; m < M; ++m) summary.markers[m].name = layout.markers[m].name;
      take.AddHistory(core::Stage::kIdentify, {{"mode", "labelled"}, {"repair_swaps", false}});
      return summary;
    }
    std::size_t most = 0;
    for (std::int64_t f = 0; f < frames; ++f) {
      const std::size_t n = PointsAt(in, f, channels).p.size();
      if (n > most) most = n, f0 = f;
      if (most == channels.size()) break;
    }
    if (f0 >= 0)
      for (int m = 0; m < M; ++m) id.At(f0, m) = own_channel[m] >= 0 && in.IsPresent(f0, own_channel[m]) ? own_channel[m] : -1;
  }
  if (f0 >= 0) {
    id.Track(f0, +1);
    id.Track(f0, -1);
  }
  summary.registrations = id.registrations;

  // Output.
  core::Take out;
  std::vector<int> out_index(M, -1);  // layout marker → output channel
  if (summary.was_unlabelled) {
    out = core::Take(layout.Names(), frames, in.rate_hz);
    out.first_frame = in.first_frame;
    out.point_unit = in.point_unit;
    out.analog = in.analog;
    out.events = in.events;
    out.metadata = in.metadata;
    out.metadata["labelling"] = "identified";
    for (const auto& m : layout.markers) out.marker_descriptions.push_back(m.description);
    for (int m = 0; m < M; ++m) out_index[m] = m;
  } else {
    out = in;
    out_index = own_channel;
    for (int c : channels)
      for (std::int64_t f = 0; f < frames; ++f) out.SetMissing(f, c);
  }
  std::vector<std::int64_t> used(in.marker_count(), 0), present(in.marker_count(), 0);
  std::vector<double> cost_sum(M, 0.0);
  std::vector<std::int64_t> labelled(M, 0);
  std::vector<int> prev(M, -1);
  int foreign_runs = 0;
  for (std::int64_t f = 0; f < frames; ++f) {
    std::vector<char> taken(in.marker_count(), 0);
    for (int m = 0; m < M; ++m) {
      const int c = id.At(f, m);
      if (c < 0 || out_index[m] < 0) continue;
      taken[c] = 1;
      const int o = out_index[m];
      out.Position(f, o) = in.Position(f, c);
      out.residuals(f, o) = in.residuals(f, c);
      out.camera_masks(f, o) = in.camera_masks(f, c);
      out.flags(f, o) = summary.was_unlabelled ? std::uint8_t{core::kMeasured} : in.flags(f, c);
      ++labelled[m];
      cost_sum[m] += id.CostAt(f, m);
    }
    for (int m = 0; m < M; ++m) {
      const int c = id.At(f, m);
      if (!summary.was_unlabelled && c >= 0 && c != own_channel[m] && prev[m] != c) ++foreign_runs;
      if (c >= 0) prev[m] = c;
    }
    for (int c : channels) {
      if (!in.IsPresent(f, c)) continue;
      ++present[c];
      // Labelled input: a sample no prediction claimed keeps its recorded label if that is free.
      if (!taken[c] && !summary.was_unlabelled) {
        const int m = layout.Find(in.marker_names[c]);
        if (id.At(f, m) < 0) {
          out.Position(f, c) = in.Position(f, c);
          out.residuals(f, c) = in.residuals(f, c);
          out.camera_masks(f, c) = in.camera_masks(f, c);
          out.flags(f, c) = in.flags(f, c);
          taken[c] = 1;
          ++labelled[m];
        }
      }
      used[c] += taken[c];
    }
  }
  for (int c : channels) {
    summary.unlabelled_samples += present[c] - used[c];
    if (summary.was_unlabelled && present[c] > 0 && used[c] == 0) ++summary.ghosts_rejected;
  }
  summary.swaps_repaired = (foreign_runs + 1) / 2;
  nlohmann::json per_marker = nlohmann::json::object();
  for (int m = 0; m < M; ++m) {
    IdentifyMarkerSummary s;
    s.name = layout.markers[m].name;
    s.labelled_fraction = frames > 0 ? static_cast<double>(labelled[m]) / static_cast<double>(frames) : 0.0;
    s.mean_cost_mm = labelled[m] > 0 ? cost_sum[m] / static_cast<double>(labelled[m]) : std::nan("");
    summary.labelled_samples += labelled[m];
    per_marker[s.name] = {{"labelled_fraction", s.labelled_fraction},
                          {"mean_cost_mm", std::isfinite(s.mean_cost_mm) ? nlohmann::json(s.mean_cost_mm) : nlohmann::json()}};
    summary.markers.push_back(std::move(s));
  }
  take.lab = std::move(out);
  take.AddHistory(core::Stage::kIdentify, {{"mode", summary.was_unlabelled ? "unlabelled" : "labelled"},
                               {"tracks_in", summary.tracks_in},
                               {"ghosts_rejected", summary.ghosts_rejected},
                               {"labelled_samples", summary.labelled_samples},
                               {"unlabelled_samples", summary.unlabelled_samples},
                               {"swaps_repaired", summary.swaps_repaired},
                               {"registrations", summary.registrations},
                               {"registration_residual_mm", summary.registration_residual_mm},
                               {"markers", per_marker}});
  return summary;
}

}  // namespace facecap::prep

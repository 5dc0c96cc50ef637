#include "training/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <string_view>
#include <system_error>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/mpeg4/fap_table.h"
#include "training/plot.h"

namespace facecap::train {
namespace {

constexpr const char* kModelMethod = "cohen-massaro";

struct Plot {
  std::string file, caption;
  std::vector<unsigned char> png;
};

std::string Base64(const std::vector<unsigned char>& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t left = bytes.size() - i;
    const unsigned v = (unsigned{bytes[i]} << 16) | (left > 1 ? unsigned{bytes[i + 1]} << 8 : 0u) |
                       (left > 2 ? unsigned{bytes[i + 2]} : 0u);
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(left > 1 ? kAlphabet[(v >> 6) & 63] : '=');
    out.push_back(left > 2 ? kAlphabet[v & 63] : '=');
  }
  return out;
}

// Only the five XML entities, so the page stays readable by XML parsers as well as browsers.
std::string Escape(std::string_view text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out.push_back(c);
    }
  }
  return out;
}

std::string Fixed(double value, int decimals) {
  if (!std::isfinite(value)) return "n/a";
  if (std::abs(value) < 0.5 * std::pow(10.0, -decimals)) value = 0.0;
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

std::string SafeName(const std::string& name) {
  std::string out = name.empty() ? std::string("unnamed") : name;
  for (char& c : out) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    if (!ok) c = '_';
  }
  return out;
}

std::string Join(const std::vector<std::string>& names) {
  std::string text;
  for (const auto& n : names) text += (text.empty() ? "" : ", ") + n;
  return text;
}

double MeanFinite(const std::vector<double>& values) {
  double sum = 0.0;
  int count = 0;
  for (double v : values) {
    if (std::isfinite(v)) sum += v, ++count;
  }
  return count == 0 ? std::numeric_limits<double>::quiet_NaN() : sum / count;
}

const MethodScores* FindMethod(const EmotionEvaluation& e, const std::string& method) {
  for (const MethodScores& m : e.methods) {
    if (m.method == method) return &m;
  }
  return nullptr;
}

const Model* FindModel(const std::vector<Model>& models, const std::string& emotion) {
  for (const Model& m : models) {
    if (m.emotion == emotion) return &m;
  }
  return nullptr;
}

// Every method in first-seen order, the model's first.
std::vector<std::string> Methods(const Evaluation& evaluation) {
  std::vector<std::string> methods{kModelMethod};
  for (const EmotionEvaluation& e : evaluation.emotions) {
    for (const MethodScores& m : e.methods) {
      if (std::find(methods.begin(), methods.end(), m.method) == methods.end()) methods.push_back(m.method);
    }
  }
  return methods;
}

// ---- plots -------------------------------------------------------------------------------------

std::optional<Plot> TrainingPlot(const EmotionEvaluation& e, const Model* model) {
  std::vector<std::vector<IterationRecord>> curves = e.training_curves;
  std::vector<int> best = e.best_iterations;
  if (curves.empty() && model) {
    for (const ComponentModel& c : model->components) {
      curves.push_back(c.curve);
      best.push_back(c.best_iteration);
    }
  }
  std::vector<LineChart> panels;
  for (std::size_t c = 0; c < curves.size(); ++c) {
    if (curves[c].empty()) continue;
    LineChart chart;
    chart.title = "PC" + std::to_string(c + 1);
    chart.x_label = "iteration";
    chart.y_label = "RMSE (score)";
    chart.width = 400;
    chart.height = 250;
    chart.font_scale = 0.8;
    Series heldout{"held-out", {}, {}, PaletteColor(0), LineStyle::kSolid, 2};
    Series train{"train", {}, {}, PaletteColor(1), LineStyle::kDashed, 2};
    for (const IterationRecord& r : curves[c]) {
      heldout.x.push_back(r.iteration), heldout.y.push_back(r.heldout_rmse);
      train.x.push_back(r.iteration), train.y.push_back(r.train_rmse);
    }
    chart.series = {std::move(heldout), std::move(train)};
    if (c < best.size()) {
      chart.markers.push_back(Marker{Marker::Orientation::kVertical, static_cast<double>(best[c]),
                                     "kept " + std::to_string(best[c]), {214, 39, 40}});
    }
    panels.push_back(std::move(chart));
  }
  if (panels.empty()) return std::nullopt;
  return Plot{SafeName(e.emotion) + "_training.png",
              e.emotion + ": train and held-out RMSE per iteration and component; the dashed red line is the "
                          "kept (best held-out) iteration",
              RenderGridPng(panels, std::min<int>(3, static_cast<int>(panels.size())))};
}

std::optional<Plot> VariancePlot(const EmotionEvaluation& e) {
  if (e.explained_variance_ratio.empty()) return std::nullopt;
  LineChart chart;
  chart.title = e.emotion + ": cumulative explained variance";
  chart.x_label = "components";
  chart.y_label = "explained variance (%)";
  Series cumulative{"cumulative", {}, {}, PaletteColor(0), LineStyle::kSolid, 2};
  Series points{"", {}, {}, PaletteColor(0), LineStyle::kPoints, 1};
  double sum = 0.0;
  for (std::size_t i = 0; i < e.explained_variance_ratio.size(); ++i) {
    sum += e.explained_variance_ratio[i];
    cumulative.x.push_back(static_cast<double>(i + 1));
    cumulative.y.push_back(100.0 * sum);
  }
  points.x = cumulative.x;
  points.y = cumulative.y;
  chart.series = {std::move(cumulative), std::move(points)};
  chart.markers.push_back(Marker{Marker::Orientation::kHorizontal, 99.0, "99 %", {44, 160, 44}});
  if (e.components > 0) {
    chart.markers.push_back(Marker{Marker::Orientation::kVertical, static_cast<double>(e.components),
                                   "K = " + std::to_string(e.components), {214, 39, 40}, /*label_low=*/true});
  }
  chart.x_min = 0.0;
  chart.x_max = static_cast<double>(e.explained_variance_ratio.size());
  chart.y_max = 100.0;
  return Plot{SafeName(e.emotion) + "_variance.png",
              e.emotion + ": cumulative explained variance of the PCA; K = " + std::to_string(e.components) + " kept",
              RenderPng(chart)};
}

std::optional<Plot> TrajectoryPlot(const EmotionEvaluation& e) {
  std::vector<LineChart> panels;
  int columns = 0;
  for (const TrajectoryExample& ex : e.examples) {
    if (ex.measured.rows() > 0 && !ex.fap_ids.empty()) ++columns;
  }
  if (columns == 0) return std::nullopt;
  std::size_t fap_rows = 0;
  for (const TrajectoryExample& ex : e.examples) fap_rows = std::max(fap_rows, ex.fap_ids.size());
  // Rows are FAPs and columns examples, so the same FAP can be compared across sentences.
  for (std::size_t f = 0; f < fap_rows; ++f) {
    for (const TrajectoryExample& ex : e.examples) {
      if (ex.measured.rows() == 0 || ex.fap_ids.empty()) continue;
      LineChart chart;
      chart.width = 520;
      chart.height = 260;
      chart.font_scale = 0.8;
      chart.x_label = "time (s)";
      chart.y_label = "FAPU";
      if (f < ex.fap_ids.size()) {
        const int id = ex.fap_ids[f];
        const core::FapDefinition* def = core::FindFap(id);
        chart.title = ex.utterance + "  FAP " + std::to_string(id) + (def ? " " + std::string(def->name) : "");
        const auto column = static_cast<Eigen::Index>(f);
        auto series = [&](const char* name, const Eigen::MatrixXd& m, Rgb color, LineStyle style) {
          Series s{name, {}, {}, color, style, 2};
          if (column < m.cols()) {
            for (Eigen::Index t = 0; t < m.rows(); ++t) {
              s.x.push_back(ex.fps > 0 ? static_cast<double>(t) / ex.fps : static_cast<double>(t));
              s.y.push_back(m(t, column));
            }
          }
          return s;
        };
        chart.series.push_back(series("measured", ex.measured, {30, 30, 30}, LineStyle::kSolid));
        chart.series.push_back(series("cohen-massaro", ex.predicted, PaletteColor(0), LineStyle::kSolid));
        chart.series.push_back(series("piecewise-constant", ex.baseline, PaletteColor(1), LineStyle::kDashed));
      }
      panels.push_back(std::move(chart));
    }
  }
  return Plot{SafeName(e.emotion) + "_trajectories.png",
              e.emotion + ": measured and predicted FAP trajectories of test utterances (rows: FAPs, columns: "
                          "utterances)",
              RenderGridPng(panels, columns)};
}

Plot RmsePlot(const Evaluation& evaluation, const std::vector<std::string>& methods) {
  BarChart chart;
  chart.title = "Held-out RMSE per emotion and method";
  chart.y_label = "RMSE (FAPU)";
  chart.series = methods;
  chart.values = Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(evaluation.emotions.size()),
                                           static_cast<Eigen::Index>(methods.size()),
                                           std::numeric_limits<double>::quiet_NaN());
  for (std::size_t g = 0; g < evaluation.emotions.size(); ++g) {
    chart.groups.push_back(evaluation.emotions[g].emotion);
    for (std::size_t s = 0; s < methods.size(); ++s) {
      if (const MethodScores* m = FindMethod(evaluation.emotions[g], methods[s])) {
        chart.values(static_cast<Eigen::Index>(g), static_cast<Eigen::Index>(s)) = m->rmse_fapu;
      }
    }
  }
  chart.width = std::max(900, 140 * static_cast<int>(evaluation.emotions.size()) + 260);
  return Plot{"rmse_by_method.png", "Held-out RMSE (FAPU, all 38 FAPs) per emotion and method", RenderPng(chart)};
}

std::optional<Plot> ConfusionPlot(const RecognitionTable& table, const std::string& file, const std::string& what) {
  if (table.overall.trials == 0) return std::nullopt;
  Heatmap chart;
  chart.title = "Emotion recognisability of " + what + " utterances";
  chart.x_label = "classified as";
  chart.y_label = what == "synthesised" ? "synthesised as" : "recorded as";
  chart.row_labels = table.emotions;
  chart.col_labels = table.categories;
  chart.values = Eigen::MatrixXd(static_cast<Eigen::Index>(table.emotions.size()), static_cast<Eigen::Index>(table.categories.size()));
  for (std::size_t r = 0; r < table.emotions.size(); ++r)
    for (std::size_t c = 0; c < table.categories.size(); ++c)
      chart.values(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = static_cast<double>(table.counts[r][c]);
  return Plot{file, "Confusion matrix, all emotions, " + what + ": rows are the emotion " +
                        (what == "synthesised" ? "of the synthesising model" : "recorded") + ", columns the classifier's label",
              RenderPng(chart)};
}

// ---- HTML --------------------------------------------------------------------------------------

constexpr const char* kCss = R"(body{font-family:sans-serif;margin:2em;color:#222;max-width:1200px}
h1{font-size:1.6em}h2{font-size:1.3em;margin-top:1.6em;border-bottom:1px solid #ccc}h3{font-size:1.1em}
table{border-collapse:collapse;margin:0.6em 0}th,td{border:1px solid #bbb;padding:3px 8px;text-align:right}
th{background:#eee}td.name,th.name{text-align:left}tr.model td{background:#eef5fb;font-weight:bold}
td.diag{background:#dcebf7;font-weight:bold}.better{color:#1a7f37}.worse{color:#b3261e}
figure{margin:1em 0}figcaption{font-size:0.9em;color:#555}img{max-width:100%;border:1px solid #ddd}
.note{font-size:0.9em;color:#555})";

std::string Cell(const std::string& text, const char* cls = nullptr) {
  return cls ? "<td class=\"" + std::string(cls) + "\">" + text + "</td>" : "<td>" + text + "</td>";
}

std::string Figure(const Plot& plot) {
  return "<figure><img src=\"data:image/png;base64," + Base64(plot.png) + "\" alt=\"" + Escape(plot.file) +
         "\"/><figcaption>" + Escape(plot.caption) + " (" + Escape(plot.file) + ")</figcaption></figure>\n";
}

std::string SummaryTable(const Evaluation& evaluation) {
  std::string html =
      "<table><tr><th class=\"name\">emotion</th><th class=\"name\">method</th><th>test utterances</th>"
      "<th>test frames</th><th>RMSE (FAPU)</th><th>dynamic RMSE (FAPU)</th><th>lip RMSE (mm)</th>"
      "<th>mean component r</th></tr>\n";
  for (const EmotionEvaluation& e : evaluation.emotions) {
    for (const MethodScores& m : e.methods) {
      html += m.method == kModelMethod ? "<tr class=\"model\">" : "<tr>";
      html += Cell(Escape(e.emotion), "name") + Cell(Escape(m.method), "name") + Cell(std::to_string(e.test_utterances)) +
              Cell(std::to_string(e.test_frames)) + Cell(Fixed(m.rmse_fapu, 3)) + Cell(Fixed(m.dynamic_rmse_fapu, 3)) +
              Cell(Fixed(m.lip_rmse_mm, 3)) +
              Cell(Fixed(MeanFinite(m.component_correlation), 3)) + "</tr>\n";
    }
  }
  return html + "</table>\n";
}

std::string GainCell(const MethodScores* model, const MethodScores* base, double MethodScores::*rmse) {
  double gain = std::numeric_limits<double>::quiet_NaN();
  if (model && base && base->*rmse > 0) gain = 100.0 * (base->*rmse - model->*rmse) / (base->*rmse);
  const char* cls = !std::isfinite(gain) ? nullptr : gain >= 0 ? "better" : "worse";
  return Cell(std::isfinite(gain) ? (gain > 0 ? "+" : "") + Fixed(gain, 1) + " %" : "n/a", cls);
}

// Per baseline the gain in the plain RMSE, then in the utterance-centred (dynamic) one.
std::string ImprovementTable(const Evaluation& evaluation, const std::vector<std::string>& methods) {
  std::string html = "<table><tr><th class=\"name\">emotion</th>";
  for (std::size_t i = 1; i < methods.size(); ++i)
    html += "<th>vs " + Escape(methods[i]) + "</th><th>vs " + Escape(methods[i]) + ", dynamic</th>";
  html += "</tr>\n";
  for (const EmotionEvaluation& e : evaluation.emotions) {
    html += "<tr>" + Cell(Escape(e.emotion), "name");
    const MethodScores* model = FindMethod(e, kModelMethod);
    for (std::size_t i = 1; i < methods.size(); ++i) {
      const MethodScores* base = FindMethod(e, methods[i]);
      html += GainCell(model, base, &MethodScores::rmse_fapu) + GainCell(model, base, &MethodScores::dynamic_rmse_fapu);
    }
    html += "</tr>\n";
  }
  return html + "</table>\n";
}

std::string StopReasons(const Model& model) {
  std::map<std::string, int> counts;  // sorted: the same text every run
  for (const ComponentModel& c : model.components) ++counts[c.stop_reason.empty() ? "unknown" : c.stop_reason];
  std::string text;
  for (const auto& [reason, n] : counts) text += (text.empty() ? "" : "; ") + reason + " \xC3\x97" + std::to_string(n);
  return text;
}

std::string TrainingTable(const Evaluation& evaluation, const std::vector<Model>& models) {
  std::string html =
      "<table><tr><th class=\"name\">model</th><th>components</th><th>kept variance (%)</th>"
      "<th>iterations (total)</th><th>iterations per component</th><th>kept iteration per component</th>"
      "<th class=\"name\">stop reasons</th><th>train frames</th><th>train RMSE (FAPU)</th>"
      "<th>validation RMSE (FAPU)</th><th>time (s)</th></tr>\n";
  for (const Model& m : models) {
    int total = 0, lo = 0, hi = 0, best_lo = 0, best_hi = 0;
    for (std::size_t c = 0; c < m.components.size(); ++c) {
      const ComponentModel& cm = m.components[c];
      total += cm.iterations;
      lo = c == 0 ? cm.iterations : std::min(lo, cm.iterations), hi = std::max(hi, cm.iterations);
      best_lo = c == 0 ? cm.best_iteration : std::min(best_lo, cm.best_iteration);
      best_hi = std::max(best_hi, cm.best_iteration);
    }
    auto range = [](int a, int b) {
      return a == b ? std::to_string(a) : std::to_string(a) + "\xE2\x80\x93" + std::to_string(b);  // en dash
    };
    const double kept = m.pca.explained_variance_ratio.size() > 0 ? 100.0 * m.pca.KeptVarianceRatio()
                                                                  : std::numeric_limits<double>::quiet_NaN();
    html += "<tr>" + Cell(Escape(m.emotion), "name") + Cell(std::to_string(m.pca.count())) + Cell(Fixed(kept, 2)) +
            Cell(std::to_string(total)) + Cell(m.components.empty() ? "n/a" : range(lo, hi)) +
            Cell(m.components.empty() ? "n/a" : range(best_lo, best_hi)) + Cell(Escape(StopReasons(m)), "name") +
            Cell(std::to_string(m.training.train_frames)) + Cell(Fixed(m.training.train_rmse_fapu, 3)) +
            Cell(Fixed(m.training.validation_rmse_fapu, 3)) + Cell(Fixed(m.training.seconds, 2)) + "</tr>\n";
  }
  html += "</table>\n";
  std::string missing;
  for (const EmotionEvaluation& e : evaluation.emotions) {
    if (!FindModel(models, e.emotion)) missing += (missing.empty() ? "" : ", ") + e.emotion;
  }
  if (!missing.empty()) html += "<p class=\"note\">No model was given for: " + Escape(missing) + ".</p>\n";
  return html;
}

std::string Percent(const RecognitionRow& row) {
  return row.trials > 0 ? Fixed(100.0 * row.rate, 1) : "n/a";
}

std::string CiText(const RecognitionRow& row) {
  return row.trials > 0 ? Fixed(100.0 * row.ci95.low, 1) + "\xE2\x80\x93" + Fixed(100.0 * row.ci95.high, 1) : "n/a";
}

// A confusion matrix as in the paper's table: rows the emotion shown, columns the answers, then
// the rate with its Wilson 95 % interval and the paper's listeners for reference.
std::string RecognitionTableHtml(const RecognitionTable& t, const std::string& rows_are) {
  std::string html = "<table><tr><th class=\"name\">" + Escape(rows_are) + " \xE2\x86\x93 / classified as \xE2\x86\x92</th>";
  for (const std::string& c : t.categories) html += "<th>" + Escape(c) + "</th>";
  html += "<th>n</th><th>recognised (%)</th><th>95 % CI (Wilson, %)</th><th>p (chance)</th>"
          "<th>paper's listeners, neutral audio (%)</th></tr>\n";
  for (std::size_t r = 0; r < t.emotions.size() && r < t.rows.size(); ++r) {
    html += "<tr>" + Cell(Escape(t.emotions[r]), "name");
    for (std::size_t c = 0; c < t.categories.size(); ++c)
      html += Cell(std::to_string(t.counts[r][c]), t.categories[c] == t.emotions[r] ? "diag" : nullptr);
    const RecognitionRow& row = t.rows[r];
    const double human = PaperHumanRecognitionPercent(t.emotions[r]);
    char p[32];
    std::snprintf(p, sizeof p, "%.2g", row.p_chance);
    html += Cell(std::to_string(row.trials)) + Cell(Percent(row)) + Cell(CiText(row)) + Cell(p) +
            Cell(human >= 0 ? Fixed(human, 0) : "n/a") + "</tr>\n";
  }
  char p[32];
  std::snprintf(p, sizeof p, "%.2g", t.overall.p_chance);
  html += "<tr class=\"model\">" + Cell("overall", "name") + "<td colspan=\"" + std::to_string(t.categories.size()) +
          "\">chance " + Fixed(100.0 * t.chance, 1) + " %</td>" + Cell(std::to_string(t.overall.trials)) +
          Cell(Percent(t.overall)) + Cell(CiText(t.overall)) + Cell(p) + Cell("") + "</tr>\n";
  return html + "</table>\n";
}

std::string RecognitionSection(const RecognitionResult& r) {
  std::string html = "<p>Features: " + Escape(r.features_description) + " (<code>" + Escape(r.features) +
                     "</code>). Every model speaks the held-out sentences with the " +
                     (r.timing == "neutral" ? std::string("neutral recordings' timing") : std::string("own emotion's recorded timing")) +
                     ", as the paper's listeners saw every emotion with neutral audio.</p>\n";
  for (const RecognitionCheck& c : r.checks) {
    html += c.name == "paper4"
                ? "<h3>The paper's four categories</h3>\n<p class=\"note\">A four-way classifier trained and tested on " +
                      Escape(Join(c.emotions)) + " only (not the seven-way answers collapsed), as the listeners chose among four.</p>\n"
                : "<h3>All " + std::to_string(c.emotions.size()) + " emotions</h3>\n";
    html += "<p><b>Recorded</b> speech: each of " + std::to_string(c.recorded.overall.trials) +
            " recorded utterances classified by a classifier trained without its sentence (leave-one-sentence-out over " +
            std::to_string(c.recorded_sentences) + " sentences).</p>\n" + RecognitionTableHtml(c.recorded, "recorded as");
    html += "<p><b>Synthesised</b> speech: each model's synthesis of the " + std::to_string(c.synthesised_sentences) +
            " held-out sentences, classified by a classifier trained on the " + std::to_string(c.classifier_utterances) +
            " recorded utterances of the other sentences.</p>\n" + RecognitionTableHtml(c.synthesised, "synthesised as");
    html += "<p class=\"note\">Classifier: " + Escape(c.classifier) + ".</p>\n";
  }
  html +=
      "<p class=\"note\">What the classifier stands in for, and what not. It sees per-utterance statistics of the 38 "
      "FAP trajectories (the features above), not a face: the paper's listeners saw a "
      "rendered talking head with neutral audio and judged it at a glance, with their own priors about what an emotion "
      "looks like. The classifier learns the emotions from this actor's recordings and so measures whether a synthesis "
      "keeps the recorded difference between the emotions that the features see; it says nothing of what a person "
      "would perceive, of naturalness, or of cues outside the FAPs (eyes, head, skin, timing of the voice). A "
      "synthesis is the emotion's prototype: one intensity, no mixing, none of the actor's small independent "
      "movements, so it can be easier to classify than any recording (level features would find each emotion's mean "
      "posture in it exactly) or fall outside what the recordings taught (speed features see it as slower than any "
      "recording). The recorded rate cannot be 100 % by construction: the "
      "sentences it is tested on are never on its training side (in any emotion), and on the realistic actor the "
      "intensity of an emotion varies from utterance to utterance (sometimes weak) and within one (onset, apex, "
      "offset), a second emotion is sometimes mixed in, and every utterance has its own resting offsets, so "
      "neighbouring emotions overlap. Human rates: Beskow &amp; Nordenberg's listening test with neutral audio "
      "(happy 73 %, angry 60 %, sad 40 %, a four-way choice by 10 listeners); the classifier is a stand-in, not a "
      "replication.</p>\n";
  return html;
}

void Write(const std::filesystem::path& path, std::string_view bytes) {
  io::WriteFileAtomically(path, bytes, /*durable=*/false);  // one SyncFileSystem at the end
}

}  // namespace

double PaperHumanRecognitionPercent(const std::string& emotion) {
  if (emotion == "happy") return 73.0;
  if (emotion == "angry") return 60.0;
  if (emotion == "sad") return 40.0;
  return -1.0;
}

void WriteReport(const Evaluation& evaluation, const std::vector<Model>& models, const std::filesystem::path& dir) {
  if (evaluation.emotions.empty()) {
    throw Error("report: the evaluation has no emotions; evaluate at least one model before writing a report");
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw IoError("cannot create the report folder " + dir.string() + ": " + ec.message());

  // Render every plot before writing anything, so a rendering error leaves no partial report.
  const std::vector<std::string> methods = Methods(evaluation);
  const Plot rmse = RmsePlot(evaluation, methods);
  std::optional<Plot> confusion, recorded_confusion;
  if (evaluation.recognition && !evaluation.recognition->checks.empty()) {
    const RecognitionCheck& all = evaluation.recognition->checks.front();
    confusion = ConfusionPlot(all.synthesised, "recognition_confusion.png", "synthesised");
    recorded_confusion = ConfusionPlot(all.recorded, "recognition_recorded.png", "recorded");
  }
  std::vector<std::vector<Plot>> per_emotion;
  for (const EmotionEvaluation& e : evaluation.emotions) {
    std::vector<Plot> plots;
    for (auto plot : {TrainingPlot(e, FindModel(models, e.emotion)), VariancePlot(e), TrajectoryPlot(e)}) {
      if (plot) plots.push_back(std::move(*plot));
    }
    per_emotion.push_back(std::move(plots));
  }

  std::string html = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n<title>facecap evaluation: " +
                     Escape(evaluation.corpus) + "</title>\n<style>\n" + kCss + "\n</style>\n</head>\n<body>\n";
  html += "<h1>facecap evaluation report</h1>\n<p>Corpus: <code>" + Escape(evaluation.corpus) + "</code>; " +
          std::to_string(evaluation.emotions.size()) +
          " emotions, scored on test sentences no model saw in training.</p>\n";
  html += "<h2>Held-out error per emotion and method</h2>\n" + SummaryTable(evaluation);
  html += "<p class=\"note\">RMSE over all 38 FAPs and test frames (FAPU); dynamic RMSE is the same after removing, "
          "per test utterance and FAP, the mean of the error over that utterance (its resting offset and average "
          "emotion intensity, which no label-driven model can know): the error in how the face moves; lip RMSE is the "
          "3D distance RMS over the lip markers (mm); r is Pearson's correlation per PCA component, averaged.</p>\n";
  html += Figure(rmse);
  html += "<h2>Improvement of cohen-massaro over each baseline</h2>\n" + ImprovementTable(evaluation, methods);
  html += "<p class=\"note\">(baseline RMSE \xE2\x88\x92 cohen-massaro RMSE) / baseline RMSE, in FAPU, for the plain "
          "and the dynamic RMSE; positive = the model is better.</p>\n";
  html += "<h2>Training</h2>\n" + TrainingTable(evaluation, models);
  if (evaluation.recognition) {
    html += "<h2>Emotion recognisability</h2>\n" + RecognitionSection(*evaluation.recognition);
    if (recorded_confusion) html += Figure(*recorded_confusion);
    if (confusion) html += Figure(*confusion);
  }
  for (std::size_t i = 0; i < evaluation.emotions.size(); ++i) {
    html += "<h2>" + Escape(evaluation.emotions[i].emotion) + "</h2>\n";
    for (const Plot& plot : per_emotion[i]) html += Figure(plot);
  }
  html += "</body>\n</html>\n";

  auto write_png = [&](const Plot& plot) {
    Write(dir / plot.file, std::string_view(reinterpret_cast<const char*>(plot.png.data()), plot.png.size()));
  };
  write_png(rmse);
  if (confusion) write_png(*confusion);
  if (recorded_confusion) write_png(*recorded_confusion);
  for (const auto& plots : per_emotion) {
    for (const Plot& plot : plots) write_png(plot);
  }
  Write(dir / "report.html", html);
  io::SyncFileSystem(dir);
}

}  // namespace facecap::train

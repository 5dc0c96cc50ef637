#pragma once
// The prep and export panel: runs prep::RunPrep (the CLI's `facecap prep` / `facecap export`) on a
// worker thread with progress and cancel, then lists the per-take summary (frames, filled %,
// head residual, sync jitter, result) and moves prepared takes on in the catalog as the CLI does.
// With "Selected takes only" it prepares just the takes selected in the session browser (read
// from StudioContext::selected_takes; the sync is still fitted over the whole session and the
// export of a subset is skipped, as prep::PrepOptions::take_ids says); either way the selected
// takes are highlighted in the summary. Every prep option but those the panel sets its own way
// (stages, the selected takes, the export format) is in its option form, built from
// prep::PrepOptionTable() as the CLI's flags are, with its default and help.
#include <QWidget>

#include "prep/pipeline.h"

class QCheckBox;
class QComboBox;
class QLabel;
class QProgressBar;
class QPushButton;
class QTableWidget;

namespace facecap::viewer {

class BackgroundJob;
class StudioContext;

class OptionForm;
class ResidualPlot;

class PrepPanel : public QWidget {
  Q_OBJECT

 public:
  explicit PrepPanel(StudioContext* context, QWidget* parent = nullptr);

  // Starts prep (export: h5, fap or csv; empty = the stages chosen in the panel). nullptr when
  // nothing started (no session, a job running).
  BackgroundJob* Run(const QString& export_format = {});
  void Cancel();
  bool running() const { return job_ != nullptr; }
  const prep::PrepReport& last_report() const { return report_; }
  QTableWidget* summary() const { return table_; }
  void SetStages(const std::set<prep::Stage>& stages);
  QCheckBox* selected_only() const { return selected_only_; }
  // "use the session's transcription when there is no aligner output" (the option form's editor of
  // labels.use_truth_transcription).
  QCheckBox* truth_labels_box() const;
  // The prep options (every row of prep::PrepOptionTable() except stages, take_ids, export_h5,
  // export_fap and export_csv). Starts from the defaults, except export.test_sentences_per_emotion
  // = 1: a studio session is often a few sentences per emotion.
  OptionForm* options_form() const { return options_form_; }
  // Plots the head-fit residual per frame of `take_id` (prep's head-frame stage on the take's
  // markers, on a worker thread); also what selecting a summary row does. nullptr without a session.
  BackgroundJob* PlotResiduals(const std::string& take_id);
  ResidualPlot* residual_plot() const { return residual_plot_; }

 signals:
  void PrepFinished(bool ok);

 private:
  void ShowReport();
  void ShowSelection();

  StudioContext* context_;
  std::vector<std::pair<prep::Stage, QCheckBox*>> stages_;
  OptionForm* options_form_;
  QCheckBox* selected_only_;
  QComboBox* export_format_;
  QPushButton *run_, *export_, *cancel_;
  QProgressBar* progress_;
  QLabel* result_;
  QTableWidget* table_;
  ResidualPlot* residual_plot_;
  BackgroundJob* job_ = nullptr;
  prep::PrepReport report_;
};

}  // namespace facecap::viewer

#pragma once
// The prep and export panel: runs prep::RunPrep (the CLI's `facecap prep` / `facecap export`) on a
// worker thread with progress and cancel, then lists the per-take summary (frames, filled %,
// head residual, sync jitter, result) and moves prepared takes on in the catalog as the CLI does.
// RunPrep prepares the whole session (its audio sync is one fit over every take), so the takes
// selected in the session browser are highlighted in the summary rather than prepared alone.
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
class SessionBrowser;
class StudioContext;

class ResidualPlot;

class PrepPanel : public QWidget {
  Q_OBJECT

 public:
  PrepPanel(StudioContext* context, SessionBrowser* browser, QWidget* parent = nullptr);

  // Starts prep (export: h5, fap or csv; empty = the stages chosen in the panel). nullptr when
  // nothing started (no session, a job running).
  BackgroundJob* Run(const QString& export_format = {});
  void Cancel();
  bool running() const { return job_ != nullptr; }
  const prep::PrepReport& last_report() const { return report_; }
  QTableWidget* summary() const { return table_; }
  void SetStages(const std::set<prep::Stage>& stages);
  // Plots the head-fit residual per frame of `take_id` (prep's head-frame stage on the take's
  // markers, on a worker thread); also what selecting a summary row does. nullptr without a session.
  BackgroundJob* PlotResiduals(const std::string& take_id);
  ResidualPlot* residual_plot() const { return residual_plot_; }

 signals:
  void PrepFinished(bool ok);

 private:
  void ShowReport();

  StudioContext* context_;
  SessionBrowser* browser_;
  std::vector<std::pair<prep::Stage, QCheckBox*>> stages_;
  QCheckBox* truth_labels_;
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

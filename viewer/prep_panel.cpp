#include "viewer/prep_panel.h"

#include <QCheckBox>
#include <QComboBox>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QTableWidget>
#include <QVBoxLayout>

#include "core/error.h"
#include "prep/head_frame.h"
#include "prep/pipeline_options.h"
#include "viewer/background_job.h"
#include "viewer/error_report.h"
#include "viewer/option_form.h"
#include "viewer/residual_plot.h"
#include "viewer/studio_context.h"
#include "workflows/prep_workflow.h"

namespace facecap::viewer {

using prep::Stage;

PrepPanel::PrepPanel(StudioContext* context, QWidget* parent) : QWidget(parent), context_(context) {
  setObjectName("prep_panel");
  auto* grid = new QGridLayout;
  const prep::PrepOptions defaults;
  int i = 0;
  for (Stage stage : prep::kPrepStages) {
    auto* box = new QCheckBox(core::ToString(stage), this);
    box->setChecked(defaults.stages.count(stage) > 0);
    stages_.emplace_back(stage, box);
    grid->addWidget(box, i / 4, i % 4);
    ++i;
  }
  // Every option of prep but those set above or below (the stages, the selected takes, the export
  // format), from the table the CLI's flags come from.
  options_form_ = OptionForm::For(prep::PrepOptionTable(), {"stages", "take_ids", "export_h5", "export_fap", "export_csv"},
                                  "prep", this);
  options_form_->SetValue("export.test_sentences_per_emotion", 1);
  options_form_->setMinimumHeight(220);
  selected_only_ = new QCheckBox("Selected takes only", this);
  selected_only_->setObjectName("prep_selected_only");
  selected_only_->setToolTip("Prepare only the takes selected in the Session panel (sync is still fitted over "
                             "every take; the corpus is not exported for a subset)");
  run_ = new QPushButton("Run prep", this);
  run_->setObjectName("run_prep");
  export_format_ = new QComboBox(this);
  export_format_->addItems({"h5", "fap", "csv"});
  export_ = new QPushButton("Export", this);
  cancel_ = new QPushButton("Cancel", this);
  cancel_->setObjectName("cancel_prep");
  cancel_->setEnabled(false);
  progress_ = new QProgressBar(this);
  progress_->setRange(0, 1000);
  progress_->setFormat("%p%");
  result_ = new QLabel(this);
  result_->setObjectName("prep_result");
  result_->setWordWrap(true);
  table_ = new QTableWidget(0, 8, this);
  table_->setObjectName("prep_summary");
  table_->setHorizontalHeaderLabels({"take", "frames", "filled %", "invalid %", "missing %", "head mm", "sync ms", "result"});
  table_->verticalHeader()->hide();
  table_->horizontalHeader()->setStretchLastSection(true);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  residual_plot_ = new ResidualPlot(this);

  auto* buttons = new QHBoxLayout;
  buttons->addWidget(run_);
  buttons->addWidget(export_format_);
  buttons->addWidget(export_);
  buttons->addWidget(cancel_);
  auto* layout = new QVBoxLayout(this);
  layout->addWidget(new QLabel("Stages (sync is fitted over the whole session)", this));
  layout->addLayout(grid);
  layout->addWidget(new QLabel("Options (hover for help; the same as facecap prep's flags and --config keys)", this));
  layout->addWidget(options_form_);
  layout->addWidget(selected_only_);
  layout->addLayout(buttons);
  layout->addWidget(progress_);
  layout->addWidget(result_);
  layout->addWidget(table_, 1);
  layout->addWidget(residual_plot_);

  connect(run_, &QPushButton::clicked, this, [this] { Run(); });
  connect(export_, &QPushButton::clicked, this, [this] { Run(export_format_->currentText()); });
  connect(cancel_, &QPushButton::clicked, this, &PrepPanel::Cancel);
  connect(context_, &StudioContext::TakeSelectionChanged, this, &PrepPanel::ShowSelection);
  ShowSelection();
  connect(table_, &QTableWidget::currentCellChanged, this, [this](int row, int, int previous, int) {
    if (row >= 0 && row != previous && table_->item(row, 0)) PlotResiduals(table_->item(row, 0)->text().toStdString());
  });
}

void PrepPanel::ShowSelection() {
  const std::size_t count = context_->selected_takes().size();
  selected_only_->setText(count == 0 ? QString("Selected takes only (none selected in the Session panel)")
                                     : QString("Selected takes only (%1 selected)").arg(count));
}

BackgroundJob* PrepPanel::PlotResiduals(const std::string& take_id) {
  SessionDocument* session = context_->session();
  if (!session) return nullptr;
  residual_plot_->SetMessage(QString("computing the head fit of %1…").arg(QString::fromStdString(take_id)));
  auto context = std::make_shared<prep::SessionContext>(session->context());
  auto* job = BackgroundJob::Start(this, "head residual", [this, context, take_id](const JobControl& control) -> std::function<void()> {
    const TakeData data = LoadTakeData(*context, take_id, {.head_frame = false}, control);
    auto take = std::make_shared<prep::PrepTake>();
    take->id = take_id;
    take->take_dir = data.dir;
    take->lab = data.lab;
    if (!context->face_layout) throw Error("the session's layout is not a face layout: no head frame");
    prep::RunHeadFrame(*take, *context, prep::HeadFrameOptions{});
    const double rate = data.rate_hz();
    return [this, take, rate] {
      residual_plot_->SetResiduals(QString::fromStdString(take->id), take->head_residual_mm, rate);
    };
  });
  connect(job, &BackgroundJob::Finished, this, [this, take_id](bool ok, const QString& error) {
    if (!ok && error != "cancelled")
      residual_plot_->SetMessage(QString("no head residual for %1: %2").arg(QString::fromStdString(take_id), error));
  });
  return job;
}

QCheckBox* PrepPanel::truth_labels_box() const {
  return qobject_cast<QCheckBox*>(options_form_->editor("labels.use_truth_transcription"));
}

void PrepPanel::SetStages(const std::set<Stage>& stages) {
  for (auto& [stage, box] : stages_) box->setChecked(stages.count(stage) > 0);
}

void PrepPanel::Cancel() {
  if (job_) {
    job_->Cancel();
    result_->setText("cancelling…");
  }
}

BackgroundJob* PrepPanel::Run(const QString& export_format) {
  SessionDocument* session = context_->session();
  if (!session || job_) return nullptr;
  prep::PrepOptions options;
  try {
    options = options_form_->Apply(prep::PrepOptionTable(), prep::PrepOptions{});
  } catch (...) {
    ReportError(this, "Cannot run prep", DescribeCurrentException());
    return nullptr;
  }
  options.stages.clear();
  for (auto& [stage, box] : stages_)
    if (box->isChecked()) options.stages.insert(stage);
  if (!export_format.isEmpty()) {
    options.stages.insert(Stage::kExport);
    options.export_h5 = export_format == "h5";
    options.export_fap = export_format == "fap";
    options.export_csv = export_format == "csv";
  }
  if (selected_only_->isChecked()) {
    if (context_->selected_takes().empty()) {
      ReportError(this, "Cannot run prep", "\"Selected takes only\" is on but no take is selected in the Session panel");
      return nullptr;
    }
    options.take_ids = context_->selected_takes();
  }
  try {
    options.Check();
  } catch (...) {
    ReportError(this, "Cannot run prep", DescribeCurrentException());
    return nullptr;
  }
  const std::filesystem::path dir = session->dir();
  run_->setEnabled(false);
  export_->setEnabled(false);
  cancel_->setEnabled(true);
  progress_->setValue(0);
  result_->setText("prep running…");
  job_ = BackgroundJob::Start(this, "prep", [=, this](const JobControl& control) -> std::function<void()> {
    // As `facecap prep`: prep, then the catalog (its own connection, on this thread).
    workflows::PrepWorkflowReport result = workflows::RunPrepWorkflow(dir, options, control);
    auto report = std::make_shared<prep::PrepReport>(std::move(result.prep));
    const std::string catalog_warning = result.catalog_warning.empty() ? "" : "; " + result.catalog_warning;
    return [this, report, catalog_warning] {
      report_ = *report;
      ShowReport();
      if (!catalog_warning.empty()) result_->setText(result_->text() + QString::fromStdString(catalog_warning));
      context_->NotifyCatalogChanged();
    };
  });
  connect(job_, &BackgroundJob::Progress, this, [this](const QString& stage, double fraction) {
    if (fraction >= 0) progress_->setValue(static_cast<int>(fraction * 1000));
    progress_->setFormat(stage + " %p%");
  });
  connect(job_, &BackgroundJob::Finished, this, [this](bool ok, const QString& error) {
    job_ = nullptr;
    run_->setEnabled(true);
    export_->setEnabled(true);
    cancel_->setEnabled(false);
    if (!ok) {
      result_->setText(error == "cancelled" ? "prep cancelled: takes already written keep their files" : "prep failed: " + error);
      if (error != "cancelled") ReportError(this, "Prep failed", error);
    } else {
      progress_->setValue(1000);
    }
    emit PrepFinished(ok);
  });
  return job_;
}

void PrepPanel::ShowReport() {
  const auto& selected = context_->selected_takes();
  table_->setRowCount(static_cast<int>(report_.takes.size()));
  int ok = 0;
  for (int r = 0; r < static_cast<int>(report_.takes.size()); ++r) {
    const prep::TakeReport& t = report_.takes[r];
    ok += t.ok;
    const QStringList cells = {QString::fromStdString(t.id), QString::number(t.frames),
                               QString::number(100 * t.filled_fraction, 'f', 2), QString::number(100 * t.invalid_fraction, 'f', 2),
                               QString::number(100 * t.missing_fraction, 'f', 2), QString::number(t.head_residual_mm, 'f', 3),
                               QString::number(t.sync_jitter_ms, 'f', 3),
                               t.ok ? QString("ok") : QString::fromStdString(t.failed_stage + ": " + t.error)};
    const bool highlight = std::find(selected.begin(), selected.end(), t.id) != selected.end();
    for (int c = 0; c < cells.size(); ++c) {
      auto* item = new QTableWidgetItem(cells[c]);
      if (!t.ok) item->setForeground(QColor(200, 60, 60));
      if (highlight) item->setBackground(QColor(255, 240, 170));
      table_->setItem(r, c, item);
    }
  }
  table_->resizeColumnsToContents();
  result_->setText(QString("%1 of %2 takes prepared in %3 s%4%5")
                       .arg(ok).arg(report_.takes.size()).arg(report_.seconds, 0, 'f', 2)
                       .arg(report_.corpus.empty() ? QString() : "; corpus " + QString::fromStdString(report_.corpus.string()))
                       .arg(report_.export_note.empty() ? QString() : "; " + QString::fromStdString(report_.export_note)));
}

}  // namespace facecap::viewer

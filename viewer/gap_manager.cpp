#include "viewer/gap_manager.h"

#include <algorithm>
#include <memory>

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QItemSelectionModel>
#include <QLabel>
#include <QListWidget>
#include <QPushButton>
#include <QSortFilterProxyModel>
#include <QTableView>
#include <QUndoStack>
#include <QVBoxLayout>

#include "core/error.h"
#include "viewer/background_job.h"
#include "viewer/cleaning_ops.h"
#include "viewer/error_report.h"
#include "viewer/studio_context.h"

namespace facecap::viewer {

using Method = prep::GapFillOptions::Method;

GapManager::GapManager(StudioContext* context, QWidget* parent) : QWidget(parent), context_(context) {
  setObjectName("gap_manager");
  model_ = new GapTableModel(this);
  proxy_ = new QSortFilterProxyModel(this);
  proxy_->setSourceModel(model_);
  proxy_->setSortRole(GapTableModel::kSortRole);
  table_ = new QTableView(this);
  table_->setObjectName("gap_table");
  table_->setModel(proxy_);
  table_->setSortingEnabled(true);
  table_->sortByColumn(-1, Qt::AscendingOrder);  // the model's order (marker, frame) until a header is clicked
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setSelectionMode(QAbstractItemView::ExtendedSelection);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->verticalHeader()->hide();
  table_->horizontalHeader()->setStretchLastSection(true);
  table_->setMinimumHeight(220);
  summary_ = new QLabel("open a take to list its gaps", this);
  summary_->setObjectName("gap_summary");
  summary_->setWordWrap(true);

  method_ = new QComboBox(this);
  method_->setObjectName("gap_method");
  // The panel is narrow beside the 3D view: the combo may show its items shortened.
  method_->setSizeAdjustPolicy(QComboBox::AdjustToMinimumContentsLengthWithIcon);
  method_->setMinimumContentsLength(14);
  method_->addItem("auto (lowest validation error)", int(Method::kAuto));
  method_->addItem("spline (PCHIP, the marker's own neighbours)", int(Method::kPchip));
  method_->addItem("PCA (donors chosen by availability)", int(Method::kPca));
  method_->addItem("rigid body (the checked donors, 3 or more)", int(Method::kRigid));
  method_->addItem("pattern (the checked donor)", int(Method::kPattern));
  donors_ = new QListWidget(this);
  donors_->setObjectName("gap_donors");
  donors_->setMaximumHeight(110);
  // Markers side by side where the panel is wide, one a line where it is narrow.
  donors_->setFlow(QListView::LeftToRight);
  donors_->setWrapping(true);
  donors_->setResizeMode(QListView::Adjust);
  donors_->setToolTip("rigid: the checked markers carry the gap's marker (at least 3); pattern: the checked one "
                      "(several: the best of them); none checked: prep picks the steadiest ones");
  max_gap_ = new QDoubleSpinBox(this);
  max_gap_->setObjectName("max_gap");
  max_gap_->setRange(0.0, 3600.0);
  max_gap_->setDecimals(2);
  max_gap_->setSingleStep(0.1);
  max_gap_->setSuffix(" s");
  max_gap_->setValue(prep::GapFillOptions{}.max_gap_s);
  max_gap_->setToolTip("longer gaps are left missing (the table says so)");
  plan_ = new QPushButton("Set for selected", this);
  plan_->setObjectName("plan_selected");
  plan_->setToolTip("plan the selected gaps with this method and these donors (\"Fill all\" uses every gap's plan)");
  fill_selected_ = new QPushButton("Fill selected", this);
  fill_selected_->setObjectName("fill_selected");
  fill_all_ = new QPushButton("Fill all", this);
  fill_all_->setObjectName("fill_all");
  status_label_ = new QLabel(this);
  status_label_->setObjectName("gap_status");
  status_label_->setWordWrap(true);
  status_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);

  auto* form = new QFormLayout;
  auto* method_row = new QHBoxLayout;
  method_row->addWidget(method_, 1);
  method_row->addWidget(plan_);
  form->addRow("Method", method_row);
  form->addRow("Donors", donors_);
  auto* fill_row = new QHBoxLayout;
  fill_row->addWidget(max_gap_);
  fill_row->addStretch();
  fill_row->addWidget(fill_selected_);
  fill_row->addWidget(fill_all_);
  form->addRow("Longest gap", fill_row);
  auto* layout = new QVBoxLayout(this);
  layout->addWidget(summary_);
  layout->addWidget(table_, 1);
  layout->addLayout(form);
  layout->addWidget(status_label_);

  const auto update_donors = [this] {
    const auto method = static_cast<Method>(method_->currentData().toInt());
    donors_->setEnabled(method == Method::kAuto || method == Method::kRigid || method == Method::kPattern);
  };
  connect(method_, &QComboBox::currentIndexChanged, this, update_donors);
  update_donors();
  connect(plan_, &QPushButton::clicked, this, &GapManager::PlanSelected);
  connect(fill_selected_, &QPushButton::clicked, this, &GapManager::FillSelected);
  connect(fill_all_, &QPushButton::clicked, this, &GapManager::FillAll);
  connect(table_->selectionModel(), &QItemSelectionModel::currentRowChanged, this, &GapManager::OnCurrentRowChanged);
  connect(context_, &StudioContext::TakeOpened, this, [this] {
    // Another take, or the same one cut by a trim: plans and outcomes no longer name its gaps.
    model_->Forget();
    FillDonorList();
    Refresh();
    ShowStatus(QString());
  });
  connect(context_, &StudioContext::TakeEdited, this, &GapManager::Refresh);
  connect(context_, &StudioContext::TakeClosed, this, [this] {
    model_->Forget();
    FillDonorList();
    Refresh();
  });
}

void GapManager::Refresh() {
  const TakeData* take = context_->take();
  model_->Refresh(take);
  // Compact columns: the panel is narrow beside the 3D view (Qt samples at most 1000 rows).
  table_->resizeColumnsToContents();
  if (!take) {
    summary_->setText("open a take to list its gaps");
    return;
  }
  std::int64_t missing = 0, filled = 0;
  std::vector<bool> markers(static_cast<std::size_t>(take->lab.marker_count()), false);
  for (const GapRow& row : model_->rows()) {
    (row.filled ? filled : missing) += 1;
    if (!row.filled) markers[static_cast<std::size_t>(row.marker)] = true;
  }
  summary_->setText(QString("take %1: %2 gaps in %3 of %4 markers%5")
                        .arg(QString::fromStdString(take->id))
                        .arg(missing)
                        .arg(std::count(markers.begin(), markers.end(), true))
                        .arg(take->lab.marker_count())
                        .arg(filled > 0 ? QString(", %1 filled here").arg(filled) : QString()));
}

void GapManager::FillDonorList() {
  const TakeData* take = context_->take();
  QStringList checked;
  for (int i = 0; i < donors_->count(); ++i)
    if (donors_->item(i)->checkState() == Qt::Checked) checked << donors_->item(i)->text();
  donors_->clear();
  for (int m = 0; take && m < take->lab.marker_count(); ++m) {
    auto* item = new QListWidgetItem(QString::fromStdString(take->lab.marker_names[static_cast<std::size_t>(m)]), donors_);
    item->setFlags(item->flags() | Qt::ItemIsUserCheckable);
    item->setCheckState(checked.contains(item->text()) ? Qt::Checked : Qt::Unchecked);
  }
}

void GapManager::SetMaxGap(double seconds) { max_gap_->setValue(seconds); }
double GapManager::max_gap_s() const { return max_gap_->value(); }

void GapManager::SetControls(const GapPlan& plan) {
  method_->setCurrentIndex(std::max(0, method_->findData(int(plan.method))));
  for (int i = 0; i < donors_->count(); ++i) {
    const std::string name = donors_->item(i)->text().toStdString();
    const bool chosen = std::find(plan.donors.begin(), plan.donors.end(), name) != plan.donors.end();
    donors_->item(i)->setCheckState(chosen ? Qt::Checked : Qt::Unchecked);
  }
}

GapPlan GapManager::ControlsPlan() const {
  GapPlan plan;
  plan.method = static_cast<Method>(method_->currentData().toInt());
  // Donors only where the method uses them, so a plan says what the fill will do.
  if (donors_->isEnabled())
    for (int i = 0; i < donors_->count(); ++i)
      if (donors_->item(i)->checkState() == Qt::Checked) plan.donors.push_back(donors_->item(i)->text().toStdString());
  return plan;
}

void GapManager::SelectRows(const std::vector<int>& model_rows) {
  QItemSelection selection;
  for (int row : model_rows) {
    const QModelIndex index = proxy_->mapFromSource(model_->index(row, 0));
    selection.select(index, index.siblingAtColumn(GapTableModel::kColumnCount - 1));
  }
  table_->selectionModel()->select(selection, QItemSelectionModel::ClearAndSelect);
}

std::vector<int> GapManager::SelectedRows() const {
  std::vector<int> rows;
  for (const QModelIndex& index : table_->selectionModel()->selectedRows()) rows.push_back(proxy_->mapToSource(index).row());
  std::sort(rows.begin(), rows.end());
  return rows;
}

QString GapManager::CheckPlan(const GapPlan& plan) const {
  prep::GapFillOptions options;
  options.method = plan.method;
  options.donors = plan.donors;
  options.max_gap_s = std::max(max_gap_->value(), options.pchip_max_gap_s);
  try {
    options.Check();
  } catch (const OptionsError& error) {
    return QString::fromUtf8(error.what());
  }
  return {};
}

bool GapManager::PlanSelected() {
  const std::vector<int> rows = SelectedRows();
  const GapPlan plan = ControlsPlan();
  if (rows.empty()) {
    ShowStatus("select the gaps to plan in the table first");
    return false;
  }
  if (const QString problem = CheckPlan(plan); !problem.isEmpty()) {
    ShowStatus("not planned: " + problem);
    return false;
  }
  for (int row : rows) model_->SetPlan(row, plan);
  ShowStatus(QString("%1 gap%2 planned: %3").arg(rows.size()).arg(rows.size() == 1 ? "" : "s").arg(QString::fromStdString(DescribePlan(plan))));
  return true;
}

BackgroundJob* GapManager::FillSelected() {
  const std::vector<int> rows = SelectedRows();
  const GapPlan plan = ControlsPlan();
  if (rows.empty()) {
    ShowStatus("select the gaps to fill in the table first (or Fill all)");
    return nullptr;
  }
  if (const QString problem = CheckPlan(plan); !problem.isEmpty()) {
    ShowStatus("not filled: " + problem);
    return nullptr;
  }
  std::vector<Target> targets;
  for (int row : rows) {
    model_->SetPlan(row, plan);
    if (!model_->row(row).filled) targets.push_back({row, plan});
  }
  return StartFill(std::move(targets));
}

BackgroundJob* GapManager::FillAll() {
  std::vector<Target> targets;
  for (int row = 0; row < model_->rowCount(); ++row)
    if (!model_->row(row).filled) targets.push_back({row, model_->row(row).plan});
  return StartFill(std::move(targets));
}

BackgroundJob* GapManager::StartFill(std::vector<Target> targets) {
  const TakeData* open = context_->take();
  QString problem;
  if (!open) problem = "open a take first";
  else if (busy_) problem = "a fill is running: wait for it";
  else if (targets.empty()) problem = "nothing to fill: the gaps chosen are filled already";
  else if (const QString blocked = context_->EditsBlocked(); !blocked.isEmpty()) problem = blocked;
  if (!problem.isEmpty()) {
    ShowStatus("not filled: " + problem);
    return nullptr;
  }
  std::vector<FillRequest> requests;
  std::vector<GapRow> rows;
  for (const Target& target : targets) {
    const GapRow& row = model_->row(target.row);
    requests.push_back({row.marker, row.first, row.end(), target.plan.method, target.plan.donors});
    rows.push_back(row);
  }
  prep::GapFillOptions options;
  options.max_gap_s = max_gap_->value();
  options.pchip_max_gap_s = std::min(options.pchip_max_gap_s, options.max_gap_s);
  options.threads = 0;  // one fill job at a time: every core
  // The worker gets its own copy: the UI keeps drawing (and may edit) the original meanwhile.
  auto take = std::make_shared<TakeData>(*open);
  static const prep::SessionContext no_session;
  const prep::SessionContext* session = context_->session() ? &context_->session()->context() : &no_session;
  const int stack_index = context_->undo_stack()->index();
  busy_ = true;
  for (QWidget* button : {static_cast<QWidget*>(plan_), static_cast<QWidget*>(fill_selected_), static_cast<QWidget*>(fill_all_)})
    button->setEnabled(false);
  ShowStatus(QString("filling %1 gap%2…").arg(requests.size()).arg(requests.size() == 1 ? "" : "s"));
  auto* job = BackgroundJob::Start(this, "gap fill", [=, this](const JobControl& control) -> std::function<void()> {
    auto result = std::make_shared<FillsResult>(ComputeFills(*take, *session, requests, options, control));
    return [=, this] {
      if (!context_->take() || context_->take()->id != take->id || context_->undo_stack()->index() != stack_index) {
        ShowStatus("not filled: the take changed while the fill ran; fill again");
        return;
      }
      int filled_gaps = 0;
      QStringList unfilled;
      for (std::size_t i = 0; i < rows.size(); ++i) {
        const GapRow& row = rows[i];
        const FillOutcome& done = result->outcomes[i];
        GapOutcome outcome;
        outcome.filled_samples = done.filled;
        outcome.filled = done.filled > 0 && done.still_missing == 0;
        // prep's report of this gap: the one holding its first frame (prep may see it longer, in
        // the head frame), else any that overlaps it.
        for (const prep::GapReport& report : done.reports)
          if (!outcome.report || (report.first <= row.first && row.first < report.first + report.frames)) outcome.report = report;
        if (outcome.report && !outcome.filled)
          outcome.reason = DescribeUnfilled(*outcome.report, take->frames(), options.max_gap_s);
        else if (outcome.report)
          outcome.reason = outcome.report->reason;  // a method asked for that was not possible, and why
        else
          outcome.reason = "nothing to fill: its samples are flagged invalid";
        if (outcome.filled) ++filled_gaps;
        else unfilled << QString("%1 %2–%3: %4").arg(QString::fromStdString(row.marker_name)).arg(row.first).arg(row.end() - 1)
                            .arg(QString::fromStdString(outcome.reason));
        model_->SetOutcome(row, std::move(outcome));
      }
      QString text = QString("filled %1 of %2 gap%3 (%4 samples, longest %5 s)")
                         .arg(filled_gaps).arg(rows.size()).arg(rows.size() == 1 ? "" : "s").arg(result->filled)
                         .arg(options.max_gap_s);
      if (!unfilled.isEmpty()) text += "; not filled: " + unfilled.join("; ");
      if (result->filled > 0) {
        SampleBlock before = ReadBlock(context_->take()->lab, result->block.markers, result->block.first, result->block.frames);
        const QString edit = QString("fill %1 gap%2 (gap manager)").arg(filled_gaps).arg(filled_gaps == 1 ? "" : "s");
        if (!context_->PushEdit(new MarkerEditCommand(context_, std::move(before), result->block, edit)))
          text = "not filled: " + context_->EditsBlocked();
      }
      Refresh();  // also when nothing was filled: the reasons are new
      ShowStatus(text);
    };
  });
  connect(job, &BackgroundJob::Finished, this, [this](bool ok, const QString& error) {
    busy_ = false;
    for (QWidget* button : {static_cast<QWidget*>(plan_), static_cast<QWidget*>(fill_selected_), static_cast<QWidget*>(fill_all_)})
      button->setEnabled(true);
    if (!ok) {
      ShowStatus("fill failed: " + error);
      ReportError(this, "Gap fill failed", error);
    }
    emit FillFinished(status_);
  });
  return job;
}

void GapManager::ShowStatus(const QString& text) {
  status_ = text;
  status_label_->setText(text);
  if (!text.isEmpty()) context_->ShowStatus(text);
}

void GapManager::OnCurrentRowChanged() {
  const QModelIndex current = proxy_->mapToSource(table_->selectionModel()->currentIndex());
  if (!current.isValid() || !context_->take()) return;
  const GapRow& row = model_->row(current.row());
  context_->SelectMarker(row.marker);
  context_->SetFrame(row.first);
  emit GapSelected(row.marker, row.first, row.end());
}

}  // namespace facecap::viewer

#pragma once
// The gap manager (issues 19 and 21), the tab beside the cleaning panel: every gap of every
// marker of the open take in a sortable table (GapTableModel: marker, first and last frame,
// length in frames and seconds, the neighbours, the plan, and after a fill the method, detail,
// validation RMSE of the choice and of PCHIP, or why it was not filled). Selecting a row selects
// the marker, moves the cursor to the gap's first frame and gives the cleaning panel the gap's
// range (GapSelected). "Fill selected" fills the selected gaps with the method and donors in the
// controls; "Fill all" fills every gap with its own plan ("Set for selected" plans gaps without
// filling; unplanned = auto). Both run prep's filler with the same options as `facecap fill`
// (ComputeFills in viewer/cleaning_ops.h, the cleaning panel's workflow too) on a worker thread,
// up to the maximum gap length set here, and push ONE undoable command: an undo restores every
// gap of that fill. A gap left missing gets its reason in the table and the status line.
#include <vector>

#include <QString>
#include <QWidget>

#include "viewer/gap_manager_model.h"

class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QListWidget;
class QPushButton;
class QSortFilterProxyModel;
class QTableView;

namespace facecap::viewer {

class BackgroundJob;
class StudioContext;

class GapManager : public QWidget {
  Q_OBJECT

 public:
  explicit GapManager(StudioContext* context, QWidget* parent = nullptr);

  GapTableModel* model() const { return model_; }
  QSortFilterProxyModel* proxy() const { return proxy_; }  // the table's (sorted) view of the model
  QTableView* table() const { return table_; }

  void SetMaxGap(double seconds);
  double max_gap_s() const;
  // The controls' method and the markers checked as donors.
  void SetControls(const GapPlan& plan);
  GapPlan ControlsPlan() const;
  // Selects these model rows in the table (tests, scripted use).
  void SelectRows(const std::vector<int>& model_rows);
  // The model rows selected in the table, in model order.
  std::vector<int> SelectedRows() const;
  // Plans the selected gaps with the controls' method and donors (no fill). False, with the
  // reason in the status line, when nothing is selected or the plan is not valid (rigid with
  // fewer than 3 donors).
  bool PlanSelected();
  // Start a fill (see the header comment); the job finishes with Finished, and FillFinished
  // follows with the status line. nullptr when nothing could start (the reason in the status line).
  BackgroundJob* FillSelected();
  BackgroundJob* FillAll();
  bool busy() const { return busy_; }
  const QString& status() const { return status_; }

 signals:
  void GapSelected(int marker, qint64 first, qint64 end);  // [first, end)
  void FillFinished(const QString& status);

 private:
  struct Target {
    int row;
    GapPlan plan;
  };
  BackgroundJob* StartFill(std::vector<Target> targets);
  // Checks a plan as prep would (GapFillOptions::Check); "" when it is valid.
  QString CheckPlan(const GapPlan& plan) const;
  void Refresh();
  void FillDonorList();
  void ShowStatus(const QString& text);
  void OnCurrentRowChanged();

  StudioContext* context_;
  GapTableModel* model_;
  QSortFilterProxyModel* proxy_;
  QTableView* table_;
  QLabel* summary_;
  QComboBox* method_;
  QListWidget* donors_;
  QDoubleSpinBox* max_gap_;
  QPushButton *plan_, *fill_selected_, *fill_all_;
  QLabel* status_label_;
  QString status_;
  bool busy_ = false;
};

}  // namespace facecap::viewer

#pragma once
// The session browser panel: the catalog's takes in a sortable, filterable table; double-click
// (or Enter) opens a take; Accept/Reject and notes are written to the catalog through
// acq::Catalog, the same library `facecap takes` uses.
#include <filesystem>
#include <string>
#include <vector>

#include <QWidget>

class QComboBox;
class QLabel;
class QLineEdit;
class QPushButton;
class QTableView;

namespace facecap::viewer {

class StudioContext;
class TakesFilterProxy;
class TakesTableModel;

class SessionBrowser : public QWidget {
  Q_OBJECT

 public:
  explicit SessionBrowser(StudioContext* context, QWidget* parent = nullptr);

  QTableView* table() const { return table_; }
  TakesTableModel* model() const { return model_; }
  TakesFilterProxy* proxy() const { return proxy_; }
  QLineEdit* filter_edit() const { return filter_; }
  QLabel* summary_label() const { return summary_; }  // "N of M takes": shown of all

  // Re-reads the catalog (after recording or prep added or changed takes).
  void Reload();
  // Selects the row of `take_id` in the table; false when it is not shown.
  bool SelectTake(const std::string& take_id);
  // The take ids of the selected rows, in table order.
  std::vector<std::string> SelectedTakes() const;
  // Writes the status to the catalog for the selected takes ("rejected", or for accept the status
  // the take's history supports). Returns false after reporting an error.
  bool SetSelectedStatus(bool accept);
  bool SetNotes(const std::string& take_id, const std::string& notes);

 signals:
  void OpenSessionRequested();
  void NewSessionRequested();

 private:
  void OpenCurrent();
  void ShowSummary();

  StudioContext* context_;
  TakesTableModel* model_;
  TakesFilterProxy* proxy_;
  QTableView* table_;
  QLineEdit* filter_;
  QComboBox *status_, *emotion_;
  QPushButton *accept_, *reject_;
  QLabel* summary_;
};

// The status a take returns to when accepted: "labelled" when take.json's history has a labels
// stage, "cleaned" after head frame/gaps/filter or a studio edit, else "recorded". (The catalog
// has no "accepted": accepting undoes a rejection.)
std::string AcceptedStatus(const std::filesystem::path& take_json);

}  // namespace facecap::viewer

#pragma once
// The session's takes as a Qt table (one row per catalog row) and the proxy that sorts and
// filters it. Notes are editable in place; the edit is handed to whoever writes the catalog
// (NotesEdited), so the model never owns the database.
#include <vector>

#include <QAbstractTableModel>
#include <QSortFilterProxyModel>

#include "acquisition/catalog/catalog.h"

namespace facecap::viewer {

class TakesTableModel : public QAbstractTableModel {
  Q_OBJECT

 public:
  enum Column { kId, kSentence, kEmotion, kTake, kDuration, kStatus, kDropped, kNotes, kPrompt, kColumnCount };
  static constexpr int kSortRole = Qt::UserRole + 1;  // raw values (numbers sort as numbers)

  explicit TakesTableModel(QObject* parent = nullptr) : QAbstractTableModel(parent) {}

  void SetRows(std::vector<acq::TakeRow> rows);
  // Replaces the row with the same id (after a status or notes change).
  void UpdateRow(const acq::TakeRow& row);
  const acq::TakeRow& row(int index) const { return rows_.at(index); }
  // The open take while it has unsaved changes ("" for none): its id shows "id *", in bold.
  void SetModifiedTake(const std::string& id);
  const std::string& modified_take() const { return modified_; }
  int FindRow(const std::string& id) const;

  int rowCount(const QModelIndex& parent = {}) const override { return parent.isValid() ? 0 : static_cast<int>(rows_.size()); }
  int columnCount(const QModelIndex& parent = {}) const override { return parent.isValid() ? 0 : kColumnCount; }
  QVariant data(const QModelIndex& index, int role) const override;
  QVariant headerData(int section, Qt::Orientation orientation, int role) const override;
  Qt::ItemFlags flags(const QModelIndex& index) const override;
  bool setData(const QModelIndex& index, const QVariant& value, int role) override;

 signals:
  void NotesEdited(const QString& take_id, const QString& notes);

 private:
  std::vector<acq::TakeRow> rows_;
  std::string modified_;
};

// Free text over id, sentence, emotion, prompt and notes; exact status and emotion (empty = any).
class TakesFilterProxy : public QSortFilterProxyModel {
  Q_OBJECT

 public:
  explicit TakesFilterProxy(QObject* parent = nullptr);
  void SetText(const QString& text);
  void SetStatus(const QString& status);
  void SetEmotion(const QString& emotion);

 protected:
  bool filterAcceptsRow(int source_row, const QModelIndex& source_parent) const override;

 private:
  QString text_, status_, emotion_;
};

}  // namespace facecap::viewer

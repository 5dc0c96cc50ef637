#include "viewer/takes_table_model.h"

#include <QColor>
#include <QFont>

namespace facecap::viewer {

void TakesTableModel::SetRows(std::vector<acq::TakeRow> rows) {
  beginResetModel();
  rows_ = std::move(rows);
  endResetModel();
}

int TakesTableModel::FindRow(const std::string& id) const {
  for (int i = 0; i < static_cast<int>(rows_.size()); ++i)
    if (rows_[i].id == id) return i;
  return -1;
}

void TakesTableModel::UpdateRow(const acq::TakeRow& row) {
  const int i = FindRow(row.id);
  if (i < 0) {
    beginInsertRows({}, static_cast<int>(rows_.size()), static_cast<int>(rows_.size()));
    rows_.push_back(row);
    endInsertRows();
    return;
  }
  rows_[i] = row;
  emit dataChanged(index(i, 0), index(i, kColumnCount - 1));
}

void TakesTableModel::SetModifiedTake(const std::string& id) {
  if (id == modified_) return;
  const int before = FindRow(modified_);
  modified_ = id;
  for (const int row : {before, FindRow(modified_)})
    if (row >= 0) emit dataChanged(index(row, kId), index(row, kId));
}

QVariant TakesTableModel::data(const QModelIndex& index, int role) const {
  if (!index.isValid() || index.row() >= static_cast<int>(rows_.size())) return {};
  const acq::TakeRow& r = rows_[index.row()];
  if (role == kSortRole) {
    switch (index.column()) {
      case kTake: return r.take_number;
      case kDuration: return r.duration_s;
      case kDropped: return static_cast<qlonglong>(r.dropped_frames);
      case kId: return QString::fromStdString(r.id);
      default: return data(index, Qt::DisplayRole);
    }
  }
  if (role == Qt::DisplayRole || role == Qt::EditRole) {
    switch (index.column()) {
      case kId: return QString::fromStdString(r.id) + (role == Qt::DisplayRole && r.id == modified_ ? " *" : "");
      case kSentence: return QString::fromStdString(r.sentence_id);
      case kEmotion: return QString::fromStdString(r.emotion);
      case kTake: return r.take_number;
      case kDuration: return QString::number(r.duration_s, 'f', 2);
      case kStatus: return QString::fromStdString(r.status) + (r.recovered ? " (recovered)" : "");
      case kDropped: return static_cast<qlonglong>(r.dropped_frames);
      case kNotes: return QString::fromStdString(r.notes);
      case kPrompt: return QString::fromStdString(r.prompt_text);
      default: return {};
    }
  }
  if (index.column() == kId && !modified_.empty() && r.id == modified_) {
    if (role == Qt::ToolTipRole) return QStringLiteral("unsaved changes (File ▸ Save take, Ctrl+S)");
    if (role == Qt::FontRole) {
      QFont font;
      font.setBold(true);
      return font;
    }
  }
  if (role == Qt::ForegroundRole && index.column() == kStatus) {
    if (r.status == "rejected") return QColor(200, 60, 60);
    if (r.status == "labelled") return QColor(40, 140, 60);
  }
  if (role == Qt::TextAlignmentRole && (index.column() == kTake || index.column() == kDuration || index.column() == kDropped))
    return int(Qt::AlignRight | Qt::AlignVCenter);
  if (role == Qt::ToolTipRole) return QString::fromStdString(r.prompt_text);
  return {};
}

QVariant TakesTableModel::headerData(int section, Qt::Orientation orientation, int role) const {
  if (orientation != Qt::Horizontal || role != Qt::DisplayRole) return {};
  static const char* names[kColumnCount] = {"Take", "Sentence", "Emotion", "No.", "Duration (s)", "Status", "Dropped", "Notes", "Prompt"};
  return section >= 0 && section < kColumnCount ? QString(names[section]) : QVariant();
}

Qt::ItemFlags TakesTableModel::flags(const QModelIndex& index) const {
  Qt::ItemFlags f = QAbstractTableModel::flags(index);
  if (index.column() == kNotes) f |= Qt::ItemIsEditable;
  return f;
}

bool TakesTableModel::setData(const QModelIndex& index, const QVariant& value, int role) {
  if (role != Qt::EditRole || index.column() != kNotes || index.row() >= static_cast<int>(rows_.size())) return false;
  // The row changes only when the catalog accepted the notes (UpdateRow from the browser).
  emit NotesEdited(QString::fromStdString(rows_[index.row()].id), value.toString());
  return true;
}

TakesFilterProxy::TakesFilterProxy(QObject* parent) : QSortFilterProxyModel(parent) {
  setSortRole(TakesTableModel::kSortRole);
  setSortCaseSensitivity(Qt::CaseInsensitive);
}

void TakesFilterProxy::SetText(const QString& text) {
  text_ = text.trimmed();
  invalidateFilter();
}

void TakesFilterProxy::SetStatus(const QString& status) {
  status_ = status;
  invalidateFilter();
}

void TakesFilterProxy::SetEmotion(const QString& emotion) {
  emotion_ = emotion;
  invalidateFilter();
}

bool TakesFilterProxy::filterAcceptsRow(int source_row, const QModelIndex&) const {
  const auto* model = static_cast<const TakesTableModel*>(sourceModel());
  const acq::TakeRow& r = model->row(source_row);
  if (!status_.isEmpty() && QString::fromStdString(r.status) != status_) return false;
  if (!emotion_.isEmpty() && QString::fromStdString(r.emotion) != emotion_) return false;
  if (text_.isEmpty()) return true;
  for (const std::string* field : {&r.id, &r.sentence_id, &r.emotion, &r.prompt_text, &r.notes})
    if (QString::fromStdString(*field).contains(text_, Qt::CaseInsensitive)) return true;
  return false;
}

}  // namespace facecap::viewer

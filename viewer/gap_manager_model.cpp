#include "viewer/gap_manager_model.h"

#include <cmath>
#include <set>

namespace facecap::viewer {

using Method = prep::GapFillOptions::Method;

std::string DescribePlan(const GapPlan& plan) {
  std::string donors;
  for (const auto& name : plan.donors) donors += (donors.empty() ? "" : " ") + name;
  switch (plan.method) {
    case Method::kAuto: return donors.empty() ? "auto" : "auto, donors " + donors;
    case Method::kPchip: return "spline (pchip)";
    case Method::kPca: return "pca";
    case Method::kRigid: return donors.empty() ? "rigid" : "rigid: " + donors;
    case Method::kPattern: return donors.empty() ? "pattern" : "pattern: " + donors;
  }
  return "?";
}

std::vector<GapRow> ListGaps(const core::Take& take) {
  std::vector<GapRow> rows;
  for (int m = 0; m < take.marker_count(); ++m)
    for (const SampleRun& run : MissingRuns(take, m)) {
      GapRow row;
      row.marker = m;
      row.marker_name = take.marker_names[static_cast<std::size_t>(m)];
      row.first = run.first;
      row.frames = run.frames;
      row.seconds = take.rate_hz > 0 ? static_cast<double>(run.frames) / take.rate_hz : 0.0;
      rows.push_back(std::move(row));
    }
  return rows;
}

namespace {

void SetNeighbours(const core::Take& take, GapRow& row) {
  row.before = row.first > 0 ? row.first - 1 : -1;
  row.after = row.end() < take.frame_count() ? row.end() : take.frame_count();
  if (row.before >= 0) row.before_mm = take.Position(row.before, row.marker);
  if (row.after < take.frame_count()) row.after_mm = take.Position(row.after, row.marker);
}

// The gap's samples are all present and flagged filled: the fill that filled them is in effect.
bool StillFilled(const core::Take& take, int marker, std::int64_t first, std::int64_t frames) {
  if (marker < 0 || marker >= take.marker_count() || first < 0 || first + frames > take.frame_count()) return false;
  for (std::int64_t f = first; f < first + frames; ++f)
    if (!take.IsPresent(f, marker) || !(take.flags(f, marker) & core::kFilled)) return false;
  return frames > 0;
}

QString Neighbour(std::int64_t frame, const Eigen::Vector3f& mm, bool start, std::int64_t frames) {
  if (start && frame < 0) return "take start";
  if (!start && frame >= frames) return "take end";
  if (!mm.allFinite()) return QString("frame %1 (missing)").arg(frame);
  return QString("frame %1 (%2, %3, %4)").arg(frame).arg(mm.x(), 0, 'f', 1).arg(mm.y(), 0, 'f', 1).arg(mm.z(), 0, 'f', 1);
}

QString Millimetres(double value) { return std::isfinite(value) ? QString::number(value, 'f', 2) : QString("—"); }

}  // namespace

GapTableModel::GapTableModel(QObject* parent) : QAbstractTableModel(parent) {}

void GapTableModel::Refresh(const TakeData* take) {
  beginResetModel();
  rows_.clear();
  if (!take) {
    plans_.clear();
    outcomes_.clear();
    rate_hz_ = 0.0;
    take_frames_ = 0;
  } else {
    const core::Take& lab = take->lab;
    rate_hz_ = lab.rate_hz;
    take_frames_ = lab.frame_count();
    rows_ = ListGaps(lab);
    std::set<Key> listed;
    for (const GapRow& row : rows_) listed.insert(KeyOf(row));
    // Gaps this manager filled, while their samples are still that fill.
    for (const auto& [key, outcome] : outcomes_) {
      const auto& [marker, first, frames] = key;
      if (!outcome.filled || listed.count(key) || !StillFilled(lab, marker, first, frames)) continue;
      GapRow row;
      row.marker = marker;
      row.marker_name = lab.marker_names[static_cast<std::size_t>(marker)];
      row.first = first;
      row.frames = frames;
      row.seconds = rate_hz_ > 0 ? static_cast<double>(frames) / rate_hz_ : 0.0;
      row.filled = true;
      rows_.push_back(std::move(row));
    }
    std::stable_sort(rows_.begin(), rows_.end(),
                     [](const GapRow& a, const GapRow& b) { return std::tie(a.marker, a.first) < std::tie(b.marker, b.first); });
    for (GapRow& row : rows_) {
      SetNeighbours(lab, row);
      if (auto plan = plans_.find(KeyOf(row)); plan != plans_.end()) row.plan = plan->second;
      // An outcome is shown while it describes the samples: a fill undone is a gap again.
      if (auto outcome = outcomes_.find(KeyOf(row)); outcome != outcomes_.end() && outcome->second.filled == row.filled)
        row.outcome = outcome->second;
    }
  }
  endResetModel();
}

void GapTableModel::SetPlan(int i, GapPlan plan) {
  GapRow& row = rows_[static_cast<std::size_t>(i)];
  plans_[KeyOf(row)] = plan;
  row.plan = std::move(plan);
  emit dataChanged(index(i, kPlan), index(i, kPlan));
}

void GapTableModel::SetOutcome(const GapRow& row, GapOutcome outcome) { outcomes_[KeyOf(row)] = std::move(outcome); }

void GapTableModel::Forget() {
  plans_.clear();
  outcomes_.clear();
}

int GapTableModel::rowCount(const QModelIndex& parent) const { return parent.isValid() ? 0 : static_cast<int>(rows_.size()); }

int GapTableModel::columnCount(const QModelIndex& parent) const { return parent.isValid() ? 0 : kColumnCount; }

QVariant GapTableModel::headerData(int section, Qt::Orientation orientation, int role) const {
  if (orientation != Qt::Horizontal || role != Qt::DisplayRole) return QAbstractTableModel::headerData(section, orientation, role);
  static const char* const names[kColumnCount] = {"Marker", "First", "Last",   "Frames",    "Seconds",    "Before", "After",
                                                  "Plan",   "State", "Method", "Detail",    "RMSE (mm)",  "PCHIP RMSE (mm)",
                                                  "Reason"};
  return section >= 0 && section < kColumnCount ? QVariant(names[section]) : QVariant();
}

QVariant GapTableModel::data(const QModelIndex& index, int role) const {
  if (!index.isValid() || index.row() >= rowCount()) return {};
  const GapRow& row = rows_[static_cast<std::size_t>(index.row())];
  const prep::GapReport* report = row.outcome && row.outcome->report ? &*row.outcome->report : nullptr;
  const double rmse = report ? report->validation_rmse_mm : NAN;
  const double pchip_rmse = report ? report->pchip_validation_rmse_mm : NAN;
  const QString state = row.filled ? "filled" : (row.outcome ? "not filled" : "missing");
  if (role == kSortRole) {
    switch (index.column()) {
      case kFirst: return QVariant::fromValue<qlonglong>(row.first);
      case kLast: return QVariant::fromValue<qlonglong>(row.end() - 1);
      case kFrames: return QVariant::fromValue<qlonglong>(row.frames);
      case kSeconds: return row.seconds;
      case kBefore: return QVariant::fromValue<qlonglong>(row.before);
      case kAfter: return QVariant::fromValue<qlonglong>(row.after);
      // Missing values sort after every number.
      case kRmse: return std::isfinite(rmse) ? rmse : 1e300;
      case kPchipRmse: return std::isfinite(pchip_rmse) ? pchip_rmse : 1e300;
      default: break;
    }
    role = Qt::DisplayRole;
  }
  if (role == Qt::TextAlignmentRole) {
    const int c = index.column();
    const bool number = c == kFirst || c == kLast || c == kFrames || c == kSeconds || c == kRmse || c == kPchipRmse;
    return number ? QVariant(Qt::AlignRight | Qt::AlignVCenter) : QVariant();
  }
  if (role == Qt::ToolTipRole && index.column() == kReason && row.outcome) return QString::fromStdString(row.outcome->reason);
  if (role != Qt::DisplayRole) return {};
  switch (index.column()) {
    case kMarker: return QString::fromStdString(row.marker_name);
    case kFirst: return QString::number(row.first);
    case kLast: return QString::number(row.end() - 1);
    case kFrames: return QString::number(row.frames);
    case kSeconds: return QString::number(row.seconds, 'f', 3);
    case kBefore: return Neighbour(row.before, row.before_mm, true, take_frames_);
    case kAfter: return Neighbour(row.after, row.after_mm, false, take_frames_);
    case kPlan: return QString::fromStdString(DescribePlan(row.plan));
    case kState: return state;
    case kMethod: return report && report->filled ? QString::fromStdString(report->method) : QString();
    case kDetail: return report ? QString::fromStdString(report->detail) : QString();
    case kRmse: return report ? Millimetres(rmse) : QString();
    case kPchipRmse: return report ? Millimetres(pchip_rmse) : QString();
    case kReason: return row.outcome ? QString::fromStdString(row.outcome->reason) : QString();
    default: return {};
  }
}

}  // namespace facecap::viewer

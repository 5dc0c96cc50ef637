#pragma once
// The gap manager's table (viewer/gap_manager.h): every gap of every marker of the open take, its
// neighbours, the method planned for it and, after a fill, what prep's filler did with it (the
// GapReport: method, detail, validation RMSE of the choice and of PCHIP, or why it was left
// missing). The rows follow the take: after every edit they are the take's missing runs, plus the
// gaps a fill of this manager filled while those samples are still its fill (an undo makes them
// gaps again, a redo filled again).
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include <Eigen/Core>
#include <QAbstractTableModel>

#include "prep/gap_fill.h"
#include "viewer/take_document.h"

namespace facecap::viewer {

// How one gap is to be filled: prep's method and the donors for rigid and pattern (empty =
// prep's choice).
struct GapPlan {
  prep::GapFillOptions::Method method = prep::GapFillOptions::Method::kAuto;
  std::vector<std::string> donors;
  bool operator==(const GapPlan&) const = default;
};
// "auto", "spline (pchip)", "rigid: A B C", "pattern: C".
std::string DescribePlan(const GapPlan& plan);

// What one fill did to one gap.
struct GapOutcome {
  bool filled = false;
  std::int64_t filled_samples = 0;
  std::optional<prep::GapReport> report;  // prep's report of the gap (none: nothing fillable in it)
  std::string reason;  // why it was not filled (DescribeUnfilled, cleaning_ops.h), else prep's note
};

// One row of the table.
struct GapRow {
  int marker = 0;
  std::string marker_name;
  std::int64_t first = 0, frames = 0;
  double seconds = 0.0;
  // The present samples beside the gap: frame (-1 = the gap starts the take, `take frames` = it
  // ends it) and position in mm (lab).
  std::int64_t before = -1, after = -1;
  Eigen::Vector3f before_mm = Eigen::Vector3f::Constant(NAN), after_mm = Eigen::Vector3f::Constant(NAN);
  bool filled = false;  // the gap's samples are (still) the manager's fill
  GapPlan plan;
  std::optional<GapOutcome> outcome;  // of the last fill that included it (shown when it still holds)
  std::int64_t end() const { return first + frames; }
};

// The gaps (missing runs, lab) of every marker of `take`, in marker then frame order, with their
// neighbours; plans and outcomes empty.
std::vector<GapRow> ListGaps(const core::Take& take);

class GapTableModel : public QAbstractTableModel {
  Q_OBJECT

 public:
  enum Column {
    kMarker, kFirst, kLast, kFrames, kSeconds, kBefore, kAfter, kPlan, kState, kMethod, kDetail, kRmse, kPchipRmse,
    kReason, kColumnCount
  };
  // The numeric value of a cell for sorting (frames, seconds, RMSE; text columns their text).
  static constexpr int kSortRole = Qt::UserRole;

  explicit GapTableModel(QObject* parent = nullptr);

  // Rebuilds the rows from `take` (nullptr: none), keeping plans and outcomes by (marker, first,
  // frames).
  void Refresh(const TakeData* take);
  const std::vector<GapRow>& rows() const { return rows_; }
  const GapRow& row(int i) const { return rows_[static_cast<std::size_t>(i)]; }
  void SetPlan(int i, GapPlan plan);
  // The outcome of a fill of row `i`'s gap (kept by its marker, first frame and length).
  void SetOutcome(const GapRow& row, GapOutcome outcome);
  // Drops every plan and outcome (another take, or the take's frames moved by a trim).
  void Forget();

  int rowCount(const QModelIndex& parent = {}) const override;
  int columnCount(const QModelIndex& parent = {}) const override;
  QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
  QVariant headerData(int section, Qt::Orientation orientation, int role = Qt::DisplayRole) const override;

 private:
  using Key = std::tuple<int, std::int64_t, std::int64_t>;
  static Key KeyOf(const GapRow& row) { return {row.marker, row.first, row.frames}; }
  std::vector<GapRow> rows_;
  std::map<Key, GapPlan> plans_;
  std::map<Key, GapOutcome> outcomes_;
  double rate_hz_ = 0.0;
  std::int64_t take_frames_ = 0;
};

}  // namespace facecap::viewer

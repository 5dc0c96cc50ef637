#pragma once
// The linear map from facial-marker positions to the 38 marker-driven MPEG-4 FAPs (Beskow &
// Nordenberg, eq. 1):
//
//   F = F0 + U⁻¹ · M · (X − X0)
//
//   X   3n-vector of the n facial markers' positions in the head frame (mm), x y z per marker, in
//       marker_names() order (the layout's facial markers, in layout order)
//   X0  the same on the neutral face (from the layout's neutral_mm, or a session's own neutral)
//   M   38 × 3n, dimensionless: row r gives FAP r's displacement along its MPEG-4 direction (mm) as
//       a weighted sum of marker displacement components
//   U   38 × 38 diagonal, the size of one unit (mm per FAPU) of each FAP's unit (fapu.h)
//   F0  38-vector of FAP values on the neutral face (FAPU; normally 0)
//   F   FAP values in FAPU, rows in MarkerFapIds() order (3–18, 31–42, 51–60)
//
// Inverse (for animating markers from FAPs, e.g. the simulator): X = X0 + (U⁻¹M)⁺ (F − F0), the
// minimum-norm least-squares solution. M is rank-deficient by construction (inner-lip FAPs 4–13
// have no markers of their own and repeat the outer-lip rows, see data/fap_maps/paper29.json), so
// ToFaps(ToMarkers(f)) == f holds exactly only for f in the range of M — which every f computed
// from markers is; any other f comes back as its least-squares projection (ProjectFaps).
//
// File format (JSON, "version" 1):
//   {"format": "facecap-fap-map", "version": 1, "layout": "paper29",
//    "rows": [{"fap": 3, "terms": [{"marker": "Chin", "axis": "y", "weight": -1.0}, ...],
//              "f0": 0.0, "note": "why this row looks like it does"}, ...]}
// Exactly one row for each of the 38 FAPs, in any order; "f0" (FAPU, default 0) and "note" are
// optional; "layout" is informative (markers are matched by name). Each term names a facial
// marker of the layout, an axis x|y|z of the head frame and a finite weight; a (marker, axis) pair
// appears at most once per row. A row without terms leaves its FAP constant at f0.
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/marker_layout.h"
#include "core/mpeg4/fapu.h"
#include "core/take.h"

namespace facecap::core {

class FapMap {
 public:
  FapMap() = default;
  // Validates the shapes (m: 38 × 3n, x0: 3n, f0: 38, all finite; fapu.Check()) and precomputes
  // the units and the pseudo-inverse. Throws Error naming the bad argument.
  FapMap(std::vector<std::string> marker_names, Eigen::MatrixXd m, Eigen::VectorXd x0, Eigen::VectorXd f0,
         Fapu fapu, std::string layout_name = {});

  // Parses and validates a map file against `layout` (every marker named exists and is facial,
  // every fap id is one of the 38 and appears once, axes x|y|z, finite weights). X0 comes from
  // the layout's neutral_mm. Throws FormatError naming the file and the row (e.g. "rows[4]
  // (FAP 8).terms[1]") or the facial marker without neutral_mm.
  static FapMap FromJson(const std::string& text, const std::string& source_name, const MarkerLayout& layout,
                         const Fapu& fapu);
  // FromJson of a file; IoError when it cannot be read.
  static FapMap Load(const std::filesystem::path& path, const MarkerLayout& layout, const Fapu& fapu);
  // The file format above (terms for the non-zero weights of m).
  std::string ToJson() const;

  const std::vector<int>& fap_ids() const { return fap_ids_; }
  const std::vector<std::string>& marker_names() const { return marker_names_; }
  int marker_count() const { return static_cast<int>(marker_names_.size()); }
  const Eigen::MatrixXd& m() const { return m_; }
  const Eigen::VectorXd& x0() const { return x0_; }
  const Eigen::VectorXd& f0() const { return f0_; }
  const Fapu& fapu() const { return fapu_; }
  const std::string& layout_name() const { return layout_name_; }
  // mm per FAPU of each row (U's diagonal).
  const Eigen::VectorXd& unit_mm() const { return unit_mm_; }
  // Rank of M (38 would mean every FAP vector is reachable by some marker configuration).
  int rank() const { return rank_; }

  // A session's own neutral face (3n, head frame mm) or neutral FAP values (38, FAPU); neither
  // changes M or the pseudo-inverse. Throw Error on a wrong size or non-finite value.
  void set_x0(const Eigen::VectorXd& x0);
  void set_f0(const Eigen::VectorXd& f0);

  // F for one frame, x_head_mm of size 3n. A FAP is NaN exactly when a marker component its row
  // uses is NaN (missing markers do not spoil the other FAPs). Throws Error on a wrong size.
  Eigen::VectorXd ToFaps(const Eigen::Ref<const Eigen::VectorXd>& x_head_mm) const;
  // Row by row: frames × 3n (head frame mm) → frames × 38 (FAPU), with the same NaN rule.
  Eigen::MatrixXd ToFapFrames(const Eigen::Ref<const Eigen::MatrixXd>& x_head_mm) const;

  // X0 + (U⁻¹M)⁺ (F − F0): the minimum-norm marker configuration whose FAPs best match `faps`
  // (38, FAPU). Markers no row uses stay at X0. NaN in `faps` gives NaN markers.
  Eigen::VectorXd ToMarkers(const Eigen::Ref<const Eigen::VectorXd>& faps) const;
  // Row by row: frames × 38 → frames × 3n.
  Eigen::MatrixXd ToMarkerFrames(const Eigen::Ref<const Eigen::MatrixXd>& faps) const;
  // The same as floats into `markers` (resized to frames × 3·markers: a Take's positions), a block
  // of frames at a time, so an hour of synthesis makes no frames-sized double temporaries.
  void ToMarkerFrames(const Eigen::Ref<const Eigen::MatrixXd>& faps, PointMatrix& markers) const;
  // The same for FAPs that are a low-rank product, faps = scores · components + meanᵀ (a PCA's
  // reconstruction: scores frames × K, components K × 38, mean 38), without forming the FAPs:
  // the map is folded into the K rows first, so each frame costs K·3n instead of 38·3n
  // multiply-adds (synthesis: K = 10). Float arithmetic; agrees with the path through the FAPs
  // to ~1e−5 of the markers' range. Throws Error on mismatched sizes.
  void ToMarkerFramesFromScores(const Eigen::Ref<const Eigen::MatrixXd>& scores,
                                const Eigen::Ref<const Eigen::MatrixXd>& components,
                                const Eigen::Ref<const Eigen::VectorXd>& mean, PointMatrix& markers) const;
  // ToFaps(ToMarkers(faps)): the nearest reachable FAP vector (orthogonal projection onto the
  // range of U⁻¹M, in FAPU).
  Eigen::VectorXd ProjectFaps(const Eigen::Ref<const Eigen::VectorXd>& faps) const;

 private:
  struct Term {
    int column;
    double weight;
  };

  std::vector<int> fap_ids_;
  std::vector<std::string> marker_names_;
  std::string layout_name_;
  Eigen::MatrixXd m_;
  Eigen::VectorXd x0_;
  Eigen::VectorXd f0_;
  Fapu fapu_;
  Eigen::VectorXd unit_mm_;
  std::vector<std::vector<Term>> terms_;  // the non-zeros of each row of m_, for NaN-safe ToFaps
  Eigen::MatrixXd pseudo_inverse_;        // 3n × 38, of U⁻¹M
  int rank_ = 0;
};

}  // namespace facecap::core

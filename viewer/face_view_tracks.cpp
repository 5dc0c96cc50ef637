#include "viewer/face_view_tracks.h"

#include <cmath>

#include "core/error.h"
#include "core/io/fap_file.h"
#include "core/options.h"
#include "core/mpeg4/fap_table.h"
#include "prep/fap_stage.h"

namespace facecap::viewer {

core::FapSequence FapStream(const Eigen::MatrixXd& values, const std::vector<int>& ids, double fps, const std::string& name) {
  FACECAP_CHECK(values.cols() == static_cast<Eigen::Index>(ids.size()));
  core::FapSequence sequence(values.rows(), fps);
  sequence.name = name;
  for (Eigen::Index f = 0; f < values.rows(); ++f)
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const double v = values(f, static_cast<Eigen::Index>(k));
      if (std::isfinite(v)) sequence.Set(f, ids[k], v);
    }
  return sequence;
}

FaceTrack RecordedTrack(prep::PrepTake take, const prep::SessionContext& context) {
  prep::RunFaps(take, context, {});
  FaceTrack track;
  track.label = "recorded " + take.id;
  track.faps = FapStream(take.faps, core::MarkerFapIds(), take.lab.rate_hz, take.id);
  return track;
}

FaceTrack ReadFapTrack(const std::filesystem::path& file) {
  FaceTrack track;
  track.faps = io::ReadFap(file);
  if (track.faps.frame_count() == 0) throw FormatError(file.string(), {}, "at least one frame to play (the file has none)");
  if (!std::isfinite(track.faps.fps) || track.faps.fps < 1.0 || track.faps.fps > 240.0)
    throw FormatError(file.string(), {}, "a frame rate of 1..240 fps in the header (found " + DescribeValue(track.faps.fps) + ")");
  track.label = file.filename().string();
  return track;
}

}  // namespace facecap::viewer

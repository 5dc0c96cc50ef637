#pragma once
// The face view: the talking head (facecap's shipped MPEG-4 face, render::FaceScene deformed by
// face::FaceDeformer) playing FAP streams beside the 3D marker view. One face per FaceTrack in a
// grid — the open take's recorded FAPs, a synthesis beside its recording, the emotions of one
// sentence side by side, or .fap files — all in one VTK window (one renderer per cell, so one
// OpenGL context and one read-back however many faces there are).
//
// Time comes from the studio: every face shows the frame of its stream at the context's current
// time (frame / take rate), so the timeline's play clock, scrubbing and stepping drive it with
// the take's audio, at the take's rate whatever the streams' own rates.
//
// Sources: when a session take's head frame is ready the view shows that take's FAPs as prep
// computes them (RecordedTrack); the training panel hands over syntheses (SetTracks); Open .fap…
// plays a file as the open take (with the WAV of the same name beside it as its audio); Add
// .fap… puts a file beside what is shown.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <QRect>
#include <QString>
#include <QWidget>

#include "viewer/face_view_tracks.h"

class QComboBox;
class QLabel;
class QResizeEvent;

namespace facecap::face {
class FaceDeformer;
struct FaceModel;
}  // namespace facecap::face

namespace facecap::viewer {

class StudioContext;
class VtkGlWidget;

class FaceView : public QWidget {
  Q_OBJECT

 public:
  explicit FaceView(StudioContext* context, QWidget* parent = nullptr);
  ~FaceView() override;

  // Replaces the faces shown (an empty list clears the view). The face model is loaded and rigged
  // the first time (a few hundred ms); when it cannot be, the view says why and shows nothing.
  void SetTracks(std::vector<FaceTrack> tracks);
  void AddTrack(FaceTrack track);
  int track_count() const { return static_cast<int>(cells_.size()); }
  const FaceTrack& track(int cell) const;
  // Plays `file` as the open take: a stand-in take of the stream's length and rate whose markers
  // are the face's feature points, with <file stem>.wav beside it as its audio when there is one.
  // False after reporting the error.
  bool OpenFapFile(const std::filesystem::path& file);

  // What cell `cell` shows now: its stream's frame and the deformed vertices (mm, head frame).
  std::int64_t shown_frame(int cell) const;
  const Eigen::Matrix3Xf& shown_vertices(int cell) const;
  // Where cell `cell` lies in the GL widget's frame (device pixels, origin top left), and where a
  // head-frame point lands there for the camera last rendered.
  QRect CellRect(int cell) const;
  QPointF PixelOf(int cell, const Eigen::Vector3d& point_mm) const;
  // The deformer the view plays with (nullptr before the first track or when the face failed).
  const face::FaceDeformer* deformer() const;
  VtkGlWidget* gl_widget() const { return gl_; }
  QLabel* info() const { return info_; }
  // Frames every face's camera again (front or three-quarter).
  void ResetCameras();

 signals:
  // The faces shown changed (count or streams).
  void TracksChanged();

 protected:
  void resizeEvent(QResizeEvent* event) override;

 private:
  struct Cell;
  bool EnsureFace();
  void UpdateVisibility();
  void ShowRecordedTake();
  void LayOut();
  void Refresh();

  StudioContext* context_;
  VtkGlWidget* gl_;
  QComboBox* view_;
  QLabel* info_;
  std::vector<std::unique_ptr<Cell>> cells_;
  std::vector<std::unique_ptr<Cell>> spare_;  // cells not shown now (their renderers do not draw)
  QString face_error_;
  bool recorded_shown_ = false;    // the cells are the open take's recording (recomputed after edits)
  bool recorded_pending_ = false;  // a session take of a face layout is open: its recording follows
  bool visibility_queued_ = false;
};

}  // namespace facecap::viewer

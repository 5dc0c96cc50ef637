#include "viewer/face_view.h"

#include <algorithm>
#include <cmath>

#include <QComboBox>
#include <QFileDialog>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QResizeEvent>
#include <QStringList>
#include <QTimer>
#include <QVBoxLayout>

#include <vtkCamera.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "face/face_deformer.h"
#include "face/face_model.h"
#include "render/face_scene.h"
#include "render/fap_playback.h"
#include "viewer/error_report.h"
#include "viewer/studio_context.h"
#include "viewer/vtk_gl_widget.h"
#include "viewer/waveform.h"

namespace facecap::viewer {
namespace {

// The shipped face, rigged once per process: every face view (and every cell) shares it.
struct RiggedFace {
  face::FaceModel model;
  face::FaceDeformer deformer;
  explicit RiggedFace(face::FaceModel m) : model(std::move(m)), deformer(model.mesh, model.rig) {}
};

const RiggedFace* SharedFace(QString* error) {
  static std::unique_ptr<RiggedFace> face;
  static QString failure;
  if (!face && failure.isEmpty()) {
    try {
      face = std::make_unique<RiggedFace>(face::LoadFaceModel(face::ShippedFaceDir()));
    } catch (...) {
      failure = DescribeCurrentException();
    }
  }
  if (error) *error = failure;
  return face.get();
}

// Faces are taller than wide: the grid is chosen so that a face of this width/height is largest.
constexpr double kFaceAspect = 0.8;
constexpr double kGap = 0.004;  // of the window, between cells (the background shows through)

}  // namespace

struct FaceView::Cell {
  FaceTrack track;
  std::unique_ptr<render::FapPlayback> playback;
  std::unique_ptr<render::FaceScene> scene;
  vtkSmartPointer<vtkRenderer> renderer;
  vtkSmartPointer<vtkTextActor> caption;
  std::int64_t frame = -1;
  Eigen::Matrix3Xf vertices;
};

FaceView::FaceView(StudioContext* context, QWidget* parent)
    : QWidget(parent), context_(context), gl_(new VtkGlWidget(this)) {
  setObjectName("face_view");
  auto* bar = new QHBoxLayout;
  bar->setContentsMargins(4, 2, 4, 2);
  auto* title = new QLabel("<b>Face</b>", this);
  view_ = new QComboBox(this);
  view_->setObjectName("face_camera");
  view_->addItem("front");
  view_->addItem("three-quarter");
  auto* open = new QPushButton("Open .fap…", this);
  open->setObjectName("face_open_fap");
  open->setToolTip("Play an MPEG-4 .fap file as the open take (its .wav of the same name as the sound)");
  auto* add = new QPushButton("Add .fap…", this);
  add->setObjectName("face_add_fap");
  add->setToolTip("Show an MPEG-4 .fap file beside the faces shown, on the same time line");
  info_ = new QLabel(this);
  info_->setObjectName("face_info");
  info_->setWordWrap(false);
  // The text (the faces' captions) must not set the view's minimum width: it is cut at the edge,
  // in full in the tooltip.
  info_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);
  info_->setMinimumWidth(0);
  bar->addWidget(title);
  bar->addWidget(view_);
  bar->addWidget(open);
  bar->addWidget(add);
  bar->addWidget(info_, 1);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->setSpacing(0);
  layout->addLayout(bar);
  layout->addWidget(gl_, 1);
  gl_->renderer()->SetBackground(0.16, 0.16, 0.18);

  connect(view_, &QComboBox::currentIndexChanged, this, [this] { ResetCameras(); });
  connect(open, &QPushButton::clicked, this, [this] {
    const QString file = QFileDialog::getOpenFileName(this, "Play a .fap file", {}, "MPEG-4 FAP files (*.fap)");
    if (!file.isEmpty()) OpenFapFile(file.toStdString());
  });
  connect(add, &QPushButton::clicked, this, [this] {
    const QString file = QFileDialog::getOpenFileName(this, "Add a .fap file beside the faces", {}, "MPEG-4 FAP files (*.fap)");
    if (file.isEmpty()) return;
    try {
      AddTrack(ReadFapTrack(file.toStdString()));
    } catch (...) {
      ReportError(this, "Cannot play " + file, DescribeCurrentException());
    }
  });
  // A new take replaces the faces; the recorded one follows with its head frame. Whoever showed
  // the take (the training panel, OpenFapFile) sets its own faces after ShowTake returns.
  connect(context_, &StudioContext::TakeOpened, this, [this] {
    SetTracks({});
    const TakeData* take = context_->take();
    recorded_pending_ = take && !take->synthetic && context_->session() && context_->session()->context().face_layout;
    UpdateVisibility();
  });
  connect(context_, &StudioContext::TakeClosed, this, [this] {
    recorded_pending_ = false;
    SetTracks({});
  });
  connect(context_, &StudioContext::HeadFrameReady, this, &FaceView::ShowRecordedTake);
  connect(context_, &StudioContext::TakeEdited, this, [this] {
    if (recorded_shown_) ShowRecordedTake();
  });
  connect(context_, &StudioContext::FrameChanged, this, &FaceView::Refresh);
  info_->setText("no FAPs: open a take of a face session, synthesise, or open a .fap");
}

// The renderers stay in the render window until the GL widget finalises it with its own context
// current (its destructor, after this one): see SetTracks.
FaceView::~FaceView() = default;

const FaceTrack& FaceView::track(int cell) const { return cells_.at(static_cast<std::size_t>(cell))->track; }

const face::FaceDeformer* FaceView::deformer() const {
  const RiggedFace* face = SharedFace(nullptr);
  return face ? &face->deformer : nullptr;
}

bool FaceView::EnsureFace() {
  if (SharedFace(&face_error_)) return true;
  info_->setText("no face: " + face_error_);
  return false;
}

void FaceView::SetTracks(std::vector<FaceTrack> tracks) {
  recorded_shown_ = false;
  if (!tracks.empty() && !EnsureFace()) tracks.clear();
  const RiggedFace* face = tracks.empty() ? nullptr : SharedFace(nullptr);
  // Cells are kept and given new streams. A cell no longer needed is not drawn but kept (spare_):
  // removing a renderer releases its OpenGL objects in whatever context is current then — often
  // the 3D marker view's, whose buffers it would delete (its markers vanished).
  while (cells_.size() > tracks.size()) {
    cells_.back()->renderer->DrawOff();
    spare_.push_back(std::move(cells_.back()));
    cells_.pop_back();
  }
  while (cells_.size() < tracks.size()) {
    if (!spare_.empty()) {
      spare_.back()->renderer->DrawOn();
      cells_.push_back(std::move(spare_.back()));
      spare_.pop_back();
      continue;
    }
    auto cell = std::make_unique<Cell>();
    cell->scene = std::make_unique<render::FaceScene>(face->model.mesh, face->model.rig);
    cell->renderer = vtkSmartPointer<vtkRenderer>::New();
    cell->scene->AddTo(cell->renderer);
    cell->caption = vtkSmartPointer<vtkTextActor>::New();
    vtkTextProperty* text = cell->caption->GetTextProperty();
    text->SetFontSize(13);
    text->SetColor(0.1, 0.1, 0.12);
    text->SetBold(true);
    text->SetVerticalJustification(VTK_TEXT_TOP);
    cell->renderer->AddActor2D(cell->caption);
    gl_->render_window()->AddRenderer(cell->renderer);
    cells_.push_back(std::move(cell));
  }
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    Cell& cell = *cells_[i];
    cell.track = std::move(tracks[i]);
    cell.playback = std::make_unique<render::FapPlayback>(cell.track.faps);
    cell.frame = -1;
    cell.caption->SetInput(cell.track.label.c_str());
  }
  if (cells_.empty()) {
    info_->setText(face_error_.isEmpty() ? "no FAPs: open a take of a face session, synthesise, or open a .fap"
                                         : "no face: " + face_error_);
  } else {
    QStringList labels;
    for (const auto& cell : cells_) labels << QString::fromStdString(cell->track.label);
    info_->setText(QString("%1 face%2: %3").arg(cells_.size()).arg(cells_.size() == 1 ? "" : "s").arg(labels.join(" · ")));
    info_->setToolTip(labels.join("\n"));
  }
  UpdateVisibility();
  LayOut();
  Refresh();
  emit TracksChanged();
}

void FaceView::AddTrack(FaceTrack track) {
  std::vector<FaceTrack> tracks;
  for (auto& cell : cells_) tracks.push_back(cell->track);
  tracks.push_back(std::move(track));
  SetTracks(std::move(tracks));  // with a file beside it the faces are no longer the take's recording alone
}

void FaceView::UpdateVisibility() {
  // Decided once the event loop turns: a take shown and then given its faces in one go (a
  // synthesis, a .fap) must not hide and show the view, which would resize the 3D view twice.
  if (visibility_queued_) return;
  visibility_queued_ = true;
  QTimer::singleShot(0, this, [this] {
    visibility_queued_ = false;
    setVisible(!cells_.empty() || recorded_pending_);
  });
}

void FaceView::ShowRecordedTake() {
  recorded_pending_ = false;
  const TakeData* take = context_->take();
  if (!take || take->synthetic || !take->HasHead() || !context_->session()) {
    UpdateVisibility();
    return;
  }
  const prep::SessionContext& session = context_->session()->context();
  if (!session.face_layout || !session.fap_map) {
    UpdateVisibility();
    return;
  }
  prep::PrepTake prep_take;
  prep_take.id = take->id;
  prep_take.info = take->info;
  prep_take.lab = take->lab;
  prep_take.head = take->head;
  try {
    SetTracks({RecordedTrack(std::move(prep_take), session)});
    recorded_shown_ = true;
  } catch (...) {
    SetTracks({});
    info_->setText("no FAPs for this take: " + DescribeCurrentException());
  }
}

bool FaceView::OpenFapFile(const std::filesystem::path& file) {
  try {
    FaceTrack track = ReadFapTrack(file);
    if (!EnsureFace()) throw Error(face_error_.toStdString());
    const face::FaceDeformer& deformer = SharedFace(nullptr)->deformer;
    // The stand-in take: the face's feature points as markers, so the 3D view and the timeline
    // show and play the stream as they do a take.
    std::vector<std::string> names;
    std::vector<int> vertices;
    for (const auto& fp : deformer.rig().feature_points)
      if (fp.vertex >= 0) {
        names.push_back("fp " + fp.id);
        vertices.push_back(fp.vertex);
      }
    const render::FapPlayback playback(track.faps);
    core::Take take(names, playback.frame_count(), playback.fps());
    take.first_frame = 1;
    Eigen::Matrix3Xf moved;
    for (std::int64_t f = 0; f < playback.frame_count(); ++f) {
      deformer.Deform(playback.Frame(f), moved);
      for (std::size_t m = 0; m < vertices.size(); ++m) {
        take.Position(f, static_cast<int>(m)) = moved.col(vertices[m]);
        take.residuals(f, static_cast<int>(m)) = 0.0f;
        take.flags(f, static_cast<int>(m)) = core::kMeasured;
      }
    }
    TakeData data;
    data.id = file.filename().string();
    data.dir = file.parent_path();
    data.synthetic = true;
    data.info.take_id = data.id;
    data.info.rate_hz = take.rate_hz;
    data.info.frames = take.frame_count();
    data.roles.assign(names.size(), core::MarkerRole::kOther);
    data.layout_index.assign(names.size(), -1);
    data.head_pose = Eigen::MatrixXd::Zero(take.frame_count(), 12);
    for (std::int64_t f = 0; f < take.frame_count(); ++f) data.head_pose(f, 0) = data.head_pose(f, 4) = data.head_pose(f, 8) = 1.0;
    data.head = take;
    data.lab = std::move(take);
    std::optional<TakeAudio> audio;
    QString note;
    const std::filesystem::path wav = std::filesystem::path(file).replace_extension(".wav");
    if (std::filesystem::is_regular_file(wav)) {
      const core::AudioTrack sound = io::ReadAudio(wav);
      TakeAudio a;
      a.source = wav.string();
      a.duration_s = data.lab.duration_s();
      a.channels.push_back(MakeEnvelope(sound.samples.data(), sound.frame_count(), sound.channel_count(), sound.rate_hz, 0.0));
      a.channels.back().name = "speech";
      a.speech = MakeSpeechPcm(sound.samples.data(), sound.frame_count(), sound.channel_count(), sound.rate_hz, 0.0);
      audio = std::move(a);
    } else {
      note = QString::fromStdString("no " + wav.filename().string() + " beside " + file.filename().string() +
                                    ": the stream plays without sound");
    }
    if (!context_->ShowTake(std::move(data), std::nullopt, std::move(audio), note)) return false;
    SetTracks({std::move(track)});
    return true;
  } catch (...) {
    ReportError(this, QString::fromStdString("Cannot play " + file.string()), DescribeCurrentException());
    return false;
  }
}

void FaceView::LayOut() {
  const int n = static_cast<int>(cells_.size());
  if (n == 0) return;
  const double w = std::max(1, gl_->width()), h = std::max(1, gl_->height());
  int best_columns = 1;
  double best_size = -1.0;
  for (int columns = 1; columns <= n; ++columns) {
    const int rows = (n + columns - 1) / columns;
    const double face_height = std::min(h / rows, (w / columns) / kFaceAspect);
    if (face_height > best_size + 1e-9) {
      best_size = face_height;
      best_columns = columns;
    }
  }
  const int rows = (n + best_columns - 1) / best_columns;
  for (int i = 0; i < n; ++i) {
    const int r = i / best_columns, c = i % best_columns;
    // VTK viewports run bottom to top; row 0 is the top one.
    const double x0 = static_cast<double>(c) / best_columns, x1 = static_cast<double>(c + 1) / best_columns;
    const double y1 = 1.0 - static_cast<double>(r) / rows, y0 = 1.0 - static_cast<double>(r + 1) / rows;
    cells_[static_cast<std::size_t>(i)]->renderer->SetViewport(x0 + kGap, y0 + kGap, x1 - kGap, y1 - kGap);
  }
  ResetCameras();
}

void FaceView::ResetCameras() {
  const render::View view = view_->currentIndex() == 1 ? render::View::kThreeQuarter : render::View::kFront;
  const double w = std::max(1, gl_->width()), h = std::max(1, gl_->height());
  for (auto& cell : cells_) {
    const double* v = cell->renderer->GetViewport();
    const double cell_w = (v[2] - v[0]) * w, cell_h = (v[3] - v[1]) * h;
    cell->scene->SetUpCamera(cell->renderer->GetActiveCamera(), view, cell_w / std::max(1.0, cell_h));
    const double ratio = gl_->devicePixelRatioF();
    cell->caption->SetDisplayPosition(static_cast<int>(v[0] * w * ratio) + 6, static_cast<int>(v[3] * h * ratio) - 6);
  }
  gl_->update();
}

void FaceView::resizeEvent(QResizeEvent* event) {
  QWidget::resizeEvent(event);
  LayOut();
}

void FaceView::Refresh() {
  if (cells_.empty()) return;
  const face::FaceDeformer& deformer = SharedFace(nullptr)->deformer;
  const double t = context_->take() ? context_->time_s() : 0.0;
  for (auto& cell : cells_) {
    const std::int64_t frame = cell->playback->FrameAt(t - cell->track.start_s);
    if (frame == cell->frame) continue;
    cell->frame = frame;
    deformer.Deform(cell->playback->Frame(frame), cell->vertices);
    cell->scene->SetVertices(cell->vertices);
  }
  gl_->update();
}

std::int64_t FaceView::shown_frame(int cell) const { return cells_.at(static_cast<std::size_t>(cell))->frame; }

const Eigen::Matrix3Xf& FaceView::shown_vertices(int cell) const {
  return cells_.at(static_cast<std::size_t>(cell))->vertices;
}

QRect FaceView::CellRect(int cell) const {
  const double* v = cells_.at(static_cast<std::size_t>(cell))->renderer->GetViewport();
  const double ratio = gl_->devicePixelRatioF();
  const double w = gl_->width() * ratio, h = gl_->height() * ratio;
  return QRect(QPoint(static_cast<int>(std::ceil(v[0] * w)), static_cast<int>(std::ceil((1.0 - v[3]) * h))),
               QPoint(static_cast<int>(std::floor(v[2] * w)) - 1, static_cast<int>(std::floor((1.0 - v[1]) * h)) - 1));
}

QPointF FaceView::PixelOf(int cell, const Eigen::Vector3d& point_mm) const {
  vtkRenderer* renderer = cells_.at(static_cast<std::size_t>(cell))->renderer;
  renderer->SetWorldPoint(point_mm.x(), point_mm.y(), point_mm.z(), 1.0);
  renderer->WorldToDisplay();
  double display[3];
  renderer->GetDisplayPoint(display);
  const double ratio = gl_->devicePixelRatioF();
  return {display[0], gl_->height() * ratio - display[1]};
}

}  // namespace facecap::viewer

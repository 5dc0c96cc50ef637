#pragma once
// facecap-studio's command line:
//   facecap-studio [SESSION|FILE] [--take ID] [--frame N] [--panel NAME] [--screenshot FILE]
//                  [--marker NAME] [--size WxH] [--head-frame] [--labels] [--edit OP]...
//                  [--graph] [--graph-marker NAME]... [--view T0:T1] [--selection T0:T1]
#include <optional>
#include <utility>

#include <QString>
#include <QStringList>

namespace facecap::viewer {

// Panels --panel can select (the right-hand tabs).
inline const QStringList kPanelNames = {"browser", "cleaning", "gaps", "recording", "prep", "training"};

struct StudioOptions {
  QString session;
  // A marker file (.c3d .trc .tsv) to open on its own. A session's own takes/<id>/markers.c3d is
  // opened as that take of that session instead (session and take set).
  QString file;
  QString take;
  std::optional<qint64> frame;
  QString panel;  // one of kPanelNames, or empty
  QString marker;  // marker to select (curves in the timeline, cleaning panel)
  QString screenshot;
  int width = 1400, height = 900;
  bool head_frame = false;
  bool labels = false;
  // The graph pane shown (View ▸ Graph), with these markers pinned beside the selected one.
  bool graph = false;
  QStringList graph_markers;
  // The view (timeline and graph) and time selection once the take is open (take seconds, T0 < T1).
  std::optional<std::pair<double, double>> view, selection;
  // Edits made once the take is open (viewer/scripted_edits.h), in order.
  QStringList edits;
};

// Parses arguments (argv[0] first). On --help/--version prints and sets `exit_code` to 0; on a bad
// argument prints the reason to stderr and sets it to 2. nullopt in both cases.
std::optional<StudioOptions> ParseStudioOptions(const QStringList& arguments, int* exit_code);

}  // namespace facecap::viewer

#include "viewer/studio_options.h"

#include <cstdio>

#include <QCommandLineParser>
#include <QDir>
#include <QFileInfo>
#include <QRegularExpression>

#include "viewer/scripted_edits.h"

namespace facecap::viewer {

std::optional<StudioOptions> ParseStudioOptions(const QStringList& arguments, int* exit_code) {
  QCommandLineParser parser;
  parser.setApplicationDescription(
      "facecap-studio: record, clean, label and prep facial motion-capture sessions.\n"
      "With --screenshot it opens the given state, renders, saves a PNG of the window and exits.");
  parser.addHelpOption();
  parser.addVersionOption();
  parser.addPositionalArgument("SESSION|FILE", "session folder to open (session.json + catalog.sqlite), or a marker file (.c3d .trc .tsv)");
  const QCommandLineOption take({"t", "take"}, "take to open", "ID");
  const QCommandLineOption frame({"f", "frame"}, "frame to show (0-based)", "N");
  const QCommandLineOption panel({"p", "panel"}, "panel to show: " + kPanelNames.join(", "), "NAME");
  const QCommandLineOption screenshot("screenshot", "save a PNG of the window and exit", "FILE");
  const QCommandLineOption marker({"m", "marker"}, "marker to select", "NAME");
  const QCommandLineOption size("size", "window size (default 1400x900)", "WxH");
  const QCommandLineOption head("head-frame", "show markers in the head frame");
  const QCommandLineOption labels("labels", "show marker names in the 3D view");
  const QCommandLineOption edit("edit",
                                "once the take is open, make this edit (repeatable, in order): delete:MARKER:FIRST:LAST, "
                                "swap:MARKER:OTHER:FIRST:LAST, trim:FIRST:LAST, boundary:TIER:INDEX:DELTA_S, label:TIER:INDEX:TEXT, undo, redo",
                                "OP");
  const QCommandLineOption graph("graph", "show the graph pane (View > Graph)");
  const QCommandLineOption graph_marker("graph-marker", "also plot this marker in the graph pane (repeatable; implies --graph)", "NAME");
  const QCommandLineOption view("view", "show take time T0 to T1 (seconds) in the timeline and the graph", "T0:T1");
  const QCommandLineOption selection("selection", "select take time T0 to T1 (seconds)", "T0:T1");
  parser.addOptions({take, frame, panel, marker, screenshot, size, head, labels, edit, graph, graph_marker, view, selection});
  auto fail = [&](const QString& message) -> std::optional<StudioOptions> {
    std::fprintf(stderr, "facecap-studio: error: %s\n", qUtf8Printable(message));
    *exit_code = 2;
    return std::nullopt;
  };
  if (!parser.parse(arguments)) return fail(parser.errorText());
  if (parser.isSet("help")) {
    std::printf("%s", qUtf8Printable(parser.helpText()));
    *exit_code = 0;
    return std::nullopt;
  }
  if (parser.isSet("version")) {
    std::printf("facecap-studio %s\n", FACECAP_VERSION);
    *exit_code = 0;
    return std::nullopt;
  }
  StudioOptions options;
  const QStringList positional = parser.positionalArguments();
  if (positional.size() > 1) return fail("at most one SESSION folder or FILE, got " + positional.join(" "));
  options.take = parser.value(take);
  if (!positional.isEmpty()) {
    const QFileInfo info(positional.front());
    if (info.isFile()) {
      if (!options.take.isEmpty()) return fail("--take needs a SESSION folder, not the file " + positional.front());
      // SESSION/takes/<id>/markers.c3d: that take of that session, with its labels and audio.
      const QDir take_dir = info.absoluteDir();
      QDir takes = take_dir;
      const bool in_session = info.fileName() == "markers.c3d" && takes.cdUp() && takes.dirName() == "takes" &&
                              QFileInfo(takes.absoluteFilePath("../session.json")).isFile();
      if (in_session) {
        options.session = QDir::cleanPath(takes.absoluteFilePath(".."));
        options.take = take_dir.dirName();
      } else {
        options.file = info.absoluteFilePath();
      }
    } else {
      options.session = positional.front();
    }
  }
  if (parser.isSet(frame)) {
    bool ok = false;
    const qint64 n = parser.value(frame).toLongLong(&ok);
    if (!ok || n < 0) return fail("--frame " + parser.value(frame) + ": expected a frame number >= 0");
    options.frame = n;
  }
  options.panel = parser.value(panel).toLower();
  if (!options.panel.isEmpty() && !kPanelNames.contains(options.panel))
    return fail("--panel " + options.panel + ": expected one of " + kPanelNames.join(", "));
  options.screenshot = parser.value(screenshot);
  options.marker = parser.value(marker);
  if (!options.marker.isEmpty() && options.take.isEmpty() && options.file.isEmpty())
    return fail("--marker needs --take or a FILE");
  if (parser.isSet(size)) {
    const auto match = QRegularExpression("^(\\d+)x(\\d+)$").match(parser.value(size));
    if (!match.hasMatch()) return fail("--size " + parser.value(size) + ": expected WIDTHxHEIGHT, e.g. 1400x900");
    options.width = std::max(400, match.captured(1).toInt());
    options.height = std::max(300, match.captured(2).toInt());
  }
  if (!options.take.isEmpty() && options.session.isEmpty()) return fail("--take needs a SESSION folder");
  if (options.frame && options.take.isEmpty() && options.file.isEmpty()) return fail("--frame needs --take or a FILE");
  for (const auto& [option, out] : {std::pair{&view, &options.view}, std::pair{&selection, &options.selection}}) {
    if (!parser.isSet(*option)) continue;
    const QString value = parser.value(*option);
    const auto match = QRegularExpression(R"(^([0-9.]+):([0-9.]+)$)").match(value);
    bool ok0 = false, ok1 = false;
    const double t0 = match.hasMatch() ? match.captured(1).toDouble(&ok0) : 0.0, t1 = match.hasMatch() ? match.captured(2).toDouble(&ok1) : 0.0;
    if (!ok0 || !ok1 || !(t1 > t0)) return fail("--" + option->names().front() + " " + value + ": expected T0:T1 in seconds with T0 < T1, e.g. 1.2:2.5");
    *out = std::pair{t0, t1};
  }
  if ((options.view || options.selection) && options.take.isEmpty() && options.file.isEmpty())
    return fail("--view and --selection need --take or a FILE");
  options.head_frame = parser.isSet(head);
  options.labels = parser.isSet(labels);
  options.edits = parser.values(edit);
  for (const QString& op : options.edits)
    if (const QString problem = CheckScriptedEdit(op); !problem.isEmpty()) return fail(problem);
  if (!options.edits.isEmpty() && options.take.isEmpty() && options.file.isEmpty()) return fail("--edit needs --take or a FILE");
  if (!options.edits.isEmpty() && !options.screenshot.isEmpty()) return fail("--edit cannot be combined with --screenshot");
  options.graph_markers = parser.values(graph_marker);
  options.graph = parser.isSet(graph) || !options.graph_markers.isEmpty();
  if (!options.graph_markers.isEmpty() && options.take.isEmpty() && options.file.isEmpty()) return fail("--graph-marker needs --take or a FILE");
  return options;
}

}  // namespace facecap::viewer

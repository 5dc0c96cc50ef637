#include "viewer/studio_options.h"

#include <cstdio>

#include <QCommandLineParser>
#include <QRegularExpression>

namespace facecap::viewer {

std::optional<StudioOptions> ParseStudioOptions(const QStringList& arguments, int* exit_code) {
  QCommandLineParser parser;
  parser.setApplicationDescription(
      "facecap-studio: record, clean, label and prep facial motion-capture sessions.\n"
      "With --screenshot it opens the given state, renders, saves a PNG of the window and exits.");
  parser.addHelpOption();
  parser.addVersionOption();
  parser.addPositionalArgument("SESSION", "session folder to open (session.json + catalog.sqlite)");
  const QCommandLineOption take({"t", "take"}, "take to open", "ID");
  const QCommandLineOption frame({"f", "frame"}, "frame to show (0-based)", "N");
  const QCommandLineOption panel({"p", "panel"}, "panel to show: " + kPanelNames.join(", "), "NAME");
  const QCommandLineOption screenshot("screenshot", "save a PNG of the window and exit", "FILE");
  const QCommandLineOption marker({"m", "marker"}, "marker to select", "NAME");
  const QCommandLineOption size("size", "window size (default 1400x900)", "WxH");
  const QCommandLineOption head("head-frame", "show markers in the head frame");
  const QCommandLineOption labels("labels", "show marker names in the 3D view");
  parser.addOptions({take, frame, panel, marker, screenshot, size, head, labels});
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
  if (positional.size() > 1) return fail("at most one SESSION folder, got " + positional.join(" "));
  if (!positional.isEmpty()) options.session = positional.front();
  options.take = parser.value(take);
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
  if (!options.marker.isEmpty() && parser.value(take).isEmpty()) return fail("--marker needs --take");
  if (parser.isSet(size)) {
    const auto match = QRegularExpression("^(\\d+)x(\\d+)$").match(parser.value(size));
    if (!match.hasMatch()) return fail("--size " + parser.value(size) + ": expected WIDTHxHEIGHT, e.g. 1400x900");
    options.width = std::max(400, match.captured(1).toInt());
    options.height = std::max(300, match.captured(2).toInt());
  }
  if ((!options.take.isEmpty() || options.frame) && options.session.isEmpty())
    return fail("--take and --frame need a SESSION folder");
  if (options.frame && options.take.isEmpty()) return fail("--frame needs --take");
  options.head_frame = parser.isSet(head);
  options.labels = parser.isSet(labels);
  return options;
}

}  // namespace facecap::viewer

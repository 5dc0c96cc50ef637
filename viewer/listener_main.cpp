// facecap-listen EXP --listener ID: one listener's session of a perceptual test made by
// `facecap experiment make` (docs/experiment.md). A window of its own rather than a studio panel:
// a listener should see the stimuli and the choice, nothing of the studio. Exits 0 when the
// window is closed (answers given so far are on disk), 1 when the experiment or listener is bad.
#include <cstdio>

#include <QApplication>
#include <QCommandLineParser>

#include "core/error.h"
#include "viewer/listener_window.h"

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  QApplication::setApplicationName("facecap-listen");
  QCommandLineParser parser;
  parser.setApplicationDescription("One listener's session of a facecap perceptual test");
  parser.addHelpOption();
  parser.addPositionalArgument("EXP", "Experiment folder (facecap experiment make)");
  QCommandLineOption listener({"l", "listener"}, "Listener id (L01, L02, … as in EXP/orders)", "ID");
  parser.addOption(listener);
  parser.process(app);
  const QStringList positional = parser.positionalArguments();
  if (positional.size() != 1 || !parser.isSet(listener)) {
    std::fprintf(stderr, "facecap-listen: usage: facecap-listen EXP --listener ID\n");
    return 1;
  }
  try {
    facecap::viewer::ListenerWindow window(positional.front().toStdString(), parser.value(listener).toStdString());
    window.resize(900, 700);
    window.show();
    return app.exec();
  } catch (const facecap::Error& error) {
    std::fprintf(stderr, "facecap-listen: error: %s\n", error.what());
    return 1;
  }
}

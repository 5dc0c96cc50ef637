#include "viewer/error_report.h"

#include <cstdio>
#include <mutex>

#include <QMessageBox>
#include <nlohmann/json.hpp>

#include "core/error.h"

namespace facecap::viewer {
namespace {

std::mutex mutex;
bool headless = false;
QStringList recent;

}  // namespace

QString DescribeException(const std::exception& error, const QString& context) {
  const QString prefix = context.isEmpty() ? QString() : context + ": ";
  if (const auto* parse = dynamic_cast<const nlohmann::json::parse_error*>(&error))
    return prefix + QStringLiteral("not valid JSON at byte %1 (%2)").arg(parse->byte).arg(QString::fromUtf8(parse->what()));
  if (dynamic_cast<const nlohmann::json::exception*>(&error))
    return prefix + QStringLiteral("a field has the wrong type or is missing (%1)").arg(QString::fromUtf8(error.what()));
  // facecap errors carry their file and position already; the context would repeat it.
  if (dynamic_cast<const Error*>(&error)) return QString::fromUtf8(error.what());
  return prefix + QString::fromUtf8(error.what());
}

QString DescribeCurrentException(const QString& context) {
  try {
    throw;
  } catch (const std::exception& error) {
    return DescribeException(error, context);
  } catch (...) {
    return context + QStringLiteral(": unknown error");
  }
}

void SetHeadlessErrors(bool value) {
  std::lock_guard lock(mutex);
  headless = value;
}

bool HeadlessErrors() {
  std::lock_guard lock(mutex);
  return headless;
}

void ReportError(QWidget* parent, const QString& title, const QString& message) {
  bool quiet;
  {
    std::lock_guard lock(mutex);
    recent.push_back(title + ": " + message);
    quiet = headless;
  }
  if (quiet) {
    std::fprintf(stderr, "facecap-studio: error: %s: %s\n", qUtf8Printable(title), qUtf8Printable(message));
    return;
  }
  QMessageBox::critical(parent, title, message);
}

QStringList TakeRecentErrors() {
  std::lock_guard lock(mutex);
  QStringList out;
  out.swap(recent);
  return out;
}

}  // namespace facecap::viewer

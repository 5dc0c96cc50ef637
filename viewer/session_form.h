#pragma once
// Pieces the two session dialogs share (File ▸ New session…, File ▸ Session details…): the grid
// of the seven emotions as check boxes (object names "emotion_<name>", so tests find them) and
// the red, selectable line a refusal is shown in, and the date field in session.json's format.
#include <array>
#include <string>
#include <vector>

#include <QWidget>

#include "core/emotion.h"

class QCheckBox;
class QDateEdit;
class QLabel;

namespace facecap::viewer {

class EmotionChecks : public QWidget {
  Q_OBJECT

 public:
  // Every box checked.
  explicit EmotionChecks(QWidget* parent = nullptr);
  QCheckBox* box(core::Emotion emotion) const;
  // The checked emotions' names, in core::kAllEmotions order.
  std::vector<std::string> Checked() const;

 private:
  std::array<QCheckBox*, core::kAllEmotions.size()> boxes_{};
};

// An empty, word-wrapped, selectable red label named "error".
QLabel* MakeErrorLabel(QWidget* parent);

// A date field named "date" showing `iso_date` (YYYY-MM-DD, what session.json stores), today when
// that is empty or not a date; SessionDate() reads it back in the same format.
QDateEdit* MakeSessionDateEdit(const std::string& iso_date, QWidget* parent);
std::string SessionDate(const QDateEdit* edit);

}  // namespace facecap::viewer

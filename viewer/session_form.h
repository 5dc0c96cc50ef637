#pragma once
// Pieces the two session dialogs share (File ▸ New session…, File ▸ Session details…): the grid
// of the seven emotions as check boxes (object names "emotion_<name>", so tests find them) and
// the red, selectable line a refusal is shown in.
#include <array>
#include <string>
#include <vector>

#include <QWidget>

#include "core/emotion.h"

class QCheckBox;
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

}  // namespace facecap::viewer

#pragma once
// How the talking head looks: a colour and a material per face part, painted-on lips and brows,
// the background, and the two camera views. VTK-free, so the CLI, the studio and tests share it.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "face/face_mesh.h"
#include "face/face_rig.h"

namespace facecap::render {

// Linear 0..1 RGB.
using Colour = std::array<double, 3>;

// Phong material (VTK's vtkProperty terms).
struct Material {
  Colour colour{0.8, 0.8, 0.8};
  double ambient = 0.1;
  double diffuse = 0.85;
  double specular = 0.1;
  double specular_power = 20.0;
};

struct FaceLook {
  // Indexed by face::FacePart.
  std::array<Material, face::kFacePartCount> parts = DefaultParts();
  // Lips: the skin inside the outer-lip (vermilion) contour takes this colour, blended over
  // `lip_blend_mm` across the contour so the border is soft.
  Colour lip_colour{0.72, 0.39, 0.38};
  double lip_blend_mm = 1.2;
  // The inner lips go from the lip colour at the inner contour to their part colour this far in.
  double inner_lip_shade_mm = 3.0;
  // Brows: a stroke along feature points 4.1 → 4.3 → 4.5 (and 4.2 → 4.4 → 4.6), half as wide as
  // `brow_half_width_mm` at the outer end, so brow FAPs show on an untextured face.
  Colour brow_colour{0.30, 0.21, 0.16};
  double brow_half_width_mm = 3.4;
  Colour background{0.62, 0.64, 0.67};
  // The inside of the mask (seen past its rim in the three-quarter view).
  Colour back_face{0.45, 0.33, 0.29};

  static std::array<Material, face::kFacePartCount> DefaultParts();
  // Throws OptionsError naming the field: colours in 0..1, material terms >= 0, widths > 0.
  void Check() const;
};

enum class View { kFront, kThreeQuarter };
inline constexpr std::array<std::string_view, 2> kViewNames{"front", "three-quarter"};
const char* ToString(View view);
// "front" or "three-quarter"; false otherwise.
bool ViewFromString(std::string_view name, View& view);

// Per-vertex colour (8-bit sRGB-ish, as VTK takes it) of the mesh's surface: the skin colour,
// the lips and brows painted on, the inner lips shading from the lip colour into the mouth. Vertices of other parts get
// their part's colour. Computed once on the neutral mesh, so the paint moves with the skin.
std::vector<std::array<std::uint8_t, 3>> SurfaceColours(const face::FaceMesh& mesh, const face::FaceRig& rig,
                                                        const FaceLook& look);

}  // namespace facecap::render

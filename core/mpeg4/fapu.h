#pragma once
// MPEG-4 facial animation parameter units (FAPU): distances on the neutral face that FAP values
// are expressed in, so one FAP stream animates faces of any size.
//
//   IRISD0 = 3.1.y − 3.3.y  (iris diameter: upper minus lower eyelid on the neutral face)
//   ES0    = 3.5.x − 3.6.x  (eye separation: left minus right pupil)
//   ENS0   = 3.5.y − 9.15.y (eye – nose separation: pupil down to the bottom of the nose)
//   MNS0   = 9.15.y − 2.2.y (mouth – nose separation: bottom of the nose down to the mouth line)
//   MW0    = 8.3.x − 8.4.x  (mouth width: left minus right lip corner)
//   unit = distance / 1024;  AU (angles) = 1e-5 rad.
#include <filesystem>
#include <optional>
#include <string>

#include "core/marker_layout.h"
#include "core/mpeg4/fap_table.h"

namespace facecap::core {

struct Fapu {
  // The five neutral-face distances in mm (not yet divided by 1024).
  double irisd0 = 0.0;
  double es0 = 0.0;
  double ens0 = 0.0;
  double mns0 = 0.0;
  double mw0 = 0.0;

  // Size of one unit of `unit`: distance / 1024 in mm, or 1e-5 (rad) for kAU.
  double UnitMm(FapUnit unit) const;
  // Throws OptionsError naming the field unless all five are finite and > 0.
  void Check() const;
};

// Estimates FAPU from the layout's neutral positions (MarkerDefinition::neutral_mm). Only MW0 is
// measured directly; the other distances involve points that cannot carry markers (pupils 3.5/3.6,
// eyelids 3.1/3.3, bottom of the nose 9.15, inner upper lip 2.2), so each is estimated from the
// nearest marker-carrying feature points by a fixed rule, chosen from adult anthropometry
// (errors of 1–3 mm, i.e. a few % of each distance):
//
//   MW0    = 8.3.x − 8.4.x                                   (exact, lip-corner markers)
//   9.15.y = (9.1.y + 9.2.y) / 2      the nostril-wing markers sit at the height of the nose base
//   2.2.y  = (8.1.y + 8.2.y) / 2      the neutral, closed mouth line lies midway between the outer
//                                     upper and lower lip midpoints (vermilions of similar height)
//   pupil  y = b − 0.4 · (b − 9.15.y), b = (4.3.y + 4.4.y) / 2 (top of the brows): the eye line lies
//            about 0.4 of the way from the top of the brows down to the nose base (≈ 25 of 63 mm)
//   pupil  x = ±(brow inner + brow outer x) / 2, i.e. 3.5.x = (4.1.x + 4.5.x) / 2 and
//            3.6.x = (4.2.x + 4.6.x) / 2: each pupil lies under the middle of its eyebrow's span
//   ES0    = 3.5.x − 3.6.x;  ENS0 = pupil y − 9.15.y;  MNS0 = 9.15.y − 2.2.y
//   IRISD0 = 0.18 · ES0               the visible iris (≈ 11.5 mm) over the typical interpupillary
//                                     distance (≈ 64 mm); eyelids are not marked
//
// Throws Error naming the missing feature point (and the FAPU that needs it) when the layout has
// no marker on one of 8.1–8.4, 4.1–4.6, 9.1, 9.2, or that marker has no neutral_mm; and when a
// resulting distance is not positive (a layout in a different axis convention). When a session
// measured its FAPU, prefer FapuFromLayoutFile.
Fapu EstimateFapu(const MarkerLayout& layout);

// Reads the optional "fapu" object of a marker-layout JSON file (MarkerLayout ignores it):
//   "fapu": {"irisd0_mm": 11.52, "es0_mm": 64, "ens0_mm": 37.8, "mns0_mm": 24, "mw0_mm": 50,
//            "source": "free text, e.g. measured on the neutral face of session 3"}
// All five *_mm numbers are required when the object is present. nullopt when there is no "fapu"
// key; FormatError naming the file and the key for a malformed object or a value <= 0; IoError
// when the file cannot be read.
std::optional<Fapu> FapuFromLayoutFile(const std::filesystem::path& path);
std::optional<Fapu> FapuFromLayoutJson(const std::string& text, const std::string& source_name);

// The layout file's measured FAPU when it carries them, else EstimateFapu of its layout.
Fapu FapuForLayoutFile(const std::filesystem::path& path);

// The "fapu" JSON object (as above, without "source") for writing into a layout file.
std::string FapuToJson(const Fapu& fapu);

}  // namespace facecap::core

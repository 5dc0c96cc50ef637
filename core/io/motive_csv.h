#pragma once
// OptiTrack Motive CSV export (read only): the markers of a take exported from Motive's
// "Export Tracking Data → CSV", so OptiTrack users can bring their takes to facecap.
//
// Layout (Motive 1.x–3.x exports):
//   line 1    key,value pairs: Format Version, Take Name, Capture Frame Rate, Export Frame Rate,
//             Capture Start Time, Total Frames, Rotation Type, Length Units, Coordinate Space, …
//   (blank)
//   ,Type,…   per column: Rigid Body, Rigid Body Marker, Marker (later exports also Bone, …)
//   ,Name,…   the asset or marker name (a rigid body's markers as "Body:Marker1")
//   ,ID,…     Motive's id
//   ,,…       Rotation, Position, Mean Marker Error, Marker Quality
//   Frame,Time (Seconds),X,Y,Z,…  the axis of each column
//   rows      frame number, time, values; an empty cell is a missing value
// Rules this reader follows:
// - Markers are the columns of type Marker and Rigid Body Marker (Motive's solved position of a
//   rigid body's marker) whose kind is Position and whose axes are X, Y, Z in that order; the
//   solved ones are named "<name> (solved)" so they never take a measured marker's name. Rigid
//   body poses and bones are not markers: their names are kept in metadata["motive.rigid_bodies"].
// - A marker sample is missing when any of its cells is empty.
// - Length Units Meters, Centimeters or Millimeters scale to millimetres (metadata["units"] keeps
//   the file's); without the key the file is taken to be in metres, Motive's default.
// - The rate is Export Frame Rate, else Capture Frame Rate; first_frame is row 0's frame + 1
//   (Motive counts from 0, facecap and C3D from 1).
// - Every data row has at least the cells of the last marker column (Motive writes them all), so
//   a take read from N bytes holds O(N) samples. Anything else is a FormatError naming the line.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "core/take.h"

namespace facecap::io {

bool SniffMotiveCsv(std::span<const std::uint8_t> head);

core::Take ReadMotiveCsv(const std::filesystem::path& path);
core::Take ParseMotiveCsv(std::string_view text, const std::string& source_name);

}  // namespace facecap::io

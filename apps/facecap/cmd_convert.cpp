// facecap convert IN OUT: between marker formats (.c3d .trc .tsv) or label formats (.TextGrid .lab
// .json .par), chosen by OUT's extension.
#include <cstdio>

#include "apps/facecap/cli_common.h"
#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/c3d.h"
#include "core/io/fap_file.h"
#include "core/io/output_paths.h"
#include "core/io/registry.h"
#include "core/io/textgrid.h"

namespace facecap::cli {

void AddConvertCommand(CLI::App& app) {
  auto* command = app.add_subcommand("convert", "Convert a file to the format of OUT's extension");
  struct Args {
    std::string input, output, textgrid_style = "long";
    bool c3d_int16 = false, force = false;
  };
  auto args = std::make_shared<Args>();
  command->add_option("IN", args->input, "Input file (format detected from content)")->required()->check(CLI::ExistingFile);
  command->add_option("OUT", args->output, "Output file (.c3d .trc .tsv | .TextGrid .lab .json .par | .wav .flac | .fap)")
      ->required();
  command->add_flag("--c3d-int16", args->c3d_int16, "Write C3D with int16 storage instead of float");
  command->add_option("--textgrid-style", args->textgrid_style, "TextGrid output: long, short or chronological")
      ->check(CLI::IsMember({"long", "short", "chronological"}))
      ->capture_default_str();
  AddForceFlag(command, args->force);
  command->callback([args] {
    const std::filesystem::path out = args->output;
    io::CheckOutputFile(out, {"OUT", {args->input}, args->force});
    const io::FormatInfo& format = io::DetectFormat(args->input);
    switch (format.kind) {
      case io::DataKind::kMarkers: {
        const core::Take take = io::ReadTake(args->input);
        if (io::FormatForWriting(out, io::DataKind::kMarkers).id == "c3d") {
          io::C3dWriteOptions options;
          if (args->c3d_int16) options.storage = io::C3dWriteOptions::Storage::kInt16;
          io::WriteC3d(take, out, options);
        } else {
          io::WriteTake(take, out);
        }
        std::printf("%s: %lld frames × %d markers → %s\n", args->input.c_str(),
                    static_cast<long long>(take.frame_count()), take.marker_count(), out.c_str());
        break;
      }
      case io::DataKind::kLabels: {
        const core::Annotation annotation = io::ReadAnnotation(args->input);
        if (io::FormatForWriting(out, io::DataKind::kLabels).id == "textgrid") {
          const auto style = args->textgrid_style == "short"           ? io::TextGridStyle::kShort
                             : args->textgrid_style == "chronological" ? io::TextGridStyle::kChronological
                                                                       : io::TextGridStyle::kLong;
          io::WriteTextGrid(annotation, out, style);
        } else {
          io::WriteAnnotation(annotation, out);
        }
        std::printf("%s: %zu tiers → %s\n", args->input.c_str(), annotation.tiers.size(), out.c_str());
        break;
      }
      case io::DataKind::kAudio:
        io::FormatForWriting(out, io::DataKind::kAudio);
        io::WriteAudio(io::ReadAudio(args->input), out);
        std::printf("%s → %s\n", args->input.c_str(), out.c_str());
        break;
      case io::DataKind::kFap:
        io::FormatForWriting(out, io::DataKind::kFap);
        io::WriteFap(io::ReadFap(args->input), out);
        std::printf("%s → %s\n", args->input.c_str(), out.c_str());
        break;
    }
  });
}

}  // namespace facecap::cli

// Where motionlab finds the files it ships with (experiment profiles and configs, sweep specs, split files):
// $MOTIONLAB_DATA_DIR when set, else the `share/motionlab` folder beside the executable (`<prefix>/bin/motionlab`
// reads `<prefix>/share/motionlab`; a build tree stages one next to its binary). Never the source path.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace motionlab {

// The resource folder (holds experiments/, sweeps/, data/splits/). Throws InputError naming every place it
// looked when none holds them.
std::filesystem::path resource_dir();
// resource_dir() / rel, which must exist (else InputError naming it and the resource folder).
std::filesystem::path resource_path(const std::string& rel);
// The folders resource_dir() tries, in order (for messages and `motionlab --version`).
std::vector<std::filesystem::path> resource_candidates();

}  // namespace motionlab

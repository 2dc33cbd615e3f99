// labels/manifest.jsonl (docs/formats.md): one JSON sample a line. Shared by labels, validate-labels
// and the runtime.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

namespace gf {

/// Reads every sample of a manifest. @throws InputError naming the file and line when the file is
/// missing, a line is not JSON, or a line is not a sample (an object with an "id").
std::vector<nlohmann::json> ReadManifest(const std::filesystem::path& file);

}  // namespace gf

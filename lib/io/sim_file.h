// sim.json, as `graspforge sim` writes it (SimResultsToJson in sim/sim.h; docs/formats.md), read by every
// stage that consumes physics outcomes (export acronym, exemplar, report) through this one reader, so
// that they agree on what a valid file is.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace gf {

/// One grasp's physics outcome (sim.json's results[i]).
struct SimResultRecord {
  bool success = false;
  std::string reason;  ///< why it failed ("" when it lifted, or when the file gives none)
};

/// The physics the outcomes hold under (sim.json's settings), as far as its readers need them.
struct SimSettings {
  std::string gripper;         ///< settings.gripper
  double mass_kg = 0;          ///< settings.mass_kg (> 0)
  double object_friction = 0;  ///< settings.options.object_friction (>= 0)
};

struct SimFile {
  std::vector<SimResultRecord> results;  ///< results[i] is grasp i of the grasps.json it was run on
  /// Absent where the file has no "settings" (the outcomes alone are enough to choose among grasps);
  /// when present it is read whole and checked.
  std::optional<SimSettings> settings;

  size_t successes() const;
};

/// Reads `file`. With `expected_results` (the number of grasps in the grasps.json it belongs to), a file
/// of another length is an error: a sim.json of other grasps would pair each outcome with the wrong pose.
/// @throws InputError naming the file: unreadable, not JSON, a missing or mistyped key, results out of
///   grasp order, settings with a non-positive mass or a negative friction.
SimFile ReadSimFile(const std::filesystem::path& file, std::optional<size_t> expected_results = {});

}  // namespace gf

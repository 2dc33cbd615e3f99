// A PLY file's header, checked before assimp or PCL reads the file: both trust it (issue 16, found by
// fuzz/: a header cut before end_header makes assimp's reader loop forever; a declared count of 4e9
// points makes PCL allocate 96 GB).
#pragma once

#include <filesystem>

namespace gf {

/// Whether the file's first line starts with "ply", the magic every PLY file begins with.
bool HasPlyMagic(const std::filesystem::path& file);

/// Nothing for a file that does not start with "ply". @throws InputError naming the file when the
/// header has no end_header, a line or type that is not the format's, or declares more elements than
/// the bytes after it can hold; or when the body holds a list size beyond its type or the bytes left.
void CheckPlyHeader(const std::filesystem::path& file);

}  // namespace gf

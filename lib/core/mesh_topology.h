// Edge topology of a triangle mesh as given (its vertex indices; no merging): the one count of
// boundary, non-manifold and unpaired edges behind every closedness check (objects, sim, mesh).
#pragma once

#include <cstddef>

#include "core/mesh.h"

namespace gf {

struct EdgeTopology {
  size_t edges = 0;               ///< undirected edges
  size_t boundary_edges = 0;      ///< used by one face
  size_t non_manifold_edges = 0;  ///< used by more than two faces
  /// No face repeats a directed edge (two faces on the same side of it), uses a vertex twice or an
  /// index outside the vertices.
  bool directed_once = true;

  /// Every edge has exactly two faces (a closed surface).
  bool closed() const { return edges > 0 && boundary_edges == 0 && non_manifold_edges == 0; }
  /// Closed, and the two faces of each edge traverse it in opposite directions (consistent winding).
  bool oriented() const { return closed() && directed_once; }
};

EdgeTopology CountEdges(const TriMesh& mesh);

/// Connected components of the faces through shared vertices (0 for no faces).
size_t CountComponents(const TriMesh& mesh);

}  // namespace gf

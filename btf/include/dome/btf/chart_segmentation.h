// Cutting a triangle mesh into charts for texture-atlas parameterisation:
// normal clustering by region growing from farthest-point seeds, a few Lloyd
// iterations (as in variational shape approximation, Cohen-Steiner et al.
// 2004), merging of tiny charts, and splitting until every chart is a
// topological disc (connected, one boundary loop, Euler characteristic 1).
#pragma once
#include "dome/datasets/mesh.h"

#include <array>
#include <vector>

namespace dome::btf {

struct ChartSegmentationOptions {
  int facesPerChart = 2000;       // initial seed count is faces / facesPerChart
  // A face joins a chart only inside this cone of its mean normal. Wide: the
  // distortion bounds of the flattening, not the cone, should limit charts.
  double maxNormalAngleDeg = 75;
  // Weight of distance from the seed (in chart radii) against 1 - cos: round
  // charts nest better in the atlas.
  double compactness = 1;
  int lloydIterations = 3;        // reseed at each chart's best-fitting face and regrow
  int minChartFaces = 12;         // smaller charts are merged into a neighbour when that stays a disc
  // Passes of averaging each face normal with its edge neighbours (area
  // weighted) before clustering, so that the staircase of a marching-cubes
  // hull (normals that jump by up to 90 degrees from face to face) does not
  // break charts up; flattening uses the true geometry.
  int normalSmoothingIterations = 6;
};

// Neighbour of each face across its edge (v[i], v[i+1]); -1 on a boundary or
// non-manifold edge (which is then a chart boundary too).
struct FaceAdjacency {
  std::vector<std::array<int, 3>> neighbours;
};
FaceAdjacency buildFaceAdjacency(const TriangleMesh& mesh);

struct ChartTopology {
  int vertices = 0, edges = 0, faces = 0;
  int components = 0;     // face-connected components
  int boundaryLoops = 0;  // connected components of the boundary edges
  bool pinched = false;   // a boundary vertex with other than two boundary edges
  int euler() const { return vertices - edges + faces; }
  bool isDisc() const { return components == 1 && boundaryLoops == 1 && !pinched && euler() == 1; }
};
ChartTopology chartTopology(const TriangleMesh& mesh, const FaceAdjacency& adjacency, const std::vector<int>& faces);

// Chart id of every face, ids 0..count-1; every chart is a disc.
std::vector<int> segmentCharts(const TriangleMesh& mesh, const FaceAdjacency& adjacency,
                               const ChartSegmentationOptions& options);

// Splits a chart into its face-connected components, or, when it is
// connected, into two connected halves grown from its two mutually farthest
// faces (breadth first over the face graph).
std::vector<std::vector<int>> splitChart(const FaceAdjacency& adjacency, const std::vector<int>& faces);

// Splits charts (ids in chartOfFace, renumbered 0..count-1 on return) until
// every one is a disc; returns the chart count.
int makeChartsDiscs(const TriangleMesh& mesh, const FaceAdjacency& adjacency, std::vector<int>& chartOfFace);

// Faces of each chart, in increasing face order.
std::vector<std::vector<int>> facesOfCharts(const std::vector<int>& chartOfFace);

}  // namespace dome::btf

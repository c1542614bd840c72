// Closed, outward-oriented procedural meshes: the building blocks of the
// ground-truth scenes and of tests of every stage that makes meshes.
#pragma once
#include "dome/datasets/mesh.h"

namespace dome {

// Subdivided icosahedron projected to the sphere: 20 * 4^subdivisions faces.
TriangleMesh makeIcosphere(double radius, int subdivisions, const Eigen::Vector3d& center = Eigen::Vector3d::Zero());
// Torus around the z axis: major radius R, minor radius r.
TriangleMesh makeTorus(double majorRadius, double minorRadius, int majorSegments, int minorSegments,
                       const Eigen::Vector3d& center = Eigen::Vector3d::Zero());
// Axis-aligned box, two triangles a face.
TriangleMesh makeBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);
// Concatenate meshes (indices shifted); attributes kept when all have them.
TriangleMesh mergeMeshes(const std::vector<TriangleMesh>& meshes);

}  // namespace dome

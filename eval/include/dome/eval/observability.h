// Which surface points a rig can see: the cameras of a hemisphere never see
// an object's underside, so completeness is measured on what was observable.
#pragma once
#include "dome/datasets/capture.h"
#include "dome/datasets/mesh.h"
#include "dome/datasets/progress.h"
#include "dome/datasets/ray_caster.h"

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace dome::eval {

// A point with outward normal n is seen by a camera when all three hold:
// it projects inside the image (pixel centres at integers, so x in
// [-0.5, width - 0.5], likewise y), it faces the camera (n . (c - p) > 0), and
// the segment from the point (lifted by rayEpsilon along n) to the camera
// centre hits nothing in `occluders`.
bool seenByCamera(const Camera& camera, const RayCaster& occluders, const Eigen::Vector3d& point,
                  const Eigen::Vector3d& normal);

// 1 for each point seen by at least one camera of the rig, else 0.
std::vector<uint8_t> observedByRig(const Rig& rig, const RayCaster& occluders,
                                   const std::vector<Eigen::Vector3d>& points,
                                   const std::vector<Eigen::Vector3d>& normals, ProgressBar* progress = nullptr);

// observedByRig for the vertices of a mesh (normals from computeVertexNormals),
// the mesh itself the occluder.
std::vector<uint8_t> observedVertices(const TriangleMesh& mesh, const Rig& rig);

// The rig of a rig.json file, or of a capture folder (its rig.json).
Rig readRigFile(const std::filesystem::path& path);

}  // namespace dome::eval

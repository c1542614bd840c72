// The texel size a capture supports: the mean footprint of one camera pixel
// on the hull's surface, so that `dome-btf fit` measures at about the
// captures' resolution by default.
//
// Definition. A camera sees a face when the face's centroid is in front of
// it, projects inside its image, faces it (normal towards the camera centre)
// and the segment from the centroid to the camera centre crosses no other
// part of the hull. For a camera seeing a face, the footprint is depth /
// focal: the centroid's depth along the optical axis over the focal length in
// pixels (sqrt(fx fy) of K), i.e. the side of a pixel on a plane facing the
// camera at that depth (obliquity is left out, so a grazing view does not
// make texels coarse). A face's footprint is the mean over the cameras that
// see it; the hull's is the area-weighted mean over the faces seen by at
// least one camera. Lens distortion is ignored.
#pragma once
#include "dome/datasets/capture.h"
#include "dome/datasets/mesh.h"

namespace dome::btf {

struct RigFootprint {
  double texelSize = 0;  // mesh units (metres for a capture)
  double seenArea = 0;   // area of the faces seen by at least one camera
  double totalArea = 0;
  int seenFaces = 0;
  double meanCamerasPerFace = 0;  // over the seen faces, area weighted
};

// Throws InputError when no face of the mesh is seen by any camera of the rig.
RigFootprint rigFootprint(const TriangleMesh& hull, const Rig& rig);
inline double texelSizeFromRig(const TriangleMesh& hull, const Rig& rig) { return rigFootprint(hull, rig).texelSize; }

}  // namespace dome::btf

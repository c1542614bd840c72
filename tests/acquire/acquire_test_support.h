// Shared fixtures of the acquisition tests: a small Bonn rig and a source
// capture folder whose images tell every (camera, light) pair apart.
#pragma once
#include "dome/datasets/capture.h"
#include "dome/datasets/dome_layout.h"
#include "dome/datasets/image.h"

#include <filesystem>

namespace dome::test {

// Two rings of the Bonn dome: 7 cameras, each with its flash; small images.
inline Rig smallDomeRig(int width = 24, int height = 16) {
  DomeRigSpec spec;
  spec.directions = bonnDomeDirections(2);
  spec.width = width;
  spec.height = height;
  spec.focalPx = 30;
  spec.name = "small-dome";
  return buildDomeRig(spec);
}

// A pixel pattern unique to the pair, exactly representable in half floats.
inline Image pairImage(int width, int height, int camera, int light) {
  Image image(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      float* p = image.at(x, y);
      p[0] = float(camera + 1) / 16.f;
      p[1] = float(light + 1) / 16.f;
      p[2] = float((x + 2 * y) % 8) / 8.f;
    }
  return image;
}

// Write rig.json and every pair's EXR into `folder`.
inline Capture writeSourceCapture(const std::filesystem::path& folder, const Rig& rig) {
  writeRig(folder, rig);
  Capture capture{folder, rig};
  for (const Camera& c : rig.cameras)
    for (const Light& l : rig.lights) writeExr(capture.imagePath(c.id, l.id), pairImage(c.width, c.height, c.id, l.id));
  return capture;
}

}  // namespace dome::test

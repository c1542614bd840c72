// Morphology and connected components of masks (internal to the silhouette
// code: silhouette.cpp's cleanup and holder_plane.cpp's plate regions).
#pragma once
#include "dome/recon/mask.h"

#include <cstddef>
#include <functional>

namespace dome::recon::maskops {

// Separable square min (erode) or max (dilate) of radius r; outside the frame
// counts as outside (0), so erosion eats objects cut by the border.
Mask morph(const Mask& in, int r, bool dilate);

// Label the connected components of pixels equal to `value` (8-connected for
// 1, 4-connected for 0, the usual pair that keeps digital topology
// consistent) and clear (set to !value) those that `remove(area,
// touchesBorder, members)` selects; `members` lists the component's pixel
// indices.
void removeComponents(Mask& mask, uint8_t value,
                      const std::function<bool(size_t area, bool touchesBorder, const std::vector<int>& members)>& remove);

// The pixels of `within` 8-connected through `within` to a pixel of `seeds`
// (geodesic reconstruction); seeds outside `within` are ignored.
Mask reconstruct(const Mask& seeds, const Mask& within);

// Clears the inside components (8-connected) that hold no 3 x 3 square of
// inside pixels: lines one or two pixels thin.
void dropThinComponents(Mask& mask);

}  // namespace dome::recon::maskops

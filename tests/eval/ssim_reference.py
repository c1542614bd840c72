# Independent reference for the SSIM test: SSIM of Wang et al. 2004 computed
# directly with a 2D Gaussian window (no separable filtering), on the sRGB
# tone-mapped Rec. 709 luminance of two linear RGB float32 images.
# Usage: ssim_reference.py width height test.f32 reference.f32 mask.u8 exposure
import sys
import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

w, h = int(sys.argv[1]), int(sys.argv[2])
a = np.fromfile(sys.argv[3], dtype=np.float32).astype(np.float64).reshape(h, w, 3)
b = np.fromfile(sys.argv[4], dtype=np.float32).astype(np.float64).reshape(h, w, 3)
mask = np.fromfile(sys.argv[5], dtype=np.uint8).reshape(h, w)
gain = 2.0 ** float(sys.argv[6])

def srgb(v):
    v = np.clip(v * gain, 0.0, 1.0)
    return np.where(v <= 0.0031308, 12.92 * v, 1.055 * np.power(v, 1 / 2.4) - 0.055)

def plane(img):
    return srgb(img @ np.array([0.2126, 0.7152, 0.0722]))

x, y = plane(a), plane(b)
i = np.arange(-5, 6)
g = np.exp(-(i[:, None] ** 2 + i[None, :] ** 2) / (2 * 1.5 ** 2))
g /= g.sum()
def filt(p):
    return np.einsum('ijkl,kl->ij', sliding_window_view(p, (11, 11)), g)
mx, my = filt(x), filt(y)
vx, vy, cxy = filt(x * x) - mx ** 2, filt(y * y) - my ** 2, filt(x * y) - mx * my
c1, c2 = 0.01 ** 2, 0.03 ** 2
ssim = (2 * mx * my + c1) * (2 * cxy + c2) / ((mx ** 2 + my ** 2 + c1) * (vx + vy + c2))
inner = mask[5:h - 5, 5:w - 5] != 0
print("%.12f %.12f" % (ssim.mean(), ssim[inner].mean()))
